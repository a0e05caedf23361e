"""`coldc listen` and `coldc repl --audio`: the bundled recordings (examples/speech/) heard word by word
into a dialog session, to the task or command; and every way the input can be wrong, as a message."""

import json
import sys
import wave

import numpy
import pytest
from click.testing import CliRunner
from support.paths import CELLS, EXAMPLES, SCENES
from support.recognition import MISHEARD

from coldc.commands.cli import main
from coldrt.speech.audio import read_wav, resample

SPEECH = EXAMPLES / "speech"
MACHINE_TENDING = ["listen", str(EXAMPLES / "machine_tending.cold"), "--cell", str(CELLS / "parallel.toml")]
PICK_AND_PLACE = ["listen", str(EXAMPLES / "pick_and_place.cold"), "--scene", str(SCENES / "table.toml")]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return ["--cache", str(tmp_path_factory.mktemp("listen-cache"))]


def run(arguments, stdin=None):
    return CliRunner().invoke(main, [str(argument) for argument in arguments], input=stdin)


def heard_words(output: str) -> list[str]:
    """The words of the transcript's steps that are words heard (``> 1.52 speech lathe 0.97``)."""
    return [line.split()[3] for line in output.splitlines() if line.startswith("> ") and " speech " in line]


@MISHEARD
def test_the_demo_instruction_and_its_yes_become_the_task(cache):
    result = run([*MACHINE_TENDING, *cache, SPEECH / "demo_instruction.wav", SPEECH / "yes.wav"])
    assert result.exit_code == 0, result.output
    assert heard_words(result.output) == ("take a part from the feeder put it in the lathe then in one of the mills "
                                          "then on the out belt make four of type a yes").split()
    assert "asks: [confirm] I will make 4 parts of type A" in result.output
    assert result.output.rstrip().endswith("accepted task 'instruction':\n  4 part(s) of type A, route lathe -> "
                                           "mill1 or mill2")


@MISHEARD
def test_a_pause_in_one_recording_ends_the_utterance(cache):
    """instruction_then_yes.wav: an instruction, 0.8 s of silence, "yes" — two utterances, so the yes
    answers the confirmation the first one's end asked for."""
    result = run([*MACHINE_TENDING, *cache, SPEECH / "instruction_then_yes.wav"])
    assert result.exit_code == 0, result.output
    ends = [line for line in result.output.splitlines() if line.startswith("> ") and line.endswith(" end")]
    assert len(ends) == 2
    assert "2 part(s) of type B, route lathe -> mill2" in result.output.splitlines()[-1]


@MISHEARD
def test_json_gives_one_object_per_word_and_end(cache):
    result = run([*PICK_AND_PLACE, *cache, "--json", SPEECH / "pick_up_the_blue_box.wav", SPEECH / "yes.wav"])
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in result.output.splitlines()]
    words = [line["step"].split()[2] for line in lines if " speech " in line["step"]]
    assert words == "pick up the blue box yes".split()
    assert lines[-1]["accepted"] and lines[-1]["command"]["object"] == "blue_box"
    assert all(not line["accepted"] for line in lines[:-1])


@MISHEARD
def test_a_recording_at_another_rate_is_resampled_with_a_note(cache, tmp_path):
    original = read_wav(SPEECH / "pick_up_the_blue_box.wav")
    resampled = numpy.clip(numpy.rint(resample(original.samples, 16000, 44100)), -32768, 32767).astype("<i2")
    path = tmp_path / "pick-44k.wav"
    with wave.open(str(path), "wb") as file:
        file.setnchannels(1)
        file.setsampwidth(2)
        file.setframerate(44100)
        file.writeframes(resampled.tobytes())
    result = CliRunner().invoke(main, [*PICK_AND_PLACE, *cache, str(path)])
    assert result.exit_code == 0, result.output
    assert "resampled from 44100 Hz" in result.stderr
    assert heard_words(result.output) == "pick up the blue box".split()


@pytest.mark.parametrize("content", [b"", b"this is text, not sound\n", b"RIFF\x00\x00"], ids=["empty", "text", "cut"])
def test_a_file_that_is_not_a_wav_is_a_usage_error(cache, tmp_path, content):
    path = tmp_path / "speech.wav"
    path.write_bytes(content)
    result = run([*MACHINE_TENDING, *cache, path])
    assert result.exit_code == 2
    assert f"{path}: " in result.output and "Traceback" not in result.output


def test_the_options_that_do_not_go_together(cache):
    wav = SPEECH / "yes.wav"
    neither = run(["listen", EXAMPLES / "machine_tending.cold", wav])
    both = run([*MACHINE_TENDING, "--scene", SCENES / "table.toml", wav])
    nothing = run([*MACHINE_TENDING, *cache])
    files_and_mic = run([*MACHINE_TENDING, *cache, "--mic", wav])
    assert [r.exit_code for r in (neither, both, nothing, files_and_mic)] == [2, 2, 2, 2]
    assert "--cell CELL" in neither.output and "--cell CELL" in both.output
    assert "--mic" in nothing.output


def test_the_microphone_without_sound_input_is_a_message(cache, monkeypatch):
    monkeypatch.setitem(sys.modules, "sounddevice", None)  # as where PortAudio is missing: the import fails
    result = CliRunner().invoke(main, [*MACHINE_TENDING, *cache, "--mic"])
    assert result.exit_code == 1
    assert "error: no sound input" in result.stderr and "give WAV files" in result.stderr


@MISHEARD
def test_the_repl_hears_a_recording_then_takes_a_typed_answer(cache):
    result = run(["repl", EXAMPLES / "machine_tending.cold", "--cell", CELLS / "parallel.toml", *cache,
                  "--audio", SPEECH / "demo_instruction.wav"], stdin="yes\n")
    assert result.exit_code == 0, result.output
    typed = result.output.split("\n> yes\n", 1)
    assert len(typed) == 2 and "asks: [confirm] I will make 4 parts of type A" in typed[0]
    assert "  status: complete (accepted)\n" in typed[1] and "  task: A x4: lathe -> mill1|mill2" in typed[1]


@MISHEARD
def test_the_repl_hears_a_typed_say_line(cache):
    result = run(["repl", EXAMPLES / "pick_and_place.cold", "--scene", SCENES / "table.toml", *cache],
                 stdin=f"say {SPEECH / 'pick_up_the_blue_box.wav'}\nyes\n")
    assert result.exit_code == 0, result.output
    assert heard_words(result.output) == "pick up the blue box".split()
    assert "(accepted)" in result.output


def test_the_repl_takes_audio_or_a_script_not_both(cache):
    result = run(["repl", EXAMPLES / "pick_and_place.cold", "--scene", SCENES / "table.toml", *cache,
                  "--audio", SPEECH / "yes.wav", "--script", EXAMPLES / "sessions" / "pick_and_place_it.session"])
    assert result.exit_code == 2
    assert "TIME say FILE.wav" in result.output
