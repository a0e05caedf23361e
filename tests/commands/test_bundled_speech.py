"""The bundled recordings (examples/speech/): what the manifest lists, in the recogniser's format, and
byte for byte what synthesise.py writes with the espeak-ng version that wrote them."""

import re
import shutil
import subprocess
import sys
import tomllib
import wave

import pytest
from support.paths import EXAMPLES

SPEECH = EXAMPLES / "speech"
MANIFEST = tomllib.loads((SPEECH / "manifest.toml").read_text(encoding="utf-8"))


def test_the_manifest_lists_every_recording_and_only_those():
    listed = sorted(entry["file"] for entry in MANIFEST["recording"])
    assert listed == sorted(path.name for path in SPEECH.glob("*.wav"))


@pytest.mark.parametrize("entry", MANIFEST["recording"], ids=lambda entry: entry["file"])
def test_each_recording_is_16_khz_mono_16_bit_and_small(entry):
    with wave.open(str(SPEECH / entry["file"]), "rb") as file:
        assert (file.getframerate(), file.getnchannels(), file.getsampwidth()) == (16000, 1, 2)
        assert 0.5 < file.getnframes() / 16000 < 10
    assert all(isinstance(words, str) and words == words.lower() for words in entry["say"])


def _espeak_version() -> str | None:
    program = shutil.which("espeak-ng")
    if program is None:
        return None
    found = re.search(r"text-to-speech: (\S+)", subprocess.run([program, "--version"], capture_output=True,
                                                               text=True).stdout)
    return found.group(1) if found else None


@pytest.mark.skipif(_espeak_version() != MANIFEST["espeak_ng"],
                    reason=f"needs espeak-ng {MANIFEST['espeak_ng']}, the version that wrote the recordings")
def test_the_script_writes_the_bundled_recordings():
    check = subprocess.run([sys.executable, str(SPEECH / "synthesise.py"), "--check"], capture_output=True, text=True)
    assert check.returncode == 0, check.stderr
