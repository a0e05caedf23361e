"""Reading WAV files for the recogniser: every format it takes, every file it refuses with a message
that names the file and says what to do, and the resampler's accuracy."""

from __future__ import annotations

import struct
import wave
from pathlib import Path

import numpy
import pytest

from coldrt.speech.audio import SAMPLE_RATE, Audio, AudioError, audio_chunks, read_wav, resample


def write_wav(path: Path, samples: numpy.ndarray, rate: int = SAMPLE_RATE, width: int = 2) -> Path:
    """``samples`` (floats on the 16-bit scale; one column a channel) as a PCM WAV of ``width`` bytes a sample."""
    frames = samples if samples.ndim == 2 else samples[:, None]
    if width == 1:
        data = (numpy.rint(frames / 256) + 128).astype(numpy.uint8).tobytes()
    elif width == 2:
        data = numpy.rint(frames).astype("<i2").tobytes()
    elif width == 3:
        wide = numpy.rint(frames * 256).astype("<i4").reshape(-1)
        data = b"".join(struct.pack("<i", value)[:3] for value in wide)
    else:
        data = numpy.rint(frames * 65536).astype("<i4").tobytes()
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(frames.shape[1])
        wav.setsampwidth(width)
        wav.setframerate(rate)
        wav.writeframes(data)
    return path


def tone(rate: int, seconds: float = 0.5, frequency: float = 440.0, level: float = 8000.0) -> numpy.ndarray:
    return level * numpy.sin(2 * numpy.pi * frequency * numpy.arange(round(rate * seconds)) / rate)


def refusal(path: Path) -> str:
    with pytest.raises(AudioError) as caught:
        read_wav(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: ")
    return message


def test_16k_mono_16_bit_is_read_as_it_is(tmp_path):
    samples = numpy.arange(-1000, 1000, dtype=numpy.float64)
    audio = read_wav(write_wav(tmp_path / "plain.wav", samples))
    assert audio.samples.dtype == numpy.int16
    assert audio.samples.tolist() == samples.astype(int).tolist()
    assert audio.notes == ()
    assert audio.source == str(tmp_path / "plain.wav")
    assert audio.duration == pytest.approx(2000 / SAMPLE_RATE)


@pytest.mark.parametrize("rate", [22050, 44100, 48000])
def test_other_rates_are_resampled_and_noted(tmp_path, rate):
    audio = read_wav(write_wav(tmp_path / "tone.wav", tone(rate, 1.0), rate))
    assert audio.duration == pytest.approx(1.0, abs=1e-3)
    assert any(f"resampled from {rate} Hz" in note for note in audio.notes)
    expected = tone(SAMPLE_RATE, 1.0)
    inner = slice(400, -400)  # the filter's edges see the zeros outside the file
    assert numpy.abs(audio.samples[inner] - expected[inner]).max() < 10  # of a level of 8000


def test_resampling_removes_what_would_alias():
    """A 9 kHz tone at 44.1 kHz is above the 8 kHz Nyquist frequency of 16 kHz: it must vanish, not fold to 7 kHz."""
    high = resample(tone(44100, 1.0, frequency=9000.0), 44100, SAMPLE_RATE)
    assert numpy.abs(high[400:-400]).max() < 8000 * 1e-3


def test_eight_kilohertz_is_upsampled_with_a_warning(tmp_path):
    audio = read_wav(write_wav(tmp_path / "phone.wav", tone(8000), 8000))
    assert audio.duration == pytest.approx(0.5, abs=1e-3)
    assert any("telephone-band" in note and "recognition will be poor" in note for note in audio.notes)


def test_too_low_a_rate_is_refused(tmp_path):
    message = refusal(write_wav(tmp_path / "low.wav", tone(4000), 4000))
    assert "4000 Hz" in message and "16000 Hz" in message


def test_stereo_is_mixed_down(tmp_path):
    left, right = tone(SAMPLE_RATE), numpy.zeros(SAMPLE_RATE // 2)
    audio = read_wav(write_wav(tmp_path / "stereo.wav", numpy.stack([left, right], axis=1)))
    assert "mixed down from 2 channels" in audio.notes
    assert numpy.abs(audio.samples - left / 2).max() <= 1


@pytest.mark.parametrize("width", [1, 3, 4])
def test_other_sample_widths_are_converted(tmp_path, width):
    samples = tone(SAMPLE_RATE)
    audio = read_wav(write_wav(tmp_path / f"w{width}.wav", samples, width=width))
    assert f"converted from {8 * width}-bit to 16-bit samples" in audio.notes
    tolerance = 256 if width == 1 else 1  # 8-bit samples keep only the top byte
    assert numpy.abs(audio.samples - samples).max() <= tolerance


def test_an_empty_file_is_refused(tmp_path):
    path = tmp_path / "empty.wav"
    path.write_bytes(b"")
    assert "empty or its WAV header is cut short" in refusal(path)


def test_a_text_file_named_wav_is_refused_with_the_command_to_convert(tmp_path):
    path = tmp_path / "notes.wav"
    path.write_text("take a part from the feeder\n")
    message = refusal(path)
    assert "does not start like a WAV file" in message
    assert f"ffmpeg -i {path} -ac 1 -ar 16000" in message


def test_a_cut_short_header_is_refused(tmp_path):
    whole = write_wav(tmp_path / "whole.wav", tone(SAMPLE_RATE)).read_bytes()
    for cut in (20, 30, 40):
        path = tmp_path / f"cut{cut}.wav"
        path.write_bytes(whole[:cut])
        assert "not a WAV file this recogniser can read" in refusal(path)


def test_cut_short_samples_are_read_with_a_note(tmp_path):
    whole = write_wav(tmp_path / "whole.wav", tone(SAMPLE_RATE)).read_bytes()
    path = tmp_path / "cut.wav"
    path.write_bytes(whole[:44 + 2 * 1000 + 1])
    audio = read_wav(path)
    assert len(audio.samples) == 1000
    assert any("shorter than its header says" in note for note in audio.notes)


def test_a_wav_without_samples_is_refused(tmp_path):
    assert "holds no samples" in refusal(write_wav(tmp_path / "none.wav", numpy.zeros(0)))


@pytest.mark.parametrize(("code", "kind"), [(3, "floating-point"), (7, "µ-law"), (0xFFFE, "WAVE_FORMAT_EXTENSIBLE")])
def test_compressed_and_float_formats_are_refused(tmp_path, code, kind):
    whole = bytearray(write_wav(tmp_path / "whole.wav", tone(SAMPLE_RATE)).read_bytes())
    whole[20:22] = struct.pack("<H", code)  # the format tag of the fmt chunk
    path = tmp_path / "coded.wav"
    path.write_bytes(bytes(whole))
    message = refusal(path)
    assert kind in message and "ffmpeg" in message


def test_a_missing_file_and_a_folder_are_refused(tmp_path):
    assert "no such file" in refusal(tmp_path / "absent.wav")
    assert "is a folder" in refusal(tmp_path)


def test_chunks_are_little_endian_pcm_of_the_size_asked():
    audio = Audio(numpy.arange(10, dtype=numpy.int16), "test")
    chunks = list(audio_chunks(audio, 4))
    assert [len(chunk) for chunk in chunks] == [8, 8, 4]
    assert numpy.frombuffer(b"".join(chunks), dtype="<i2").tolist() == list(range(10))
    with pytest.raises(ValueError):
        list(audio_chunks(audio, 0))
