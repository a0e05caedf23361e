"""`coldc demo`: the whole chain on a bundled example, from a spoken and pointed instruction to a
verified RAPID program.

It replays ``examples/sessions/machine_tending_demo.session`` (words and a pointing gesture at the
lathe, with times) through ``examples/machine_tending.cold`` over the bundled parallel cell — or, with
``--speech``, ``machine_tending_audio.session``, whose instruction and "yes" are recordings heard word
by word through the speech recogniser (docs/speech.md) — prints the dialog's update after every event,
takes the confirmed instruction's Task, plans it with POPStar, emits the RAPID module and verifies it
in PyBullet. Each step is a :mod:`coldc.api` call, so the demo is also the API's longest example; this
module only orders the calls, prints and writes the files.
Everything printed is deterministic except the timings at the end (the plan has no time budget).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from coldc import api
from coldc.api import Exchange
from coldrt.cell.task import Task
from coldrt.dialog.session_file import exchange_text

if TYPE_CHECKING:
    from coldrt.planning.planner import PlanResult
    from coldrt.planning.validate import Violation
    from coldrt.rapid.emitter import RapidProgram
    from coldrt.verify.report import Report

DEFAULT_OUT_DIR = Path("coldc-demo")
_PACKAGE = Path(__file__).resolve().parents[1]


def _examples() -> Path:
    """The example folder: shipped inside the package when installed, beside it in a source tree."""
    installed = _PACKAGE / "examples"
    return installed if installed.is_dir() else _PACKAGE.parent / "examples"


@dataclass(frozen=True)
class DemoInputs:
    grammar: Path
    cell: Path
    session: Path


def bundled_inputs(speech: bool = False) -> DemoInputs:
    """The bundled grammar, cell and session; with ``speech`` the session whose instruction and answer are
    recordings (examples/speech/) heard through the speech recogniser."""
    examples = _examples()
    session = "machine_tending_audio.session" if speech else "machine_tending_demo.session"
    return DemoInputs(
        grammar=examples / "machine_tending.cold",
        cell=Path(str(resources.files("coldrt.cells") / "parallel.toml")),
        session=examples / "sessions" / session,
    )


class DemoFailed(Exception):
    """The demo cannot go on: its session confirmed no instruction, so there is no task to plan."""


@dataclass(frozen=True)
class DemoResult:
    out_dir: Path
    exchanges: tuple[Exchange, ...]
    task: Task
    plan: PlanResult
    schedule_violations: tuple[Violation, ...]  # from coldrt.planning.validate (empty: the schedule is valid)
    program: RapidProgram
    report: Report
    files: tuple[Path, ...]  # what the demo wrote, in the order written
    seconds: tuple[tuple[str, float], ...]  # wall time of each step

    @property
    def ok(self) -> bool:
        return not self.schedule_violations and self.report.ok


def describe_task(task: Task) -> list[str]:
    """A task for people: each part type's count and its route of stages (alternatives joined by "or")."""
    lines = [f"task {task.name!r}:"]
    for part_type in task.types:
        stages = " -> ".join(" or ".join(stage.machines) for stage in part_type.route)
        lines.append(f"  {part_type.count} part(s) of type {part_type.name}, route {stages}")
    if task.groups:
        lines.append(f"  groups {' then '.join('+'.join(g) for g in task.groups)} ({task.transition.value})")
    return lines


def run_demo(out_dir: str | Path = DEFAULT_OUT_DIR, echo: Callable[[str], None] = print,
             inputs: DemoInputs | None = None) -> DemoResult:
    """Run every step, print what each one gives, and write the artifacts into ``out_dir``.

    Raises DiagnosticError for a mistake in an input file, DemoFailed when the session concludes no
    task, and the planner's Infeasible when the task cannot be done in the cell.
    """
    from coldrt.planning.gantt import gantt_svg
    from coldrt.planning.planner import format_result

    inputs = inputs or bundled_inputs()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    seconds: list[tuple[str, float]] = []
    clock = time.monotonic()

    def lap(step: str) -> None:
        nonlocal clock
        now = time.monotonic()
        seconds.append((step, now - clock))
        clock = now

    def write(name: str, text: str) -> Path:
        path = out / name
        path.write_text(text, encoding="utf-8")
        files.append(path)
        return path

    echo(f"== 1. compile the grammar {inputs.grammar.name} and load the cell {inputs.cell.name}")
    grammar = api.compile_grammar(inputs.grammar, out / "grammar")
    files.append(grammar.module)
    files.extend(sorted(grammar.module.parent.glob(f"{grammar.module.stem}.*.jsgf")))  # its speech grammars
    cell = api.load_cell(inputs.cell)
    steps = api.read_session(inputs.session, grammar, cell=cell)
    lap("compile")

    echo(f"\n== 2. the session {inputs.session.name}: every event and the dialog's update")
    exchanges = api.run_session(api.start_session(grammar, cell=cell), steps)
    transcript = "".join(exchange_text(e.step, e.update) for e in exchanges)
    echo(transcript.rstrip("\n"))
    write("session.txt", transcript)
    task = api.accepted_task(exchanges)
    if task is None:
        raise DemoFailed(f"{inputs.session}: the session confirmed no instruction, so there is no task to plan")
    lap("session")

    echo("\n== 3. the meaning as landmarks: the planner's task")
    echo("\n".join(describe_task(task)))

    echo("\n== 4. plan with POPStar")
    result = api.plan(cell, task)
    echo(format_result(result))
    violations = api.check_schedule(cell, task, result.schedule)
    verdict = "yes" if not violations else f"NO, {len(violations)} violation(s)"
    echo(f"schedule validated by coldrt.planning.validate: {verdict}")
    for violation in violations:
        echo(f"  {violation}")
    write("schedule.json", result.schedule.to_json())
    gantt = write("gantt.svg", gantt_svg(cell, result.schedule, title=f"{task.name} in {cell.name}"))
    echo(f"makespan {result.makespan:.3f} s; Gantt chart {gantt}")
    lap("plan")

    echo("\n== 5. emit the RAPID module")
    program = api.emit(cell, task, result.schedule)
    module_file = write(f"{program.module}.mod", program.text)
    echo(f"module {program.module}: {program.steps} steps in main -> {module_file}")
    lap("emit")

    echo("\n== 6. verify it in PyBullet")
    report = api.verify(module_file, cell, task)
    for fault in report.violations:
        echo(str(fault))
    verdict = "PASS" if report.ok else f"FAIL: {len(report.violations)} violation(s)"
    echo(f"{verdict}: {report.moves} moves, {report.parts_out} part(s) at OUT, executed cycle time "
         f"{report.cycle_time:.2f} s (planned makespan {result.makespan:.2f} s)")
    write("verification.json", json.dumps(report.as_dict(), indent=2, ensure_ascii=False) + "\n")
    lap("verify")

    echo(f"\nwrote {len(files)} files into {out}/:")
    echo("\n".join(f"  {path.relative_to(out)}" for path in files))
    echo("timings: " + ", ".join(f"{step} {s:.2f} s" for step, s in seconds)
         + f"; total {sum(s for _, s in seconds):.2f} s")
    return DemoResult(out, exchanges, task, result, violations, program, report, tuple(files), tuple(seconds))
