"""Replaying a corpus of phrasings through a grammar's dialog and judging every outcome (issue 13, §2).

A corpus file (``examples/corpus/*.toml``, format in ``examples/corpus/README.md``) lists what people
say — one or several turns of typed input, pointing written ``@point(kind:name)`` among the words —
and what each must yield: a machine-tending task, a pick-and-place command, or the slot the dialog
must ask about because the person left it open. :func:`replay` plays one phrasing in a fresh
:class:`coldrt.dialog.dialog.DialogSession` exactly as a person would: each turn's tokens, then the end
of the utterance; after the last turn a pending confirmation is answered "yes". It then sorts the
phrasing into one of four verdicts. The worst is :attr:`Verdict.CONFIRMED_WRONG`: the dialog accepted
something the person did not ask for — the failure a robot cell must never have — so any accepted
instruction that differs from the expected one counts there, whatever happened after it.

Everything is deterministic: events are timed from the turn's position alone, and the sessions are
fresh for every phrasing.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import click

from coldc.api import compile_grammar, load_cell
from coldrt.cell.cell import Cell
from coldrt.cell.task import Task
from coldrt.cold.compiled import CompiledGrammar
from coldrt.cold.events import Word
from coldrt.diagnostics import DiagnosticError, Span, error
from coldrt.dialog.dialog import DialogSession, DialogUpdate
from coldrt.dialog.outcome import command_json
from coldrt.dialog.session_file import StepError, play, read_typed
from coldrt.sourcetext import TomlDocument, TomlSyntaxError, parse_toml
from coldrt.spatial.scene import ObjectScene
from coldrt.spatial.scene_file import load_scene

WORD_SPACING = 0.3
"""Seconds between the tokens of a turn, as typed input spaces them."""

TURN_GAP = 1.0
"""Seconds of silence between turns (longer than any fusion window of the bundled grammars)."""

ORDERS = ("free", "finished", "entered")

# --- what a phrasing must yield ----------------------------------------------------------------------


@dataclass(frozen=True)
class JobOutcome:
    """One part type of a task: its count and its route, each stage the set of alternative machines."""

    type: str
    count: int
    route: tuple[frozenset[str], ...]

    def text(self) -> str:
        stages = " -> ".join("|".join(sorted(stage)) for stage in self.route)
        return f"{self.type} x{self.count}: {stages}"


@dataclass(frozen=True)
class TaskOutcome:
    """A machine-tending task as a person would judge it: the jobs and the order between them.

    The order says nothing when there is one job, so a single job is always ``free``; freely mixed
    jobs are compared as a set (kept sorted by type), ordered ones in their order."""

    jobs: tuple[JobOutcome, ...]
    order: str

    @classmethod
    def of(cls, jobs: Iterable[JobOutcome], order: str) -> TaskOutcome:
        jobs = tuple(jobs)
        if len(jobs) < 2:
            order = "free"
        if order == "free":
            jobs = tuple(sorted(jobs, key=lambda job: job.type))
        return cls(jobs, order)

    @classmethod
    def of_task(cls, task: Task) -> TaskOutcome:
        jobs = [JobOutcome(t.name, t.count, tuple(frozenset(stage.machines) for stage in t.route)) for t in task.types]
        order = task.transition.value if task.groups else "free"
        if task.groups:  # the groups' order is the order of production
            position = {name: index for index, group in enumerate(task.groups) for name in group}
            jobs.sort(key=lambda job: position.get(job.type, len(position)))
        return cls.of(jobs, order)

    def text(self) -> str:
        return "; ".join(job.text() for job in self.jobs) + (f" ({self.order})" if self.order != "free" else "")


@dataclass(frozen=True)
class CommandOutcome:
    """A pick-and-place command: the act, the scene object it is about and where it goes.

    ``destination`` is ``(relation, object or location name)``, or None when the command has none."""

    act: str
    object: str | None
    destination: tuple[str, str | None] | None = None

    def text(self) -> str:
        where = f" {self.destination[0]} {self.destination[1]}" if self.destination else ""
        return f"{self.act} {self.object}{where}"


Outcome = TaskOutcome | CommandOutcome


@dataclass(frozen=True)
class Phrasing:
    """One line of a corpus: what is said, turn by turn, and what it must yield.

    Exactly one of ``outcome`` (the instruction that must be accepted last) and ``asks`` (the slot the
    dialog must be asking about at the end) is set; ``earlier`` are the instructions that must be
    accepted before, in order (a route taught first, an object picked before "it")."""

    where: Span
    category: str
    turns: tuple[str, ...]
    outcome: Outcome | None
    asks: str | None
    earlier: tuple[Outcome, ...]
    cell: str | None  # the name of one of the corpus's cells

    @property
    def text(self) -> str:
        return " / ".join(self.turns)

    @property
    def expected(self) -> str:
        return f"asks about {self.asks}" if self.asks else self.outcome.text() if self.outcome else "?"


@dataclass(frozen=True)
class Corpus:
    path: Path
    grammar: Path
    cells: Mapping[str, Path]
    scene: Path | None
    phrasings: tuple[Phrasing, ...]


# --- reading a corpus file ------------------------------------------------------------------------------


_PHRASING_KEYS = {"category", "say", "task", "command", "asks", "earlier", "cell"}


class _Reader:
    """Reads a corpus file, collecting every mistake at its ``file:line:col``."""

    def __init__(self, document: TomlDocument):
        self.document = document
        self.problems: list = []

    def fail(self, message: str, path: tuple, *, at_key: bool = False) -> None:
        span = self.document.key_span(path) if at_key else self.document.span(path)
        self.problems.append(error(message, span))

    def corpus(self, file: Path) -> Corpus:
        data = self.document.data
        here = file.parent
        grammar = data.get("grammar")
        if not isinstance(grammar, str):
            self.fail("a corpus names its grammar: grammar = \"path/to/grammar.cold\"", ("grammar",))
        cells = data.get("cells", {})
        if not isinstance(cells, dict) or not all(isinstance(v, str) for v in cells.values()):
            self.fail("[cells] maps a short name to a cell file", ("cells",))
            cells = {}
        default_cell = data.get("cell")
        if default_cell is not None and default_cell not in cells:
            self.fail(f"cell {default_cell!r} is not one of [cells]", ("cell",))
        scene = data.get("scene")
        if scene is not None and not isinstance(scene, str):
            self.fail("scene is the path of a scene file", ("scene",))
            scene = None
        raw = data.get("phrasing", [])
        if not isinstance(raw, list) or not raw:
            self.fail("a corpus has at least one [[phrasing]]", ("phrasing",))
            raw = []
        phrasings = []
        for index, entry in enumerate(raw):
            phrasing = self.phrasing(index, entry, cells, default_cell, is_cell_domain=bool(cells))
            if phrasing is not None:
                phrasings.append(phrasing)
        if self.problems:
            raise DiagnosticError(tuple(self.problems))
        return Corpus(file, here / str(grammar), {name: here / p for name, p in cells.items()},
                      here / scene if scene else None, tuple(phrasings))

    def phrasing(self, index: int, entry: Any, cells: Mapping[str, str], default_cell: str | None,
                 is_cell_domain: bool) -> Phrasing | None:
        path: tuple = ("phrasing", index)
        if not isinstance(entry, dict):
            self.fail("a phrasing is a table", path)
            return None
        for key in sorted(set(entry) - _PHRASING_KEYS):
            self.fail(f"unknown key {key!r} (a phrasing has {', '.join(sorted(_PHRASING_KEYS))})", (*path, key),
                      at_key=True)
        say = entry.get("say")
        turns = (say,) if isinstance(say, str) else tuple(say) if isinstance(say, list) else ()
        if not turns or not all(isinstance(turn, str) and turn.strip() for turn in turns):
            self.fail("say is what the person says: a string, or a list of turns", (*path, "say"))
        category = entry.get("category")
        if not isinstance(category, str) or not category:
            self.fail("every phrasing has a category", (*path, "category"))
        cell = entry.get("cell", default_cell)
        if cell is not None and cell not in cells:
            self.fail(f"cell {cell!r} is not one of [cells]", (*path, "cell"))
        elif is_cell_domain and cell is None:
            self.fail("which cell? give the phrasing a cell, or the corpus a default cell = \"name\"", path)
        result_key = "task" if is_cell_domain else "command"
        given = [key for key in ("task", "command", "asks") if key in entry]
        if len(given) != 1 or given[0] not in (result_key, "asks"):
            self.fail(f"a phrasing has either {result_key} (what it must yield) or asks (the slot the dialog "
                      "must ask about)", path)
            return None
        read = self.task if is_cell_domain else self.command
        outcome = read(entry[result_key], (*path, result_key)) if result_key in entry else None
        asks = entry.get("asks")
        if asks is not None and not isinstance(asks, str):
            self.fail("asks names a slot: count, type, route, what, where or gesture", (*path, "asks"))
        earlier_raw = entry.get("earlier", [])
        if not isinstance(earlier_raw, list):
            self.fail("earlier is a list of what must be accepted before", (*path, "earlier"))
            earlier_raw = []
        earlier = tuple(read(item, (*path, "earlier", position)) for position, item in enumerate(earlier_raw))
        return Phrasing(self.document.written_at(path), str(category), turns, outcome, asks,
                        tuple(e for e in earlier if e is not None), cell)

    def task(self, value: Any, path: tuple) -> TaskOutcome | None:
        if not isinstance(value, dict) or not isinstance(value.get("types"), list) or not value["types"]:
            self.fail("a task is { types = [...], order = \"free\" | \"finished\" | \"entered\" }", path)
            return None
        order = value.get("order", "free")
        if order not in ORDERS:
            self.fail(f"order is one of {', '.join(ORDERS)}", (*path, "order"))
        jobs = []
        for index, job in enumerate(value["types"]):
            route = job.get("route") if isinstance(job, dict) else None
            if (not isinstance(job, dict) or not isinstance(job.get("type"), str)
                    or not isinstance(job.get("count"), int) or not isinstance(route, list) or not route
                    or not all(isinstance(stage, list) and stage and all(isinstance(m, str) for m in stage)
                               for stage in route)):
                self.fail("a type is { type = \"A\", count = N, route = [[\"lathe\"], [\"mill1\", \"mill2\"]] }",
                          (*path, "types", index))
                continue
            jobs.append(JobOutcome(job["type"], job["count"], tuple(frozenset(stage) for stage in route)))
        return TaskOutcome.of(jobs, str(order))

    def command(self, value: Any, path: tuple) -> CommandOutcome | None:
        if not isinstance(value, dict) or not isinstance(value.get("act"), str) or not isinstance(
                value.get("object"), str):
            self.fail("a command is { act = \"pick\", object = \"name\", destination = {...} }", path)
            return None
        destination = value.get("destination")
        if destination is None:
            return CommandOutcome(value["act"], value["object"])
        ref = destination.get("object", destination.get("location")) if isinstance(destination, dict) else None
        if not isinstance(destination, dict) or not isinstance(destination.get("relation"), str) or not isinstance(
                ref, str):
            self.fail("a destination is { relation = \"on\", object = \"name\" } or { relation = \"at\", "
                      "location = \"name\" }", (*path, "destination"))
            return None
        return CommandOutcome(value["act"], value["object"], (destination["relation"], ref))


def load_corpus(path: str | Path) -> Corpus:
    """A corpus file; every mistake in it is raised together as a :class:`DiagnosticError`."""
    file = Path(path)
    try:
        document = parse_toml(file.read_text(encoding="utf-8"), str(file))
    except TomlSyntaxError as problem:
        raise DiagnosticError((error(str(problem), Span(str(file), 1, 1)),)) from None
    return _Reader(document).corpus(file)


# --- what the dialog yielded ------------------------------------------------------------------------------


def command_outcome(update: DialogUpdate) -> CommandOutcome:
    """The pick-and-place command of an accepted update, as :func:`coldrt.dialog.outcome.command_json`
    gives it: each object by the scene object it resolved to (or the target pointed at)."""
    command = command_json(update)
    act, thing, destination = command.get("act"), command.get("object"), command.get("destination")
    place = None
    if isinstance(destination, dict):
        relation = destination.get("relation")
        if isinstance(relation, dict):  # a symbol, as value_json writes it
            relation = relation.get("symbol")
        name = destination.get("name")
        place = (str(relation), name if isinstance(name, str) else None)
    return CommandOutcome(str(act), thing if isinstance(thing, str) else None, place)


def _outcome(update: DialogUpdate, with_cell: bool) -> Outcome | None:
    if with_cell:
        return TaskOutcome.of_task(update.task) if update.task is not None else None
    return command_outcome(update)


def _asked_slot(update: DialogUpdate) -> tuple[str, ...]:
    """The names that say what the open question is about: the turn for a gesture, else the named
    places of its path (("jobs", 0, "route", 1) -> route)."""
    question = update.question
    if question is None or question.turn == "confirm":
        return ()
    return (question.turn, *(part for part in question.path if isinstance(part, str)))


# --- verdicts -------------------------------------------------------------------------------------------


class Verdict(str, Enum):
    UNDERSTOOD = "understood"  # every accepted instruction is the expected one, and all were accepted
    ASKED = "asked"  # the person left something open and the dialog asks about exactly that
    FAILED = "failed"  # not understood (nothing wrong was confirmed)
    CONFIRMED_WRONG = "confirmed wrong"  # an accepted instruction differs from what the person asked for


@dataclass(frozen=True)
class Result:
    phrasing: Phrasing
    verdict: Verdict
    got: str  # what the dialog ended with, in words

    def line(self) -> str:
        return (f"{self.phrasing.where}: [{self.phrasing.category}] {self.phrasing.text!r}: {self.verdict.value}; "
                f"expected {self.phrasing.expected}, got {self.got}")


def replay(phrasing: Phrasing, grammar: CompiledGrammar, *, cell: Cell | None = None,
           scene: ObjectScene | None = None) -> Result:
    """Play ``phrasing`` in a fresh session and judge what the dialog did."""
    session = DialogSession(grammar, cell=cell, scene=scene)
    updates: list[DialogUpdate] = []
    time = 0.0
    try:
        for turn in phrasing.turns:
            steps = read_typed(turn, time, grammar.description, scene, spacing=WORD_SPACING)
            updates += [play(session, step) for step in steps]
            time += len(steps) * WORD_SPACING + TURN_GAP
            updates.append(session.end())
    except StepError as problem:  # a corpus mistake (a gesture the grammar has no modality for)
        raise DiagnosticError((error(f"cannot replay: {problem}", phrasing.where),)) from None
    return judge(phrasing, session, updates, time)


def judge(phrasing: Phrasing, session: DialogSession, updates: Sequence[DialogUpdate], time: float) -> Result:
    """What the dialog did with ``phrasing``, from every update its session gave in order (however the
    words came: typed or heard); a pending confirmation is answered "yes" at ``time`` first."""
    updates = list(updates)
    if updates and updates[-1].confirmation is not None:
        updates += [session.feed(Word("yes", time)), session.end()]
    accepted: list[Outcome | None] = []
    previous_accepted = False
    for update in updates:
        if update.accepted and not previous_accepted:
            accepted.append(_outcome(update, session.cell is not None))
        previous_accepted = update.accepted
    last = updates[-1] if updates else session.current()
    return Result(phrasing, _verdict(phrasing, accepted, last), _got(accepted, last))


def _verdict(phrasing: Phrasing, accepted: Sequence[Outcome | None], last: DialogUpdate) -> Verdict:
    wanted = [*phrasing.earlier, *([phrasing.outcome] if phrasing.outcome else [])]
    if len(accepted) > len(wanted) or any(got != want for got, want in zip(accepted, wanted)):
        return Verdict.CONFIRMED_WRONG
    if len(accepted) < len(wanted):
        return Verdict.FAILED
    if phrasing.asks is None:
        return Verdict.UNDERSTOOD
    return Verdict.ASKED if phrasing.asks in _asked_slot(last) else Verdict.FAILED


def _got(accepted: Sequence[Outcome | None], last: DialogUpdate) -> str:
    said = [outcome.text() if outcome else "an accepted instruction without a task" for outcome in accepted]
    if last.question is not None and not last.accepted:
        said.append(f"asks ({'/'.join(_asked_slot(last)) or 'confirm'}) {last.question.text!r}")
    elif not last.accepted:
        said.append(f"{last.status.value}" + (f": {last.message}" if last.message else ""))
    return "; ".join(said) or "nothing"


def run_corpus(corpus: Corpus, *, grammar_path: str | Path | None = None,
               build_dir: str | Path | None = None) -> tuple[Result, ...]:
    """Build the grammar (the corpus's own unless ``grammar_path`` is given) and replay every phrasing."""
    with tempfile.TemporaryDirectory() as scratch:
        grammar = compile_grammar(grammar_path or corpus.grammar, build_dir or scratch).compiled
    cells = {name: load_cell(path) for name, path in corpus.cells.items()}
    scene = load_scene(corpus.scene) if corpus.scene else None
    return tuple(replay(p, grammar, cell=cells[p.cell] if p.cell else None, scene=scene) for p in corpus.phrasings)


# --- the table ----------------------------------------------------------------------------------------------


def acceptable_share(results: Sequence[Result]) -> float:
    """The share understood or correctly questioned (the issue's target: at least 90%)."""
    good = sum(r.verdict in (Verdict.UNDERSTOOD, Verdict.ASKED) for r in results)
    return good / len(results) if results else 1.0


def table(results: Sequence[Result], title: str) -> str:
    """A Markdown table: per category (in corpus order) and in total, how many of each verdict."""
    categories = list(dict.fromkeys(r.phrasing.category for r in results))
    header = (f"| {title} | phrasings | understood | asked a sensible question | failed | confirmed wrong "
              f"| understood or asked |\n|---|---:|---:|---:|---:|---:|---:|\n")
    rows = [_row(category, [r for r in results if r.phrasing.category == category]) for category in categories]
    return header + "".join(rows) + _row("**total**", list(results))


def _row(label: str, results: Sequence[Result]) -> str:
    counts = [sum(r.verdict is verdict for r in results) for verdict in Verdict]
    return (f"| {label} | {len(results)} | " + " | ".join(str(c) for c in counts)
            + f" | {100 * acceptable_share(results):.0f}% |\n")


def report(corpora: Iterable[str | Path], *, failures: bool = False, grammar_path: str | Path | None = None,
           echo: Callable[[str], None] = print) -> int:
    """Replay each corpus and print its table (and with ``failures`` every phrasing not understood or
    questioned); the number of phrasings confirmed wrong over all of them."""
    wrong = 0
    for path in corpora:
        corpus = load_corpus(path)
        results = run_corpus(corpus, grammar_path=grammar_path)
        echo(table(results, Path(grammar_path or corpus.grammar).stem))
        if failures:
            for result in results:
                if result.verdict in (Verdict.FAILED, Verdict.CONFIRMED_WRONG):
                    echo(f"- {result.line()}")
            echo("")
        wrong += sum(result.verdict is Verdict.CONFIRMED_WRONG for result in results)
    return wrong


@click.command("corpus")
@click.argument("corpora", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option("--grammar", "grammar_path", type=click.Path(exists=True, dir_okay=False),
              help="Replay through this grammar instead of the one the corpus names.")
@click.option("--failures", is_flag=True, help="List every phrasing not understood or correctly questioned.")
def corpus_command(corpora: tuple[str, ...], grammar_path: str | None, failures: bool) -> None:
    """Replay corpus files of phrasings (examples/corpus/) and print how many were understood, asked
    about, failed or confirmed wrong; exit status 1 when any was confirmed wrong."""
    from coldc.commands.reporting import fail

    try:
        wrong = report(corpora, failures=failures, grammar_path=grammar_path, echo=click.echo)
    except DiagnosticError as problem:
        fail(problem)
    if wrong:
        raise SystemExit(1)
