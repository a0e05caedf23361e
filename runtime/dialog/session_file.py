"""Session files, typed input and the text form of dialog updates: what ``coldc repl`` reads and prints.

A session file replays a conversation, one step a line (docs/runtime.md §5):
``0.0 word put`` (``0.0 word put 0.4``: with its confidence; ``0.0-0.2 word put``: with its end), ``0.4 point box3``,
``0.9 point location:spot2``, ``1.2 panel stop``, ``2.0 end``, ``undo``, ``reset``, and
``0.0 say instruction.wav``: a recording (relative to the session file) whose audio clock starts at that
time, heard through the speech recogniser word by word (docs/speech.md); ``#`` starts a comment. The
same steps come from typed input, where a line is words and gestures written ``@point(box3)``, or
``say FILE.wav``. Both are read into :class:`SessionStep` values, so the repl and the tests replay them the
same way, and every mistake in a file is a diagnostic with file:line:col.
The text form of an update (:func:`render`) is deterministic: transcripts compare it byte for byte.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING
from weakref import WeakKeyDictionary

from coldrt.cell.cell import Cell, LocationKind
from coldrt.cold.events import Event, Gesture, Press, Word
from coldrt.cold.meaning import Record, Relation, RouteStage, Selection, Symbol, Target, Value
from coldrt.cold.tables import GrammarDescription, NoSpeechGrammar
from coldrt.diagnostics import DiagnosticError, Span, error
from coldrt.dialog.dialog import DialogSession, DialogUpdate, Status
from coldrt.dialog.questions import Question
from coldrt.dialog.referents import SCENE_KIND
from coldrt.limits import SourceKind, SourceRefused, read_source_text
from coldrt.spatial.scene import ObjectScene
from coldrt.speech.audio import AudioError, audio_chunks, read_wav

if TYPE_CHECKING:
    from coldrt.speech.recogniser import SpeechRecogniser

ACTIONS = ("end", "undo", "reset")
"""Steps that are not events: the end of an utterance, undo of the last step, starting over."""

SAY = "say"
"""The step that plays a recording through the speech recogniser (``TIME say FILE.wav``)."""

HEARING_ERRORS = (AudioError, NoSpeechGrammar)
"""What hearing a ``say`` step can raise: its file changed since it was read, or the grammar's module
was built without a speech grammar. Both messages are for the user as they are."""


@dataclass(frozen=True)
class SpokenFile:
    """A recording a ``say`` step plays; its audio clock starts at ``start`` seconds of the session."""

    path: Path
    start: float
    seconds: float  # its duration


@dataclass(frozen=True)
class SessionStep:
    """One line of a session: an event, one of :data:`ACTIONS` (``event`` None), or a recording to hear."""

    text: str  # the line as written, for the transcript
    event: Event | None = None
    action: str | None = None
    spoken: SpokenFile | None = None


class StepError(ValueError):
    """A step that cannot be read; ``column`` (1-based) is where in its line."""

    def __init__(self, message: str, column: int = 1):
        super().__init__(message)
        self.column = column


def read_session(text: str, path: str, grammar: GrammarDescription, scene: ObjectScene | None = None,
                 cell: Cell | None = None) -> tuple[SessionStep, ...]:
    """The steps of a session file; raises DiagnosticError listing every line that cannot be read.
    ``scene`` and ``cell`` let a gesture leave out the kind of a target they name."""
    steps, problems = [], []
    folder = Path(path).parent
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].rstrip()
        if not body.strip():
            continue
        indent = len(body) - len(body.lstrip())
        try:
            steps.append(read_step(body.strip(), grammar, scene, cell, folder))
        except StepError as problem:
            problems.append(error(str(problem), Span(path, number, indent + problem.column)))
    if problems:
        raise DiagnosticError(problems)
    return tuple(steps)


def load_session(path: str | Path, grammar: GrammarDescription, scene: ObjectScene | None = None,
                 cell: Cell | None = None) -> tuple[SessionStep, ...]:
    try:
        text = read_source_text(path, SourceKind.SESSION)
    except SourceRefused as problem:
        raise DiagnosticError([error(f"cannot read the session file: {problem.reason}", Span(str(path), 1, 1))]
                              ) from None
    return read_session(text, str(path), grammar, scene, cell)


def read_step(line: str, grammar: GrammarDescription, scene: ObjectScene | None = None,
              cell: Cell | None = None, folder: Path | None = None) -> SessionStep:
    """One session-file line: ``[TIME] end|undo|reset``, ``TIME word TEXT`` / ``TIME MODALITY VALUE`` or
    ``TIME say FILE.wav`` (a relative FILE is in ``folder``)."""
    parts = line.split()
    if len(parts) == 1 and parts[0] in ACTIONS:
        return SessionStep(line, action=parts[0])
    time, end = _times(parts[0])
    if len(parts) == 2 and parts[1] in ACTIONS:
        return SessionStep(line, action=parts[1])
    if len(parts) < 3:
        raise StepError("a step is TIME word TEXT, TIME MODALITY VALUE, TIME say FILE.wav, or TIME end",
                        len(line) + 1)
    column = line.index(parts[1], len(parts[0])) + 1
    value_column = line.index(parts[2], column + len(parts[1]) - 1) + 1
    if parts[1] == SAY:
        return SessionStep(line, spoken=_spoken(line[value_column - 1:], time, folder, value_column))
    event = make_event(parts[1], parts[2], time, grammar, scene, value_column, cell)
    if end is not None:
        if not isinstance(event, Word):
            raise StepError("only a word has an end time (START-END); a gesture or a symbol has one time")
        event = replace(event, end=end)
    if len(parts) > 3:
        extra_column = line.index(parts[3], value_column + len(parts[2]) - 1) + 1
        if not isinstance(event, Word) or len(parts) > 4:
            raise StepError("one event a line: write each word on its own line", extra_column)
        event = replace(event, confidence=_confidence(parts[3], extra_column))
    return SessionStep(line, event=event)


def _times(text: str) -> tuple[float, float | None]:
    """A step's time, or a word's start and end written ``START-END`` (as a recording's words are)."""
    start, dash, end = text.partition("-") if not _is_number(text) else (text, "", "")
    times = []
    for part in (start, end) if dash else (start,):
        if not _is_number(part):
            raise StepError(f"a step starts with its time in seconds (or is one of {', '.join(ACTIONS)}), "
                            f"not {text!r}")
        value = float(part)
        if not math.isfinite(value) or value < 0:
            raise StepError(f"a time is a finite number of seconds >= 0, not {text!r}")
        times.append(value)
    if dash and times[1] < times[0]:
        raise StepError(f"a word ends after it starts, not at {text!r}")
    return times[0], times[1] if dash else None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _spoken(file: str, time: float, folder: Path | None, column: int) -> SpokenFile:
    """The recording of a ``say`` step, read once now so that a missing or unreadable file is reported
    where it is named."""
    path = Path(file)
    if folder is not None and not path.is_absolute():
        path = folder / path
    try:
        audio = read_wav(path)
    except AudioError as problem:
        raise StepError(str(problem), column) from None
    return SpokenFile(path, time, audio.duration)


def _confidence(text: str, column: int) -> float:
    """A word's confidence, the number after it: 0 to 1."""
    try:
        confidence = float(text)
    except ValueError:
        raise StepError("one event a line: write each word on its own line (a number after a word is its"
                        " confidence)", column) from None
    if not 0 <= confidence <= 1:  # also false for nan
        raise StepError(f"a word's confidence is a number from 0 to 1, not {text!r}", column)
    return confidence


def make_event(modality: str, value: str, time: float, grammar: GrammarDescription, scene: ObjectScene | None,
               column: int = 1, cell: Cell | None = None) -> Event:
    """The event of a modality and a value: ``word``/a words modality and a word, a gesture modality
    and ``[KIND:]NAME``, anything else a symbol (an undeclared modality is left for the session to
    report, so that a replay shows how the session answers it)."""
    if modality == "word":
        return Word(value, time)
    declared = next((m for m in grammar.modalities if m.name == modality), None)
    if declared is None or declared.kind == "symbols":
        return Press(modality, value, time)
    if declared.kind == "words":
        return Word(value, time, modality=modality)
    kind, _, name = value.rpartition(":")
    if not name:
        raise StepError(f"a gesture names its target: {modality} [KIND:]NAME", column)
    if not kind:
        kind = _target_kind(declared.values, name, scene, cell, modality, column)
    return Gesture(modality, Target(kind, name), time)


def _target_kind(kinds: tuple[str, ...], name: str, scene: ObjectScene | None, cell: Cell | None, modality: str,
                 column: int) -> str:
    """The kind of a target written without one: the modality's only kind, a scene object's, or what the
    cell's location of that name is (a ``machine``, else a ``location``, as a click on it is)."""
    if len(kinds) == 1:
        return kinds[0]
    if SCENE_KIND in kinds and scene is not None and scene.object(name) is not None:
        return SCENE_KIND
    place = next((location for location in cell.locations if location.name == name), None) if cell else None
    if place is not None:
        kind = "machine" if place.kind is LocationKind.MACHINE else "location"
        if kind in kinds:
            return kind
    raise StepError(f"say which kind {name!r} is: {' or '.join(f'{k}:{name}' for k in kinds)} "
                    f"(modality {modality!r} carries several)", column)


_GESTURE = re.compile(r"@([A-Za-z_][A-Za-z0-9_]*)\(([^()\s]+)\)")


def read_typed(line: str, time: float, grammar: GrammarDescription, scene: ObjectScene | None = None,
               spacing: float = 0.3, cell: Cell | None = None) -> tuple[SessionStep, ...]:
    """Typed input: words and ``@modality(value)`` gestures or symbols, ``spacing`` seconds apart.
    A line of only ``end``, ``undo`` or ``reset`` is that action; ``say FILE.wav`` hears the recording."""
    stripped = line.strip()
    if stripped in ACTIONS:
        return (SessionStep(stripped, action=stripped),)
    said = stripped.split(maxsplit=1)
    if len(said) == 2 and said[0] == SAY and said[1].lower().endswith(".wav"):
        return (SessionStep(stripped, spoken=_spoken(said[1], time, None, len(SAY) + 2)),)
    steps = []
    for index, token in enumerate(stripped.split()):
        at = time + index * spacing
        gesture = _GESTURE.fullmatch(token)
        if gesture is not None:
            event = make_event(gesture.group(1), gesture.group(2), at, grammar, scene, cell=cell)
        elif token.startswith("@"):
            raise StepError(f"a gesture is written @modality(target), e.g. @point(box3), not {token!r}")
        else:
            event = Word(token, at)
        steps.append(SessionStep(token, event=event))
    return tuple(steps)


def play(session: DialogSession, step: SessionStep) -> DialogUpdate:
    if step.action == "end":
        return session.end()
    if step.action == "undo":
        return session.undo()
    if step.action == "reset":
        return session.reset()
    if step.event is None:
        raise ValueError(f"{step.text!r} is neither an event nor one of {', '.join(ACTIONS)}"
                         + (" (a recording is heard by exchanges())" if step.spoken else ""))
    return session.feed(step.event)


def exchanges(session: DialogSession, steps: Iterable[SessionStep]) -> Iterator[tuple[SessionStep, DialogUpdate]]:
    """Each step played, with the update it gave. A ``say`` step is heard word by word: it gives one
    step per word the recogniser made stable and one per end of utterance, each written as the
    session-file line that would replay it (``1.52-1.8 speech lathe 0.97``, ``3.1 end``)."""
    for step in steps:
        if step.spoken is None:
            yield step, play(session, step)
        else:
            yield from hear(session, step.spoken)


_RECOGNISERS: WeakKeyDictionary[DialogSession, SpeechRecogniser] = WeakKeyDictionary()
"""One recogniser per session (it is slow to start), made when the session first hears a recording."""


def hear(session: DialogSession, spoken: SpokenFile) -> Iterator[tuple[SessionStep, DialogUpdate]]:
    """A recording through the session's recogniser into the session (see :func:`exchanges`)."""
    from coldrt.speech.listening import listen

    recogniser = _RECOGNISERS.get(session)
    if recogniser is None:
        recogniser = _RECOGNISERS[session] = speech_recogniser(session)
    for heard in listen(session, recogniser, audio_chunks(read_wav(spoken.path)), at=spoken.start):
        if heard.event is None:
            yield SessionStep(f"{recogniser.clock:g} end", action="end"), heard.update
        else:
            yield SessionStep(heard_text(heard.event), event=heard.event), heard.update


def speech_recogniser(session: DialogSession) -> SpeechRecogniser:
    """A recogniser for the session's grammar that also knows the names of its cell's or scene's places."""
    from coldrt.speech.cell_names import names_of_places
    from coldrt.speech.recogniser import SpeechRecogniser

    return SpeechRecogniser(session.grammar, names=names_of_places(session.cell, session.scene))


def heard_text(word: Word) -> str:
    """A word the recogniser heard, as the session-file line that replays it."""
    confidence = f" {word.confidence:g}" if word.confidence is not None else ""
    end = f"-{word.end:g}" if word.end is not None else ""
    return f"{word.start:g}{end} {word.modality or 'word'} {word.text}{confidence}"


def transcript(session: DialogSession, steps: tuple[SessionStep, ...]) -> str:
    """Every step and the update it gave, as text (what ``coldc repl --script`` prints)."""
    return "".join(exchange_text(step, update) for step, update in exchanges(session, steps))


def exchange_text(step: SessionStep, update: DialogUpdate) -> str:
    """One step of a transcript: the step as written, then its update."""
    return f"> {step.text}\n{render(update)}\n"


# --- the text form of updates ----------------------------------------------------------------------------

_SHOWN_HINTS = 10


def render(update: DialogUpdate) -> str:
    """An update as indented lines, the fields that say something only."""
    lines = [f"status: {update.status.value}" + (" (accepted)" if update.accepted else "")]
    if update.message:
        lines.append(f"message: {update.message}")
    for text in update.feedback:
        lines.append(f"says: {text}")
    for note in update.notes:
        lines.append(f"note: {note}")
    if update.ignored:
        lines.append("ignored: " + "; ".join(f"'{stretch}'" for stretch in update.ignored))
    if update.question is not None:
        lines.append(f"asks: {_question(update.question)}")
    if update.frame is not None:
        lines.append(f"frame: {show(update.frame)}")
    elif update.partial and update.status is not Status.REJECTED:
        lines.append("partial: " + "; ".join(f"{rule} = {show(value)}" for rule, value in update.partial))
    for reference in update.references:
        objects = " or ".join(reference.objects) or "nothing"
        reason = f" ({reference.reason})" if reference.reason else ""
        lines.append(f"reference: {_path(reference.path)} -> {reference.outcome.value}: {objects}{reason}")
    if update.open_slots:
        lines.append("open: " + ", ".join(_path(p) for p in update.open_slots))
    for gesture in update.unbound:
        lines.append(f"unbound: @{gesture.modality}({gesture.target.kind}:{gesture.target.name}) at {gesture.time:g} s")
    for word in update.unsure:
        lines.append(f"unsure: {word.text!r} at {word.start:g} s, confidence {word.confidence:g}")
    if update.task is not None:
        lines.append(f"task: {_task(update.task)}")
    lines.append(f"expects: {_expected(update)}")
    return "".join(f"  {line}\n" for line in lines)


def _question(question: Question) -> str:
    text = f"[{question.turn}] {question.text}"
    if question.options:
        text += f" ({' or '.join(question.options)})"
    if question.expect:
        text += f" -- expects {question.expect}"
    return text


def _expected(update: DialogUpdate) -> str:
    """What may come next, most useful first (the parser session's hints), at most ten, then the end."""
    expected = update.expected
    shown = list(expected.hints[:_SHOWN_HINTS])
    more = len(expected.hints) - len(shown)
    parts = [", ".join(shown) + (f" (+{more} more)" if more else "")] if shown else []
    if expected.end:
        parts.append("(end)")
    return "; ".join(parts) or "nothing"


def _path(path: tuple) -> str:
    return ".".join(str(step) for step in path) or "(frame)"


def _task(task) -> str:
    types = "; ".join(f"{t.name} x{t.count}: " + " -> ".join("|".join(s.machines) for s in t.route)
                      for t in task.types)
    order = f", groups {' then '.join('+'.join(g) for g in task.groups)} ({task.transition.value})" if task.groups \
        else ", types mixed"
    return types + order


def show(value: Value) -> str:
    """A frame value written the way COLD writes values (``{act: #place, what: box3}``)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Symbol):
        return f"#{value.name}"
    if isinstance(value, str):
        return ascii(value)
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, Target):
        return f"@{value.kind}:{value.name}"
    if isinstance(value, tuple):
        return "[" + ", ".join(show(item) for item in value) + "]"
    if isinstance(value, Record):
        return "{" + ", ".join(f"{key}: {show(item)}" for key, item in value.entries) + "}"
    if isinstance(value, Selection):
        said = [(name, getattr(value, name)) for name in ("kind", "name", "color", "shape", "size", "where", "which")]
        return "select(" + ", ".join(f"{name}: {show(item)}" for name, item in said if item is not None) + ")"
    if isinstance(value, Relation):
        frame = f", frame: {show(value.frame)}" if value.frame is not None else ""
        return f"{value.relation.value}({show(value.ref)}{frame})"
    if isinstance(value, RouteStage):
        return "stage(" + ", ".join(show(m) for m in value.machines) + ")"
    return ascii(value)


# --- the interactive loop and loading a built module -------------------------------------------------------


def import_grammar(module_path: str | Path):
    """The ``COMPILED`` grammar of a module ``coldc build`` wrote (imported under its own name)."""
    import importlib.util

    path = Path(module_path)
    spec = importlib.util.spec_from_file_location(f"coldgrammar_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"{path} is not a Python module")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.COMPILED


def interact(session: DialogSession, lines, echo, scene: ObjectScene | None = None,
             word_by_word: bool = False, shown: Callable[[tuple[SessionStep, ...]], str] | None = None,
             start: float = 0.0) -> None:
    """The repl: each typed line is fed word by word and, unless ``word_by_word``, ends the utterance;
    in word-by-word mode an empty line ends it (a recording heard ends its own utterances). Time runs
    from ``start``, 0.3 s a token, a recording's length, 1 s between lines, so typed gestures fall
    inside the windows of the words next to them. ``shown`` plays a line's steps and writes them
    (default: each step and its update as text)."""
    time = start
    for line in lines:
        try:
            steps = read_typed(line, time, session.description, scene, cell=session.cell)
        except StepError as problem:
            echo(f"  error: {problem}")
            continue
        if not line.strip() and word_by_word:
            steps = (SessionStep("end", action="end"),)
        elif steps and steps[-1].event is not None and not word_by_word:
            steps += (SessionStep("end", action="end"),)
        try:
            if shown is not None:
                echo(shown(steps).rstrip("\n"))
            for step, update in exchanges(session, steps) if shown is None else ():
                echo(f"> {step.text}")
                echo(render(update).rstrip("\n"))
        except HEARING_ERRORS as problem:
            echo(f"  error: {problem}")
        time += 0.3 * len(steps) + 1.0 + sum(step.spoken.seconds for step in steps if step.spoken)
