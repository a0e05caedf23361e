"""listen(): a recording through a recogniser into a dialog session, utterance by utterance, with the
recogniser under a small hand-written grammar (so these tests say what listening does, whatever the
generated speech grammars hear; tests/speech/test_recogniser.py runs those)."""

from __future__ import annotations

import tomllib

import numpy
from support.paths import EXAMPLES
from support.speaking import Speaker

from coldrt.dialog.dialog import DialogSession, Status
from coldrt.speech.audio import SAMPLE_RATE, Audio, audio_chunks, read_wav
from coldrt.speech.listening import listen
from coldrt.speech.recogniser import SpeechRecogniser

SPEECH = EXAMPLES / "speech"
SAYS = {entry["file"]: entry["say"] for entry in
        tomllib.loads((SPEECH / "manifest.toml").read_text(encoding="utf-8"))["recording"]}
TENDING = """#JSGF V1.0;
grammar tending;
public <utterance> = <piece>+ | yes | no;
<piece> = take a part from <place> | put it (in | on) <place> | then (in | on) <place> | on <place>
        | make <number> [parts] of type <letter>;
<place> = the feeder | the lathe | one of the mills | the out belt | mill (one | two) | the mills;
<number> = one | two | three | four | five;
<letter> = a | b | c;
"""


def test_an_instruction_a_pause_and_yes_are_two_turns_of_the_dialog(example_grammars, parallel_cell):
    grammar = example_grammars["machine_tending"].COMPILED
    session = DialogSession(grammar, cell=parallel_cell)
    recogniser = SpeechRecogniser.from_grammar_text(jsgf=TENDING)
    heard = list(listen(session, recogniser, audio_chunks(read_wav(SPEECH / "instruction_then_yes.wav")), at=5.0))
    ends = [index for index, step in enumerate(heard) if step.event is None]
    assert len(ends) == 2 and ends[1] == len(heard) - 1
    instruction, answer = SAYS["instruction_then_yes.wav"]
    first = [step.event.text for step in heard[: ends[0]] if step.event is not None]
    second = [step.event.text for step in heard[ends[0] + 1:] if step.event is not None]
    assert (" ".join(first), second) == (instruction, [answer])
    # each word reached the dialog as it was heard, before the pause, and the dialog took every one
    assert all(step.update.status is not Status.REJECTED for step in heard[: ends[0]])
    assert heard[ends[0]].update.confirmation is not None  # the pause: the dialog's turn
    assert heard[-1].update.accepted

    speaker = Speaker(DialogSession(grammar, cell=parallel_cell))
    speaker.utterance(instruction)
    assert heard[-1].update.task == speaker.utterance(answer).task is not None
    words = [step.event for step in heard if step.event is not None]
    assert all(5.0 <= word.start < word.finish for word in words)
    assert all(one.finish <= other.start for one, other in zip(words, words[1:]))


def test_the_last_utterance_ends_with_the_audio(example_grammars, parallel_cell):
    """A recording that stops while the person speaks: its words are heard and the utterance ends."""
    grammar = example_grammars["machine_tending"].COMPILED
    audio = read_wav(SPEECH / "instruction_then_yes.wav")
    cut = Audio(audio.samples[: round(3.2 * SAMPLE_RATE)], "cut")  # the instruction, without its pause
    heard = list(listen(DialogSession(grammar, cell=parallel_cell), SpeechRecogniser.from_grammar_text(jsgf=TENDING),
                        audio_chunks(cut)))
    assert heard[-1].event is None
    assert [step.event.text for step in heard if step.event is not None][:3] == ["make", "two", "parts"]


def test_silence_is_no_utterance(example_grammars, parallel_cell):
    grammar = example_grammars["machine_tending"].COMPILED
    silence = Audio(numpy.zeros(SAMPLE_RATE * 5, dtype=numpy.int16), "silence")
    recogniser = SpeechRecogniser.from_grammar_text(jsgf=TENDING)
    assert list(listen(DialogSession(grammar, cell=parallel_cell), recogniser, audio_chunks(silence))) == []
    assert not recogniser.in_speech


def test_an_utterance_of_noise_without_words_ends_nothing(example_grammars, parallel_cell):
    """Ten minutes of faint hiss: the voice detector opens an utterance in it now and then, but no word is
    heard, so the dialog is not asked to take a turn."""
    grammar = example_grammars["machine_tending"].COMPILED
    hiss = Audio(numpy.random.default_rng(0).normal(0, 30, SAMPLE_RATE * 600).astype(numpy.int16), "hiss")
    session = DialogSession(grammar, cell=parallel_cell)
    assert list(listen(session, SpeechRecogniser.from_grammar_text(jsgf=TENDING), audio_chunks(hiss))) == []
