"""The Python API: the pipeline's steps as functions a program calls one by one.

load a cell -> compile a grammar -> run a session over events -> plan -> emit RAPID -> verify.

Each function is a thin wrapper over one stage (docs/architecture.md says where each lives); none of
them holds logic of its own beyond choosing defaults, so what a program gets here is exactly what the
``coldc`` commands do. Mistakes in files raise :class:`coldrt.diagnostics.DiagnosticError` (render it
with ``coldrt.diagnostics.render_text``), an infeasible task :class:`coldrt.planning.planner.Infeasible`.

Why this lives in ``coldc`` although half of it needs only the runtime: reading cell and task files
and compiling grammars are compiler stages, and a program that starts from files needs them. The
runtime-only steps (:func:`start_session`, :func:`run_session`, :func:`plan`, :func:`emit`,
:func:`verify`, :func:`check_schedule`) are here too so that one import serves the whole chain; an
application that ships prebuilt grammar and cell modules can call the same ``coldrt`` functions
directly and install without the compiler.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from coldc.cellfiles import cellfile, taskfile
from coldc.codegen import grammar_module as codegen
from coldrt.cell.cell import Cell
from coldrt.cell.schedule import Schedule
from coldrt.cell.task import Task
from coldrt.cold.compiled import CompiledGrammar
from coldrt.diagnostics import Diagnostic
from coldrt.dialog.dialog import DialogSession, DialogUpdate
from coldrt.dialog.session_file import SessionStep, exchanges, import_grammar, load_session
from coldrt.spatial.scene import ObjectScene
from coldrt.spatial.scene_file import load_scene

if TYPE_CHECKING:  # the planner, emitter and simulator are imported when first used (pybullet is slow to load)
    from coldrt.planning.planner import PlanResult
    from coldrt.planning.validate import Violation as ScheduleViolation
    from coldrt.rapid.emitter import RapidProgram
    from coldrt.verify.report import Report

__all__ = [
    "Grammar", "Exchange", "load_cell", "load_task", "load_scene", "compile_grammar", "read_session",
    "start_session", "run_session", "accepted_task", "plan", "check_schedule", "emit", "verify",
]


@dataclass(frozen=True)
class Grammar:
    """A compiled grammar: the built module's file, its imported tables, and the build's warnings."""

    module: Path
    compiled: CompiledGrammar
    warnings: tuple[Diagnostic, ...]


@dataclass(frozen=True)
class Exchange:
    """One step of a session and the dialog's answer to it."""

    step: SessionStep
    update: DialogUpdate


def load_cell(path: str | Path) -> Cell:
    """A cell file (docs/cells.md)."""
    return cellfile.load_cell(str(path))


def load_task(path: str | Path, cell: Cell | None = None) -> Task:
    """A task file; with ``cell``, its machines and types are checked against the cell."""
    return taskfile.load_task(str(path), cell=cell)


def compile_grammar(source: str | Path, out_dir: str | Path) -> Grammar:
    """Build a COLD grammar into ``out_dir`` (skipped when the module there is up to date) and import it."""
    built = codegen.build_grammar(str(source), str(out_dir))
    return Grammar(Path(built.module), import_grammar(built.module), tuple(built.warnings))


def read_session(path: str | Path, grammar: Grammar, scene: ObjectScene | None = None,
                 cell: Cell | None = None) -> tuple[SessionStep, ...]:
    """The steps of a session file (docs/runtime.md §5); ``scene`` and ``cell`` let a gesture omit the
    kind of a target they name."""
    return load_session(path, grammar.compiled.description, scene, cell)


def start_session(grammar: Grammar, *, scene: ObjectScene | None = None, cell: Cell | None = None) -> DialogSession:
    """A dialog session over the grammar; with ``cell``, a confirmed instruction carries its Task."""
    return DialogSession(grammar.compiled, scene=scene, cell=cell)


def run_session(session: DialogSession, steps: Iterable[SessionStep]) -> tuple[Exchange, ...]:
    """Feed every step to the session, in order, keeping each update."""
    return tuple(Exchange(step, update) for step, update in exchanges(session, steps))


def accepted_task(exchanges: Iterable[Exchange]) -> Task | None:
    """The task of the last instruction the user confirmed, or None if none was."""
    tasks = [e.update.task for e in exchanges if e.update.accepted and e.update.task is not None]
    return tasks[-1] if tasks else None


def plan(cell: Cell, task: Task, *, max_seconds: float | None = None) -> PlanResult:
    """POPStar's schedule (``.schedule``, ``.makespan``); without a budget the result is deterministic."""
    from coldrt.planning.planner import plan as popstar

    return popstar(cell, task, max_seconds=max_seconds)


def check_schedule(cell: Cell, task: Task, schedule: Schedule) -> tuple[ScheduleViolation, ...]:
    """What is wrong with a schedule, by the independent validator (empty: it is valid)."""
    from coldrt.planning.validate import validate

    return validate(cell, task, schedule)


def emit(cell: Cell, task: Task, schedule: Schedule, *, cyclic: bool = False, detour: bool = True,
         templates: str | Path | None = None) -> RapidProgram:
    """The RAPID module running the schedule (``.text``); DiagnosticError for what the cell lacks.
    ``templates``: a folder whose templates replace the bundled ones of the same name (docs/rapid.md)."""
    from coldrt.rapid.emitter import emit_rapid

    return emit_rapid(cell, task, schedule, cyclic=cyclic, detour=detour, templates=templates)


def verify(program: RapidProgram | str | Path, cell: Cell, task: Task | None = None) -> Report:
    """Run a RAPID program (an emitted one, or a .mod file) in the simulated cell; ``.ok`` if clean."""
    from coldrt.rapid.emitter import RapidProgram
    from coldrt.rapid.reader import read_rapid
    from coldrt.verify.verifier import verify as simulate
    from coldrt.verify.verifier import verify_file

    if isinstance(program, RapidProgram):
        return simulate(read_rapid(program.text, f"{program.module}.mod"), cell, task)
    return verify_file(str(program), cell, task)
