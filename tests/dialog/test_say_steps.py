"""`TIME say FILE.wav` in session files and `say FILE.wav` typed: a recording heard word by word into the
session, written back as the session lines that replay it, and the mistakes in such a step."""

import pytest
from support.paths import CELLS, EXAMPLES

from coldc.api import compile_grammar, load_cell
from coldrt.cold.events import Word
from coldrt.diagnostics import DiagnosticError
from coldrt.dialog.dialog import DialogSession
from coldrt.dialog.session_file import StepError, exchanges, read_session, read_typed, render

SPEECH = EXAMPLES / "speech"


@pytest.fixture(scope="module")
def machine_tending(tmp_path_factory):
    return compile_grammar(EXAMPLES / "machine_tending.cold", tmp_path_factory.mktemp("grammar")).compiled


@pytest.fixture(scope="module")
def parallel():
    return load_cell(CELLS / "parallel.toml")


def test_a_say_step_is_relative_to_the_session_file_and_starts_the_audio_clock(machine_tending, parallel, tmp_path):
    session_file = tmp_path / "spoken.session"
    (steps,) = read_session(f"2.5 say {SPEECH / 'yes.wav'}\n", str(session_file), machine_tending.description,
                            cell=parallel)
    assert steps.spoken is not None and steps.spoken.start == 2.5 and 0.3 < steps.spoken.seconds < 2
    relative = read_session("0 say ../speech/yes.wav\n", str(EXAMPLES / "sessions" / "x.session"),
                            machine_tending.description, cell=parallel)
    assert relative[0].spoken is not None and relative[0].spoken.path.resolve() == (SPEECH / "yes.wav").resolve()


def test_a_missing_or_broken_recording_is_reported_at_its_line_and_column(machine_tending, tmp_path):
    (tmp_path / "noise.wav").write_text("not audio", encoding="utf-8")
    with pytest.raises(DiagnosticError) as raised:
        read_session("0.0 word take\n1.0 say nowhere.wav\n2.0 say noise.wav\n", str(tmp_path / "s.session"),
                     machine_tending.description)
    places = [(d.span.line, d.span.col) for d in raised.value.diagnostics]
    assert places == [(2, 9), (3, 9)]
    assert "no such file" in raised.value.diagnostics[0].message
    assert "not a WAV file" in raised.value.diagnostics[1].message


def test_a_typed_say_line_is_one_step(machine_tending):
    (step,) = read_typed(f"say {SPEECH / 'yes.wav'}", 4.0, machine_tending.description)
    assert step.spoken is not None and step.spoken.start == 4.0
    with pytest.raises(StepError, match="no such file"):
        read_typed("say missing.wav", 0.0, machine_tending.description)
    assert read_typed("say the lathe", 0.0, machine_tending.description)[0].event is not None  # words, not a file


def test_what_is_heard_replays_as_a_session_file_to_the_same_updates(machine_tending, parallel, tmp_path):
    """The steps a recording gives are written as session lines; read back and typed into a new
    session (no recogniser), they give the same updates."""
    steps = read_session("0.0 say ../speech/demo_instruction.wav\n7.0 say ../speech/yes.wav\n",
                         str(EXAMPLES / "sessions" / "spoken.session"), machine_tending.description, cell=parallel)
    heard = list(exchanges(DialogSession(machine_tending, cell=parallel), steps))
    assert sum(step.event is not None for step, _ in heard) > 10 and heard[-1][0].action == "end"
    written = "".join(f"{step.text}\n" for step, _ in heard)
    replayed = read_session(written, str(tmp_path / "replay.session"), machine_tending.description, cell=parallel)
    again = list(exchanges(DialogSession(machine_tending, cell=parallel), replayed))
    assert [render(update) for _, update in again] == [render(update) for _, update in heard]


def test_a_word_may_carry_its_end_time_and_only_a_word(machine_tending, parallel):
    (step,) = read_session("1.5-1.75 speech lathe 0.9\n", "s.session", machine_tending.description, cell=parallel)
    assert step.event == Word("lathe", 1.5, 1.75, 0.9, "speech")
    for line, message in [("2-1 word lathe", "ends after it starts"), ("1-x word lathe", "starts with its time"),
                          ("1-2 point machine:lathe", "only a word has an end time")]:
        with pytest.raises(DiagnosticError, match=message):
            read_session(line + "\n", "s.session", machine_tending.description, cell=parallel)
