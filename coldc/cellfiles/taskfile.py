"""Task files (TOML) → :class:`coldrt.cell.task.Task`: part types, their routes, counts and order.

A task file has a ``[task]`` table and one ``[types.NAME]`` table per part type (docs/cells.md,
"Task files"). Read alone, a task is checked for its own consistency; read with a cell, every
machine a route names must be a machine of that cell with a processing time for the type. Every
mistake is a diagnostic at ``file:line:col``; one run reports them all.
"""

from __future__ import annotations

from pathlib import Path

from coldc.cellfiles.tomlsource import TableReader, read_toml, suggestion
from coldrt.cell.cell import Cell, LocationKind
from coldrt.cell.task import PartType, Stage, Task, Transition, shared_part_name
from coldrt.diagnostics import Diagnostic, DiagnosticError, Span, error, warning
from coldrt.limits import MAX_PARTS_PER_TASK
from coldrt.sourcetext import KeyPath, TomlDocument

TOP_KEYS = ("task", "types")
TASK_KEYS = ("name", "cell", "order", "transition")
TYPE_KEYS = ("count", "route")


def load_task(path: str, cell: Cell | None = None) -> Task:
    """Read a task file, checked against ``cell`` when given; raise DiagnosticError on any error."""
    task, diagnostics = read_task(read_toml(path), cell)
    if task is None or any(d.is_error for d in diagnostics):
        raise DiagnosticError(diagnostics)
    return task


def cell_reference(document: TomlDocument) -> str | None:
    """The cell file a task names with ``[task] cell = "…"``, relative to the task file; None if none."""
    header = document.data.get("task")
    written = header.get("cell") if isinstance(header, dict) else None
    if not isinstance(written, str):
        return None
    return str(Path(document.path).parent / written)


def read_task(document: TomlDocument, cell: Cell | None) -> tuple[Task | None, list[Diagnostic]]:
    """The task in a parsed document and every diagnostic (the task is None when it is unusable)."""
    return _TaskReader(document, cell).read()


class _TaskReader:
    def __init__(self, document: TomlDocument, cell: Cell | None):
        self.document = document
        self.cell = cell
        self.diagnostics: list[Diagnostic] = []
        self.written_types: list[str] = []

    def error(self, message: str, span: Span, *notes: str) -> None:
        self.diagnostics.append(error(message, span, *notes))

    def read(self) -> tuple[Task | None, list[Diagnostic]]:
        top = TableReader(self.document, (), self.diagnostics, "the task file")
        top.check_keys(TOP_KEYS)
        header = top.table("task", "[task]", required=True)
        name = None
        if header is not None:
            header.check_keys(TASK_KEYS)
            name = header.string("name", required=True)
            header.string("cell")
        types_table = top.table("types", "[types]", required=True)
        types = self.part_types(types_table) if types_table is not None else ()
        groups, transition = self.order(header) if header is not None else ((), Transition.FINISHED)
        if name is None or any(d.is_error for d in self.diagnostics):
            return None, self.diagnostics
        return Task(name=name, types=types, groups=groups, transition=transition), self.diagnostics

    def part_types(self, table: TableReader) -> tuple[PartType, ...]:
        if not table.data:
            self.error("a task needs at least one part type: add a [types.NAME] table", table.span())
        types = []
        self.written_types = list(table.data)
        for name in table.data:
            entry = table.table(name, f"[types.{name}]")
            if entry is None:
                continue
            if not name.strip() or name.startswith("?"):
                self.error(f"part type name {name!r} is not usable: it must not be blank or start with '?'",
                           table.key_span(name))
                continue
            entry.check_keys(TYPE_KEYS)
            count = entry.integer("count", required=True)
            if count is not None and not 1 <= count <= MAX_PARTS_PER_TASK:
                self.error(f"'count' must be at least 1 and at most {MAX_PARTS_PER_TASK:,} (the parts a task may have)",
                           entry.span("count"))
                count = None
            route = self.route(name, entry)
            if count is None or route is None:
                continue
            types.append(PartType(name=name, route=route, count=count))
        total = sum(part_type.count for part_type in types)
        if total > MAX_PARTS_PER_TASK:
            self.error(f"the task makes {total:,} parts; a task may have at most {MAX_PARTS_PER_TASK:,}", table.span())
            return ()
        clash = shared_part_name((t.name, t.count) for t in types)
        if clash is not None:
            part, first, second = clash
            self.error(f"parts of '{first}' and '{second}' would share the name '{part}': rename one type",
                       table.key_span(second))
        return tuple(types)

    def route(self, type_name: str, entry: TableReader) -> tuple[Stage, ...] | None:
        stages = entry.array("route", required=True)
        if stages is None:
            return None
        route = []
        ok = True
        for index, stage in enumerate(stages):
            path = entry.path + ("route", index)
            machines = [stage] if isinstance(stage, str) else stage
            if not isinstance(machines, list) or not machines or not all(isinstance(m, str) for m in machines):
                self.error("a route stage is a machine name or a non-empty array of alternative machine names",
                           self.document.span(path))
                ok = False
                continue
            for position, machine in enumerate(machines):
                where = path if isinstance(stage, str) else path + (position,)
                if machines.index(machine) != position:
                    self.error(f"'{machine}' is listed twice in this stage", self.document.span(where))
                    ok = False
                elif self.cell is not None:
                    ok &= self.check_machine(self.cell, machine, type_name, where)
            route.append(Stage(tuple(machines)))
        return tuple(route) if ok else None

    def check_machine(self, cell: Cell, machine: str, type_name: str, path: KeyPath) -> bool:
        span = self.document.span(path)
        names = [location.name for location in cell.locations]
        if machine not in names:
            machines = [m.name for m in cell.machines]
            self.error(f"unknown machine '{machine}'{suggestion(machine, machines)}", span,
                       f"machines of cell {cell.name!r}: {', '.join(machines) or 'none'}")
            return False
        location = cell.location(machine)
        if location.kind is not LocationKind.MACHINE:
            self.error(f"'{machine}' is a {location.kind.value}, not a machine; a route lists machines only", span)
            return False
        if type_name not in location.process:
            self.error(f"machine '{machine}' does not process type '{type_name}'", span,
                       f"add {type_name} to [locations.{machine}].process in the cell file")
            return False
        return True

    def order(self, header: TableReader) -> tuple[tuple[tuple[str, ...], ...], Transition]:
        transitions = [t.value for t in Transition]
        written = header.string("transition")
        transition = Transition.FINISHED
        if written is not None and written not in transitions:
            self.error(f"unknown transition '{written}'{suggestion(written, transitions)}; use "
                       f"{' or '.join(transitions)}", header.span("transition"))
        elif written is not None:
            transition = Transition(written)
        entries = header.array("order")
        if entries is None:
            if written is not None:
                self.diagnostics.append(warning("'transition' has no effect without 'order'",
                                                header.span("transition")))
            return (), transition
        known = self.written_types  # also types with mistakes of their own: no second error for them
        placed: set[str] = set()
        groups = []
        for index, entry in enumerate(entries):
            path = header.path + ("order", index)
            members = [entry] if isinstance(entry, str) else entry
            if not isinstance(members, list) or not members or not all(isinstance(m, str) for m in members):
                self.error("an 'order' entry is a type name or a non-empty array of type names",
                           self.document.span(path))
                continue
            for position, member in enumerate(members):
                span = self.document.span(path if isinstance(entry, str) else path + (position,))
                if member not in known:
                    self.error(f"unknown part type '{member}'{suggestion(member, known)}", span)
                elif member in placed:
                    self.error(f"part type '{member}' appears twice in 'order'", span)
                placed.add(member)
            groups.append(tuple(members))
        for name in known:
            if name not in placed:
                self.error(f"part type '{name}' is missing from 'order': list every type once", header.span("order"))
        return tuple(groups), transition
