"""Push-to-talk of coldc serve without a browser: the bundled recordings (examples/speech/) streamed
through CellView in the page's 100 ms binary frames, on a clock that follows the audio as the
server's clock follows a person speaking; and the protocol's bounds."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy
import pytest
from support.paths import EXAMPLES
from support.recognition import MISHEARD

from coldc.commands.push_to_talk import MAX_FRAME_BYTES, MAX_UTTERANCE_SECONDS
from coldc.commands.serve import CellView
from coldrt.cold.compiled import CompiledGrammar
from coldrt.sim.camera import OBJECT_SIZE, project
from coldrt.speech.audio import SAMPLE_RATE, Audio, audio_chunks, read_wav
from coldrt.speech.recogniser import SpeechRecogniser

SPEECH = EXAMPLES / "speech"
FRAME_SAMPLES = 1600  # the page's frames: 100 ms
SPOKEN = ("take a part from the feeder put it in the lathe then in one of the mills then on the out belt "
          "make four of type a")


class SettableClock:
    """The server's clock, set by the test: the audio's time while streaming, anything for a click."""

    def __init__(self, now: float):
        self.now = now

    def __call__(self) -> float:
        return self.now


def send(view: CellView, **message) -> list[dict]:
    return view.handle(json.dumps(message))


def frames(name: str, silence: float = 1.0) -> list[bytes]:
    """A bundled recording, then ``silence`` seconds of silence, in the page's frames."""
    audio = read_wav(SPEECH / name)
    padded = numpy.concatenate([audio.samples, numpy.zeros(round(silence * SAMPLE_RATE), numpy.int16)])
    return list(audio_chunks(Audio(padded, audio.source), FRAME_SAMPLES))


def talk(view: CellView, clock: SettableClock, pieces: list[bytes], at_time=None) -> list[list[dict]]:
    """Press at the clock's time, stream ``pieces`` with the clock following the audio (``at_time(now)``
    may send other messages meanwhile), then release; the replies to each message, in order."""
    start = clock.now
    replies = [send(view, type="talk")]
    fed = 0
    for piece in pieces:
        replies.append(view.handle(piece))
        fed += len(piece) // 2
        clock.now = start + fed / SAMPLE_RATE
        if at_time is not None:
            replies.append(at_time(clock.now))
    replies.append(send(view, type="release"))
    return replies


def of_type(replies: list[list[dict]], kind: str) -> list[dict]:
    return [reply for batch in replies for reply in batch if reply["type"] == kind]


@pytest.fixture
def clock():
    return SettableClock(100.0)


@pytest.fixture
def view(example_grammars, parallel_cell, clock):
    made = CellView(example_grammars["machine_tending"].COMPILED, parallel_cell, clock=clock)
    yield made
    made.close()


@pytest.fixture
def table_view(example_grammars, parallel_cell, table_scene, clock):
    made = CellView(example_grammars["pick_and_place"].COMPILED, parallel_cell, table_scene, clock=clock)
    yield made
    made.close()


def test_the_page_learns_that_the_grammar_can_be_spoken_to(view):
    assert view.start()[2] == {"type": "speech", "available": True, "message": None}


@MISHEARD
def test_a_spoken_instruction_is_heard_word_by_word_and_confirming_it_plans_it(view, clock):
    pieces = frames("demo_instruction.wav")
    replies = talk(view, clock, pieces)
    heard = of_type(replies, "heard")
    assert " ".join(word["text"] for word in heard) == SPOKEN
    # words reach the session while the audio still streams, each followed by the session's update
    streaming = [reply for batch in replies[1:len(pieces) - 10] for reply in batch]
    assert len([r for r in streaming if r["type"] == "heard"]) >= 20
    assert [r["type"] for r in streaming[:2]] == ["heard", "update"]
    # on the session's clock: from the press (100.0) on, in order, within the audio
    assert 100.0 <= heard[0]["start"] and heard[-1]["end"] <= 100.0 + len(pieces) * FRAME_SAMPLES / SAMPLE_RATE
    assert [w["start"] for w in heard] == sorted(w["start"] for w in heard)
    assert all(0 <= w["confidence"] <= 1 for w in heard)
    assert [e.time for e in view.session.events] == [w["start"] for w in heard]
    listening = of_type(replies, "listening")
    assert listening[0] == {"type": "listening", "active": True, "reason": None, "message": None}
    assert listening[-1]["active"] is False and listening[-1]["reason"] == "silence"  # the second of silence
    assert replies[-1] == []  # the release after the server's end: nothing more to say
    question = of_type(replies, "update")[-1]["question"]
    assert question["turn"] == "confirm" and "I will make 4 parts of type A" in question["text"]

    update, plan = send(view, type="word", text="yes")
    assert update["accepted"] and plan["plan"]["verification"]["ok"]
    [part_type] = view.session.current().task.types
    assert (part_type.name, part_type.count) == ("A", 4)
    assert [stage.machines for stage in part_type.route][:2] == [("lathe",), ("mill1", "mill2")]


@MISHEARD
def test_pointing_while_speaking_fuses_by_the_audio_clock(table_view, clock, table_scene):
    """'pick up this' with a click on the ball while 'this' is said: the gesture is fused, no question
    which object (the next test: the same click 5 s before the utterance is not)."""
    pieces = frames("pick_up_this.wav")
    said = SpeechRecogniser(table_view.grammar, names=table_view.microphone.names)  # where "this" is in the audio
    words = [word for piece in pieces for word in said.feed(piece)] + said.finish()
    this = next(word for word in words if word.text == "this")
    x, y, z = table_scene.object("ball").position
    u, v, _ = project(table_view.cameras["fixed"], [(x, y, z + OBJECT_SIZE)])[0]
    press = clock.now
    clicked: list[float] = []

    def click_during_this(now: float) -> list[dict]:
        if clicked or now < press + (this.start + this.finish) / 2:
            return []
        clicked.append(now)
        return send(table_view, type="click", x=u, y=v)

    replies = talk(table_view, clock, pieces, click_during_this)
    assert [w["text"] for w in of_type(replies, "heard")] == ["pick", "up", "this"]
    assert press + this.start <= clicked[0] <= press + this.finish + FRAME_SAMPLES / SAMPLE_RATE
    assert of_type(replies, "pointed")[0]["target"] == {"kind": "object", "name": "ball"}
    updates = of_type(replies, "update")
    assert [u["question"] for u in updates] == [None] * len(updates)  # no "which object?"
    assert "what: @object:ball" in updates[-1]["meaning"]


@MISHEARD
def test_a_click_far_from_the_words_in_time_is_not_fused(table_view, clock, table_scene):
    x, y, z = table_scene.object("ball").position
    u, v, _ = project(table_view.cameras["fixed"], [(x, y, z + OBJECT_SIZE)])[0]
    send(table_view, type="click", x=u, y=v)  # at 100.0
    clock.now = 105.0
    replies = talk(table_view, clock, frames("pick_up_this.wav"))
    assert [w["text"] for w in of_type(replies, "heard")] == ["pick", "up", "this"]
    updates = of_type(replies, "update")
    assert updates[-1]["question"]["turn"] == "gesture" and "what: none" in updates[-1]["meaning"]


def test_an_utterance_stops_at_the_cap_and_says_so(view):
    silence = bytes(MAX_FRAME_BYTES)  # a second
    assert send(view, type="talk")[0]["active"]
    for _ in range(MAX_UTTERANCE_SECONDS):
        assert view.handle(silence) == []
    [end] = view.handle(silence)
    assert end["type"] == "listening" and end["reason"] == "limit"
    assert end["message"].startswith("nothing was heard")  # 60 s of silence: no words to end the session with
    assert view.handle(silence) == []  # in flight before the page learnt of the end: dropped
    assert send(view, type="release") == []
    assert view.session.events == ()


@pytest.mark.parametrize("frame, message", [
    (bytes(3), "an audio frame is 16-bit samples (an even number of bytes)"),
    (bytes(MAX_FRAME_BYTES + 2), "an audio frame is 16-bit samples"),
])
def test_bad_frames_get_an_error(view, frame, message):
    send(view, type="talk")
    [reply] = view.handle(frame)
    assert reply["type"] == "error" and reply["message"].startswith(message)


def test_audio_and_release_need_a_talk_first_and_talk_is_not_twice(view):
    assert view.handle(bytes(320)) == [
        {"type": "error", "message": "audio frames come only between a talk message and its release"}]
    assert send(view, type="release") == [{"type": "error", "message": "release without a talk message before it"}]
    send(view, type="talk")
    assert send(view, type="talk") == [{"type": "error", "message": "already listening: release before talking again"}]
    [end] = send(view, type="release")
    assert end == {"type": "listening", "active": False, "reason": "released",
                   "message": "nothing was heard that the grammar can take: speak closer to the microphone, or type"}


def test_reset_while_speaking_drops_the_utterance(view, clock):
    pieces = frames("demo_instruction.wav")
    send(view, type="talk")
    heard = [reply for piece in pieces[:25] for reply in view.handle(piece) if reply["type"] == "heard"]
    assert heard, "2.5 s into the instruction some words were heard"
    dropped, update, plan = send(view, type="reset")
    assert dropped["type"] == "listening" and dropped["reason"] == "reset"
    assert view.session.events == () and plan["plan"] is None
    assert [view.handle(piece) for piece in pieces[25:]] == [[]] * len(pieces[25:])
    assert send(view, type="release") == []
    assert view.session.events == ()


def test_a_grammar_module_without_its_speech_grammar_disables_the_button(example_grammars, parallel_cell):
    grammar = example_grammars["machine_tending"].COMPILED
    unspoken = CompiledGrammar(replace(grammar.description, speech=()), grammar.tables, grammar.actions)
    view = CellView(unspoken, parallel_cell)
    try:
        speech = view.start()[2]
        assert speech["available"] is False and "was built without a recogniser's grammar" in speech["message"]
        [refused] = send(view, type="talk")  # a page that presses anyway
        assert refused["type"] == "error" and refused["message"].startswith("speech cannot be heard: the module")
    finally:
        view.close()
