"""Regenerate the bundled recordings of this folder from manifest.toml with espeak-ng.

    python examples/speech/synthesise.py            # rewrite every WAV the manifest lists
    python examples/speech/synthesise.py --check    # exit 1 if a WAV differs from what it would write

espeak-ng writes 22050 Hz; :func:`coldrt.speech.audio.read_wav` resamples that to what the recogniser
takes (16 kHz, mono, 16-bit), deterministically, so the same espeak-ng version always gives the same
bytes. Run it with the project's interpreter (``.venv/bin/python``). benchmarks/speech.py synthesises
its test set with :func:`speak` too.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import tomllib
import wave
from dataclasses import dataclass
from pathlib import Path

import numpy

from coldrt.speech.audio import SAMPLE_RATE, read_wav

HERE = Path(__file__).resolve().parent
MANIFEST = HERE / "manifest.toml"


class SynthesisError(Exception):
    """espeak-ng is missing or failed; the message says which and what to do."""


@dataclass(frozen=True)
class Recording:
    """One entry of the manifest: a file and the utterances it says, with a pause after each."""

    file: str
    utterances: tuple[str, ...]
    voice: str
    rate: int
    pause: float


def read_manifest(path: Path = MANIFEST) -> tuple[Recording, ...]:
    entries = tomllib.loads(path.read_text(encoding="utf-8"))["recording"]
    return tuple(Recording(entry["file"], tuple(entry["say"]), entry["voice"], int(entry["rate"]),
                           float(entry.get("pause", 0.5))) for entry in entries)


def speak(words: str, voice: str, rate: int) -> numpy.ndarray:
    """``words`` said by espeak-ng's ``voice`` at ``rate`` words a minute: int16 samples at 16 kHz."""
    program = shutil.which("espeak-ng")
    if program is None:
        raise SynthesisError("espeak-ng is not installed (Debian: apt-get install espeak-ng)")
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "speech.wav"
        run = subprocess.run([program, "-z", "-v", voice, "-s", str(rate), "-w", str(out), words],
                             capture_output=True, text=True)
        if run.returncode != 0 or not out.exists():
            raise SynthesisError(f"espeak-ng -v {voice} failed: {run.stderr.strip() or run.returncode}")
        return read_wav(out).samples


def render(recording: Recording) -> numpy.ndarray:
    """The samples of a recording: each utterance followed by its pause of silence."""
    silence = numpy.zeros(round(recording.pause * SAMPLE_RATE), dtype=numpy.int16)
    parts = []
    for words in recording.utterances:
        parts += [speak(words, recording.voice, recording.rate), silence]
    return numpy.concatenate(parts)


def wav_bytes(samples: numpy.ndarray) -> bytes:
    """A 16 kHz mono 16-bit WAV file of ``samples``."""
    with tempfile.TemporaryDirectory() as scratch:
        path = Path(scratch) / "out.wav"
        with wave.open(str(path), "wb") as file:
            file.setnchannels(1)
            file.setsampwidth(2)
            file.setframerate(SAMPLE_RATE)
            file.writeframes(samples.astype("<i2").tobytes())
        return path.read_bytes()


def main() -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--check", action="store_true", help="compare with the WAVs present; write nothing")
    arguments = options.parse_args()
    differing = []
    try:
        for recording in read_manifest():
            data = wav_bytes(render(recording))
            target = HERE / recording.file
            if arguments.check:
                if not target.exists() or target.read_bytes() != data:
                    differing.append(recording.file)
                continue
            target.write_bytes(data)
            print(f"wrote {target.name} ({len(data) // 1024} KB)")
    except SynthesisError as problem:
        print(f"error: {problem}", file=sys.stderr)
        return 1
    for name in differing:
        print(f"{name} differs from what synthesise.py writes", file=sys.stderr)
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
