"""The recogniser end to end on the bundled recordings (examples/speech/): words out of audio under each
example grammar's speech grammar, into a dialog session, to the same task the typed words give."""

from __future__ import annotations

import tomllib

import numpy
import pytest
from support.paths import EXAMPLES
from support.recognition import MISHEARD
from support.speaking import Speaker

from coldrt.cold.events import Word
from coldrt.dialog.dialog import DialogSession, Status
from coldrt.speech.audio import SAMPLE_RATE, Audio, audio_chunks, read_wav
from coldrt.speech.cell_names import names_of_cell, names_of_scene
from coldrt.speech.dictionary import PronouncingDictionary, spoken_name
from coldrt.speech.listening import Heard, listen
from coldrt.speech.recogniser import SpeechRecogniser

SPEECH = EXAMPLES / "speech"
SAYS = {entry["file"]: entry["say"] for entry in
        tomllib.loads((SPEECH / "manifest.toml").read_text(encoding="utf-8"))["recording"]}


# A recogniser adapts to the channel as it hears (the cepstral mean), so what it hears depends on what it
# heard before: each test makes its own, and hears the same as any other run of it.

@pytest.fixture
def tending(example_grammars, parallel_cell):
    """The machine-tending grammar with a new recogniser that knows the parallel cell's names."""
    grammar = example_grammars["machine_tending"].COMPILED
    return grammar, SpeechRecogniser(grammar, names=names_of_cell(parallel_cell))


@pytest.fixture
def placing(example_grammars, table_scene):
    """The pick-and-place grammar with a new recogniser that knows the table scene's objects."""
    grammar = example_grammars["pick_and_place"].COMPILED
    return grammar, SpeechRecogniser(grammar, names=names_of_scene(table_scene))


def heard_words(heard: list[Heard]) -> list[Word]:
    return [step.event for step in heard if step.event is not None]


def said(words: list[Word]) -> str:
    """The words as they were said: a cell's name heard as one word ("mill2") is said "mill two"."""
    dictionary = PronouncingDictionary.bundled()
    return " ".join(spoken_name(word.text, dictionary) or word.text for word in words)


def hear(session: DialogSession, recogniser: SpeechRecogniser, file: str, at: float = 0.0,
         samples_per_chunk: int = 1600) -> list[Heard]:
    return list(listen(session, recogniser, audio_chunks(read_wav(SPEECH / file), samples_per_chunk), at=at))


@MISHEARD
def test_the_demo_instruction_becomes_the_demo_task(tending, parallel_cell):
    grammar, recogniser = tending
    session = DialogSession(grammar, cell=parallel_cell)
    heard = hear(session, recogniser, "demo_instruction.wav")
    assert said(heard_words(heard)) == SAYS["demo_instruction.wav"][0]
    assert heard[-1].event is None and heard[-1].update.confirmation is not None
    answered = hear(session, recogniser, "yes.wav", at=10.0)
    assert answered[-1].update.accepted

    speaker = Speaker(DialogSession(grammar, cell=parallel_cell))
    speaker.utterance(SAYS["demo_instruction.wav"][0])
    typed = speaker.utterance("yes")
    assert answered[-1].update.task is not None
    assert answered[-1].update.task == typed.task


@MISHEARD
def test_feedback_arrives_word_by_word_while_the_instruction_is_spoken(tending, parallel_cell):
    grammar, recogniser = tending
    heard = hear(DialogSession(grammar, cell=parallel_cell), recogniser, "demo_instruction.wav")
    words = [step for step in heard if step.event is not None]
    assert heard.index(words[-1]) < len(heard) - 1  # the utterance ends after its words
    assert all(step.update.status is not Status.REJECTED for step in words)
    assert words[0].update.status is Status.INCOMPLETE


@MISHEARD
def test_an_instruction_a_pause_and_yes_are_two_utterances(tending, parallel_cell):
    grammar, recogniser = tending
    heard = hear(DialogSession(grammar, cell=parallel_cell), recogniser, "instruction_then_yes.wav")
    ends = [index for index, step in enumerate(heard) if step.event is None]
    assert len(ends) == 2
    first, second = heard[: ends[0]], heard[ends[0] + 1: ends[1]]
    instruction, answer = SAYS["instruction_then_yes.wav"]
    assert said(heard_words(first)) == instruction
    assert [w.text for w in heard_words(second)] == [answer]
    assert heard[ends[0]].update.confirmation is not None
    assert heard[-1].update.accepted and heard[-1].update.task is not None


@MISHEARD
def test_a_pick_and_place_command_becomes_its_frame(placing, table_scene):
    grammar, recogniser = placing
    session = DialogSession(grammar, scene=table_scene)
    heard = hear(session, recogniser, "pick_up_the_blue_box.wav")
    assert said(heard_words(heard)) == SAYS["pick_up_the_blue_box.wav"][0]
    typed = Speaker(DialogSession(grammar, scene=table_scene)).utterance(SAYS["pick_up_the_blue_box.wav"][0])
    assert heard[-1].update.frame is not None
    assert heard[-1].update.frame == typed.frame


def test_words_carry_audio_clock_times_and_confidences(placing, table_scene):
    grammar, recogniser = placing
    heard = hear(DialogSession(grammar, scene=table_scene), recogniser, "pick_up_the_blue_box.wav", at=100.0)
    words = heard_words(heard)
    duration = read_wav(SPEECH / "pick_up_the_blue_box.wav").duration
    assert all(100.0 <= w.start < w.finish <= 100.0 + duration for w in words)
    assert all(one.finish <= other.start for one, other in zip(words, words[1:]))
    assert all(w.confidence is not None and 0.0 <= w.confidence <= 1.0 for w in words)
    assert {w.modality for w in words} == {"speech"}


def test_any_chunk_size_gives_the_same_words(placing, table_scene):
    grammar, _ = placing
    names = names_of_scene(table_scene)
    by_size = {size: [(w.text, w.start) for w in heard_words(
        hear(DialogSession(grammar, scene=table_scene), SpeechRecogniser(grammar, names=names),
             "pick_up_the_blue_box.wav", samples_per_chunk=size))] for size in (7, 333, 480, 16000)}
    assert len({tuple(words) for words in by_size.values()}) == 1
    assert by_size[480]


def test_minutes_of_silence_give_no_words_and_no_utterance(placing, table_scene):
    grammar, recogniser = placing
    silence = Audio(numpy.zeros(SAMPLE_RATE * 600, dtype=numpy.int16), "silence")
    assert list(listen(DialogSession(grammar, scene=table_scene), recogniser, audio_chunks(silence, 16000))) == []
    assert recogniser.clock == pytest.approx(600.0)


def test_noise_without_speech_gives_no_words(placing, table_scene):
    grammar, recogniser = placing
    hiss = numpy.random.default_rng(0).normal(0, 30, SAMPLE_RATE * 20).astype(numpy.int16)
    heard = list(listen(DialogSession(grammar, scene=table_scene), recogniser, audio_chunks(Audio(hiss, "hiss"))))
    assert heard_words(heard) == []

