"""Audio for the recogniser: WAV files read into 16 kHz mono 16-bit samples, and cut into PCM chunks.

The recogniser's acoustic model is trained on 16 kHz speech, so everything is brought to that: other
sample rates are resampled (a windowed-sinc polyphase filter that also removes what would alias),
several channels are averaged, 8-, 24- and 32-bit PCM is scaled to 16 bits. What was done is kept in
``Audio.notes`` so a poor recognition can be traced to its input. Files the standard library's ``wave``
cannot read (compressed or floating-point WAVs, other formats) get an ``AudioError`` naming the file
and giving the command that converts it.
"""

from __future__ import annotations

import math
import wave
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy

SAMPLE_RATE = 16000
LOWEST_RATE = 8000  # below this, speech has lost the sounds that tell words apart
TELEPHONE_RATE = 11025  # rates under this carry only telephone-band speech
_FILTER_HALF_WIDTH = 16  # zero crossings of the sinc kernel on each side, at the lower of the two rates
_KAISER_BETA = 8.6  # the window's side lobes ≈ -80 dB
_PASSBAND = 0.94  # the cutoff as a share of the lower Nyquist frequency, leaving room for the roll-off
_GATHERED = 1 << 22  # input samples the filter gathers at a time (bounds its memory: 32 MB of floats)


@dataclass(frozen=True)
class Audio:
    """Speech as the recogniser takes it, and how it got so."""

    samples: numpy.ndarray  # int16, mono, SAMPLE_RATE
    source: str  # file path or "microphone"/"browser"
    notes: tuple[str, ...] = ()  # what was done to it ("resampled from 44100 Hz", "mixed down from 2 channels")

    @property
    def duration(self) -> float:
        return len(self.samples) / SAMPLE_RATE


class AudioError(Exception):
    """Audio the recogniser cannot take; the message names the file, what is wrong and what to do."""


def _convert_hint(path: str) -> str:
    converted = str(Path(path).with_suffix("")) + "-16k.wav"
    return (f"convert it to 16-bit PCM mono WAV, e.g. "
            f"`ffmpeg -i {path} -ac 1 -ar {SAMPLE_RATE} -c:a pcm_s16le {converted}`")


def read_wav(path: str | Path) -> Audio:
    """The speech in a WAV file, as 16 kHz mono 16-bit samples (see the module's docstring)."""
    name = str(path)
    try:
        with wave.open(name, "rb") as wav:
            channels, width, rate, frames = wav.getnchannels(), wav.getsampwidth(), wav.getframerate(), wav.getnframes()
            data = wav.readframes(frames)
    except FileNotFoundError:
        raise AudioError(f"{name}: no such file") from None
    except IsADirectoryError:
        raise AudioError(f"{name}: is a folder, not a WAV file") from None
    except PermissionError:
        raise AudioError(f"{name}: not allowed to read it") from None
    except EOFError:
        raise AudioError(_unreadable(name, "it is empty or its WAV header is cut short")) from None
    except wave.Error as error:
        raise AudioError(_unreadable(name, _wave_problem(str(error)))) from None
    notes: list[str] = []
    whole = len(data) // (channels * width)
    if whole < frames:
        notes.append(f"the file is shorter than its header says (cut short?): read {whole} of {frames} samples")
    if whole == 0:
        raise AudioError(f"{name}: the WAV file holds no samples; record or convert some speech into it")
    samples = _as_float(data[: whole * channels * width], width).reshape(whole, channels)
    if channels > 1:
        notes.append(f"mixed down from {channels} channels")
    mono = samples.mean(axis=1)
    if rate < LOWEST_RATE:
        raise AudioError(f"{name}: sampled at {rate} Hz, too low for speech recognition (at least {LOWEST_RATE} Hz, "
                         f"best {SAMPLE_RATE} Hz); record it again at {SAMPLE_RATE} Hz")
    if rate != SAMPLE_RATE:
        mono = resample(mono, rate, SAMPLE_RATE)
        notes.append(f"resampled from {rate} Hz to {SAMPLE_RATE} Hz (windowed-sinc, anti-aliased)")
    if rate < TELEPHONE_RATE:
        notes.append(f"{rate} Hz is telephone-band audio: it has nothing above {rate // 2} Hz, so recognition "
                     f"will be poor; record at {SAMPLE_RATE} Hz if you can")
    if width != 2:
        notes.append(f"converted from {8 * width}-bit to 16-bit samples")
    return Audio(_to_int16(mono), name, tuple(notes))


def _unreadable(name: str, problem: str) -> str:
    return f"{name}: not a WAV file this recogniser can read ({problem}); {_convert_hint(name)}"


def _wave_problem(message: str) -> str:
    """The standard library's complaint in the user's terms."""
    if message.startswith("unknown format: "):
        code = int(message.split(": ", 1)[1])
        kinds = {3: "floating-point samples", 6: "A-law", 7: "µ-law", 0x11: "IMA ADPCM", 0x55: "MP3",
                 0xFFFE: "WAVE_FORMAT_EXTENSIBLE (often 24-bit or multichannel)"}
        return f"its samples are stored as {kinds.get(code, f'format code {code}')}, not plain PCM"
    if "RIFF" in message:
        return "it does not start like a WAV file: is it another format renamed .wav?"
    if "chunk" in message:
        return "its header is cut short or damaged"
    return message


def _as_float(data: bytes, width: int) -> numpy.ndarray:
    """PCM bytes of ``width`` bytes a sample as floats on the 16-bit scale (±32768)."""
    if width == 1:  # 8-bit WAV samples are unsigned
        return (numpy.frombuffer(data, dtype=numpy.uint8).astype(numpy.float64) - 128.0) * 256.0
    if width == 2:
        return numpy.frombuffer(data, dtype="<i2").astype(numpy.float64)
    if width == 3:
        raw = numpy.frombuffer(data, dtype=numpy.uint8).reshape(-1, 3).astype(numpy.int32)
        value = raw[:, 0] | (raw[:, 1] << 8) | (raw[:, 2] << 16)
        value = numpy.where(value >= 1 << 23, value - (1 << 24), value)
        return value.astype(numpy.float64) / 256.0
    if width == 4:
        return numpy.frombuffer(data, dtype="<i4").astype(numpy.float64) / 65536.0
    raise AudioError(f"{width * 8}-bit samples")  # wave itself refuses other widths


def _to_int16(samples: numpy.ndarray) -> numpy.ndarray:
    return numpy.clip(numpy.rint(samples), -32768, 32767).astype(numpy.int16)


def resample(samples: numpy.ndarray, rate_in: int, rate_out: int) -> numpy.ndarray:
    """``samples`` at ``rate_in`` Hz resampled to ``rate_out`` Hz by a polyphase windowed-sinc filter.

    The ratio is reduced to up/down = L/M; output sample n sits at input position n·M/L, and its value
    is the input convolved with a Kaiser-windowed sinc whose cutoff is just under the lower of the two
    Nyquist frequencies (so downsampling does not alias). The kernel is tabulated for the L phases;
    each phase's taps are normalised to sum to one so silence stays silence and levels keep.
    """
    divisor = math.gcd(rate_in, rate_out)
    up, down = rate_out // divisor, rate_in // divisor
    scale = min(1.0, rate_out / rate_in)  # the lower Nyquist frequency, as a share of the input's
    half = math.ceil(_FILTER_HALF_WIDTH / scale)  # taps on each side, in input samples
    cutoff = 0.5 * _PASSBAND * scale  # in cycles per input sample
    offsets = numpy.arange(up)[:, None] / up + (half - 1) - numpy.arange(2 * half)[None, :]
    window = numpy.i0(_KAISER_BETA * numpy.sqrt(numpy.clip(1 - (offsets / half) ** 2, 0, 1))) / numpy.i0(_KAISER_BETA)
    kernel = 2 * cutoff * numpy.sinc(2 * cutoff * offsets) * window
    kernel /= kernel.sum(axis=1, keepdims=True)
    padded = numpy.concatenate([numpy.zeros(half), numpy.asarray(samples, dtype=numpy.float64), numpy.zeros(half)])
    count = len(samples) * up // down
    out = numpy.empty(count)
    taps = numpy.arange(2 * half)
    block = max(1, _GATHERED // (2 * half))  # output samples computed at a time
    for first in range(0, count, block):
        positions = numpy.arange(first, min(first + block, count)) * down
        base, phase = positions // up, positions % up
        out[first:first + len(positions)] = (padded[base[:, None] + 1 + taps[None, :]] * kernel[phase]).sum(axis=1)
    return out


def audio_chunks(audio: Audio, samples_per_chunk: int = 1600) -> Iterator[bytes]:
    """The audio as 16-bit little-endian PCM in chunks of ``samples_per_chunk`` (the last one shorter)."""
    if samples_per_chunk < 1:
        raise ValueError(f"a chunk holds at least one sample, not {samples_per_chunk}")
    data = audio.samples.astype("<i2").tobytes()
    step = 2 * samples_per_chunk
    for first in range(0, len(data), step):
        yield data[first:first + step]
