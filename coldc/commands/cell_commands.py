"""The coldc commands for a cell and a task: plan, emit RAPID, verify it, derive travel times, export.

Each reads a cell file and a task file (or a neutral instance), calls one stage and reports its
diagnostics; the stages are imported inside the commands, so ``coldc --help`` stays quick. Nothing a
command is given is lost: every input must be a regular file, an output that is one of the inputs is
a usage error, and every output is written atomically (a full disk leaves the previous file whole).
"""

from __future__ import annotations

import os
import stat
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import click

from coldc.commands.reporting import fail, write_output
from coldrt.diagnostics import DiagnosticError

if TYPE_CHECKING:
    from coldrt.cell.cell import Cell
    from coldrt.cell.task import Task
    from coldrt.planning.planner import PlanResult


def refuse_unsafe_paths(inputs: Mapping[str, str | None], outputs: Mapping[str, str | None]) -> None:
    """A usage error (exit 2) for an input that is not a regular file (``/dev/zero``, a FIFO: reading
    it would never end) and for an output that is one of the inputs (``-o cell.toml`` would replace
    the cell with RAPID text)."""
    given = {name: path for name, path in inputs.items() if path is not None}
    for name, path in given.items():
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise click.UsageError(f"{name} '{path}' is not a regular file")
    for option, output in outputs.items():
        if output is None or not os.path.exists(output):
            continue
        for name, path in given.items():
            if os.path.samefile(output, path):
                raise click.UsageError(f"{option} '{output}' is the {name} file: it would be overwritten")


def load_problem(cell_path: str | None, task_path: str | None, instance_path: str | None) -> tuple[Cell, Task]:
    """The (Cell, Task) a command works on: a cell file and a task file, or one neutral instance
    (JSON, docs/formats.md). Raises DiagnosticError for mistakes in them."""
    if instance_path is not None:
        if cell_path or task_path:
            raise click.UsageError("give either CELL and TASK files or --instance FILE.json, not both")
        from coldrt.cell.instance import load_instance

        return load_instance(instance_path)
    if not (cell_path and task_path):
        raise click.UsageError("give a CELL and a TASK file, or --instance FILE.json")
    from coldc.cellfiles.cellfile import load_cell
    from coldc.cellfiles.taskfile import load_task

    cell = load_cell(cell_path)
    return cell, load_task(task_path, cell=cell)


@click.group()
def export() -> None:
    """Write a cell and task in other tools' formats, so other planners can solve the same problem."""


@export.command("pddl")
@click.argument("cell_file", metavar="[CELL]", required=False, type=click.Path(exists=True, dir_okay=False))
@click.argument("task_file", metavar="[TASK]", required=False, type=click.Path(exists=True, dir_okay=False))
@click.option("--instance", "instance_file", type=click.Path(exists=True, dir_okay=False),
              help="A neutral benchmark instance (.json) instead of CELL and TASK.")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Directory domain.pddl and problem.pddl are written to (created if missing).")
def export_pddl_command(cell_file: str | None, task_file: str | None, instance_file: str | None, out_dir: str) -> None:
    """PDDL 2.1 durative-action domain (from the cell's schemas) and problem (from the task)."""
    outputs = {f"-o {name}": str(Path(out_dir) / name) for name in ("domain.pddl", "problem.pddl")}
    refuse_unsafe_paths({"CELL": cell_file, "TASK": task_file, "--instance": instance_file}, outputs)
    try:
        cell, task = load_problem(cell_file, task_file, instance_file)
    except DiagnosticError as problem:
        fail(problem)
    from coldc.export.pddl import export_pddl

    try:
        written = export_pddl(cell, task).write(out_dir)
    except ValueError as problem:
        click.echo(f"error: {problem}", err=True)
        sys.exit(1)
    except OSError as problem:
        click.echo(f"error: cannot write {out_dir}: {problem.strerror}", err=True)
        sys.exit(1)
    for path in written:
        click.echo(f"wrote {path}")


def plan_or_exit(cell: Cell, task: Task, max_nodes: int | None, max_seconds: float | None,
                 max_width: int | None = None) -> PlanResult:
    """POPStar's plan for the task, or a message and exit 1 when it is infeasible or over budget."""
    from coldrt.planning.planner import DEFAULT_MAX_WIDTH, BudgetExhausted, Infeasible, ScheduleRejected, plan

    try:
        return plan(cell, task, max_nodes=max_nodes, max_seconds=max_seconds, max_width=max_width or DEFAULT_MAX_WIDTH)
    except ScheduleRejected as problem:
        click.echo(f"error: {problem}; please report it with the cell and task files", err=True)
        sys.exit(1)
    except Infeasible as problem:
        click.echo(f"error: task {task.name!r} cannot be done in cell {cell.name!r}: {problem.reason}", err=True)
        sys.exit(1)
    except BudgetExhausted as problem:
        click.echo(f"error: {problem}; raise --max-nodes or --max-seconds", err=True)
        sys.exit(1)


@click.command("plan")
@click.argument("cell_file", metavar="[CELL]", required=False, type=click.Path(exists=True, dir_okay=False))
@click.argument("task_file", metavar="[TASK]", required=False, type=click.Path(exists=True, dir_okay=False))
@click.option("--instance", "instance_file", type=click.Path(exists=True, dir_okay=False),
              help="A neutral benchmark instance (.json) instead of CELL and TASK.")
@click.option("--json", "as_json", is_flag=True, help="Print the schedule in the neutral JSON schedule format.")
@click.option("--gantt", "gantt_file", type=click.Path(dir_okay=False), help="Also write a Gantt chart (SVG) here.")
@click.option("--max-nodes", type=click.IntRange(min=1), help="Search node budget.")
@click.option("--max-seconds", type=click.FloatRange(min=0.0), help="Search time budget in seconds.")
@click.option("--max-width", type=click.IntRange(min=1),
              help="Widest beam pass of the anytime search once it has a plan (default 32).")
def plan_command(cell_file: str | None, task_file: str | None, instance_file: str | None, as_json: bool,
                 gantt_file: str | None, max_nodes: int | None, max_seconds: float | None,
                 max_width: int | None) -> None:
    """Plan and schedule a task with POPStar and print the schedule (times, robot order, makespan)."""
    refuse_unsafe_paths({"CELL": cell_file, "TASK": task_file, "--instance": instance_file},
                        {"--gantt": gantt_file})
    try:
        cell, task = load_problem(cell_file, task_file, instance_file)
    except DiagnosticError as problem:
        fail(problem)
    from coldrt.planning.planner import format_result

    result = plan_or_exit(cell, task, max_nodes, max_seconds, max_width)
    click.echo(result.schedule.to_json() if as_json else format_result(result))
    click.echo(f"planned in {result.stats.seconds:.2f} s", err=True)
    if gantt_file:
        from coldrt.planning.gantt import gantt_svg

        write_output(gantt_file, gantt_svg(cell, result.schedule, title=f"{task.name} in {cell.name}"))
        click.echo(f"wrote {gantt_file}", err=True)


@click.command("rapid")
@click.argument("cell_file", metavar="CELL", type=click.Path(exists=True, dir_okay=False))
@click.argument("task_file", metavar="TASK", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--output", "out_file", required=True, type=click.Path(dir_okay=False),
              help="The RAPID module (.mod) to write.")
@click.option("--cyclic", is_flag=True,
              help="Write the schedule's repeating block once, in a FOR loop (flat when nothing repeats).")
@click.option("--max-seconds", type=click.FloatRange(min=0.0),
              help="Planning time budget in seconds (output then depends on the machine's speed).")
@click.option("--detour/--no-detour", default=True, show_default=True,
              help="Plan collision-free via points for joint moves that would hit the cell (docs/verification.md); "
                   "--no-detour writes straight moves only.")
@click.option("--templates", "templates_dir", type=click.Path(exists=True, file_okay=False),
              help="A folder of templates (module.mod.j2, statements.mod.j2) used before the bundled ones.")
def rapid_command(cell_file: str, task_file: str, out_file: str, cyclic: bool, max_seconds: float | None,
                  detour: bool, templates_dir: str | None) -> None:
    """Plan a task and write the ABB RAPID module that runs it (docs/rapid.md)."""
    eio_file = str(Path(out_file).with_name(Path(out_file).stem + "_EIO.cfg"))
    refuse_unsafe_paths({"CELL": cell_file, "TASK": task_file}, {"-o": out_file, "the EIO file": eio_file})
    try:
        cell, task = load_problem(cell_file, task_file, None)
    except DiagnosticError as problem:
        fail(problem)
    from coldrt.rapid.cell_requirements import cell_problems
    from coldrt.rapid.emitter import emit_rapid

    missing = cell_problems(cell)
    if missing:
        fail(DiagnosticError(missing))
    result = plan_or_exit(cell, task, None, max_seconds)
    try:
        program = emit_rapid(cell, task, result.schedule, cyclic=cyclic, detour=detour, templates=templates_dir)
    except DiagnosticError as problem:
        fail(problem)
    write_output(out_file, program.text)
    write_output(eio_file, program.eio)
    click.echo(f"wrote {out_file}: module {program.module}, {program.steps} steps in main, "
               f"planned makespan {result.makespan:.2f} s")
    click.echo(f"wrote {eio_file}: the I/O signals the module uses (EIO_SIGNAL)")
    if cyclic and program.cycle is None:
        click.echo("no block of robot actions repeats in this schedule, so the program is flat", err=True)
    elif program.cycle is not None:
        cycle = program.cycle
        click.echo(f"cycle: steps {cycle.first + 1}-{cycle.first + cycle.length} repeat {cycle.repeats} times")


PROGRESS_FROM = 20  # statements in main from which `coldc verify` shows a progress bar


@click.command("verify")
@click.argument("program", metavar="FILE.mod", type=click.Path(exists=True, dir_okay=False))
@click.option("--cell", "cell_file", required=True, type=click.Path(exists=True, dir_okay=False),
              help="The cell file (.toml) the program runs in.")
@click.option("--task", "task_file", type=click.Path(exists=True, dir_okay=False),
              help="The task file (.toml): also check every part's route and the counts at OUT.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
@click.option("--frames", "frames_dir", type=click.Path(file_okay=False),
              help="Write PNG key frames of picks, loads, unloads, drops and violations here.")
@click.option("--makespan", type=click.FloatRange(min=0.0),
              help="Planned makespan to compare with (default: the program's 'Planned makespan' comment).")
def verify_command(program: str, cell_file: str, task_file: str | None, as_json: bool, frames_dir: str | None,
                   makespan: float | None) -> None:
    """Run a RAPID program in the simulated cell and report what would go wrong (docs/verification.md)."""
    refuse_unsafe_paths({"FILE.mod": program, "--cell": cell_file, "--task": task_file}, {})
    import json

    from coldc.cellfiles.cellfile import load_cell
    from coldc.cellfiles.taskfile import load_task
    from coldrt.rapid.reader import read_rapid_file
    from coldrt.verify.verifier import verify

    try:
        cell = load_cell(cell_file)
        task = load_task(task_file, cell=cell) if task_file else None
        module = read_rapid_file(program)
    except DiagnosticError as problem:
        fail(problem)
    on_frame = None
    if frames_dir:
        frames = Path(frames_dir)
        try:
            frames.mkdir(parents=True, exist_ok=True)
        except OSError as problem:
            click.echo(f"error: cannot create {frames_dir}: {problem.strerror}", err=True)
            sys.exit(1)

        def on_frame(frame, png: bytes) -> None:
            (frames / frame.file_name).write_bytes(png)

    main_statements = next((len(p.body) for p in module.procedures if p.name.lower() == "main"), 0)
    with click.progressbar(length=main_statements, label="verifying", file=sys.stderr,
                           hidden=main_statements < PROGRESS_FROM) as bar:
        result = verify(module, cell, task, planned_makespan=makespan, on_frame=on_frame,
                        progress=lambda done, total: bar.update(done - bar.pos))
    if as_json:
        click.echo(json.dumps(result.as_dict(), indent=2, ensure_ascii=False))
    else:
        for violation in result.violations:
            click.echo(str(violation))
            for caller in reversed(violation.called_from):
                click.echo(f"  called from {caller}")
        planned = "" if result.planned_makespan is None else f" (planned makespan {result.planned_makespan:.2f} s)"
        verdict = "PASS" if result.ok else f"FAIL: {len(result.violations)} violation(s)"
        stopped = "" if result.completed else "; stopped early, the rest is not verified"
        routes = "" if result.checked_route else "; routes not checked (no --task)"
        click.echo(f"{verdict}: {result.moves} moves, {result.parts_out} part(s) at OUT, executed cycle time "
                   f"{result.cycle_time:.2f} s{planned}{stopped}{routes}")
    if not result.ok:
        sys.exit(1)


@click.command("travel")
@click.argument("cell_file", metavar="CELL", type=click.Path(exists=True, dir_okay=False))
@click.option("--write", is_flag=True, help="Replace the cell file's [travel] table with the derived one.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the motion planner.")
def travel_command(cell_file: str, write: bool, seed: int) -> None:
    """Derive travel times from collision-free robot motions between the locations' approaches."""
    refuse_unsafe_paths({"CELL": cell_file}, {})
    from coldc.cellfiles.cellfile import load_cell
    from coldc.cellfiles.travel import travel_toml, with_travel_table
    from coldrt.sim.motion import NoPath, travel_table

    try:
        cell = load_cell(cell_file)
    except DiagnosticError as problem:
        fail(problem)
    from coldrt.sim import kinematics

    try:
        table = travel_table(cell, seed=seed)
    except (NoPath, kinematics.Unreachable) as problem:
        click.echo(f"error: {cell_file}: cannot derive travel times: {problem}", err=True)
        sys.exit(1)
    names = [loc.name for loc in cell.locations if loc.pose is not None]
    text = travel_toml(names, table, "derived by `coldc travel`: collision-free joint motions between approaches "
                                     "at the robot's joint speeds (no acceleration)")
    if not write:
        click.echo(text, nl=False)
        return
    original = Path(cell_file).read_text(encoding="utf-8")
    write_output(cell_file, with_travel_table(original, text))
    try:
        load_cell(cell_file)
    except DiagnosticError as problem:
        write_output(cell_file, original)
        click.echo(f"error: {cell_file}: the rewritten file did not read back, so it was left as it was", err=True)
        fail(problem)
    click.echo(f"wrote the [travel] table of {cell_file}", err=True)
