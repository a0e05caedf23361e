"""The neutral benchmark instance format (docs/formats.md §Instances) to and from (Cell, Task).

An instance is the default machine-tending problem with nothing else: grippers, one handling time,
travel times, processing times and part types with routes, counts and order. It exists so that
POPStar, the CP-SAT model and PDDL planners solve the very same problem. A cell built from an
instance has IN as its source, OUT as its sink, no poses, and the default domain's schemas.

Two additions to the shared format, both optional, so instances stay lossless for every Task:
``"grippers"`` may list gripper names instead of giving a count (a count ``n`` means ``g1 … gn``), and
``"transition": "entered"`` says a later group of ``order`` may start once every part of the group
before it has entered its first machine (the default, ``"finished"``, is the shared format's meaning).

Mistakes in an instance file are reported as diagnostics that name the JSON path of the offending key
(``types.A.route[1][0]``) and, when the text is at hand, its line and column.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from coldrt.cell.cell import Cell, Gripper, Location, LocationKind, Robot
from coldrt.cell.domain import DEFAULT_SCHEMAS
from coldrt.cell.task import PartType, Stage, Task, Transition, shared_part_name
from coldrt.diagnostics import Diagnostic, DiagnosticError, Span, error
from coldrt.limits import (
    MAX_GRIPPERS,
    MAX_LOCATIONS,
    MAX_PARTS_PER_TASK,
    MAX_SECONDS,
    SourceKind,
    SourceRefused,
    read_source_text,
)
from coldrt.sourcetext import KeyPath, LineIndex, locate_json, refuse_absurd_text, unusable_numbers

SOURCE, SINK = "IN", "OUT"
TOP_KEYS = ("name", "grippers", "handling", "start", "travel", "machines", "types", "order", "transition")
MISSING = object()
"""What :meth:`_InstanceReader.required` gives for an absent key (JSON's null is a value, None)."""


def load_instance(path: str | Path) -> tuple[Cell, Task]:
    """Read an instance file; every mistake in it is raised at once as a DiagnosticError."""
    path = str(path)
    try:
        text = read_source_text(path, SourceKind.INSTANCE)
    except SourceRefused as refused:
        raise DiagnosticError([error(f"cannot read the instance: {refused.reason}", Span(path, 1, 1))]) from None
    refuse_absurd_text(text, path, "json")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as problem:
        where = Span(path, problem.lineno, problem.colno)
        raise DiagnosticError([error(f"not valid JSON: {problem.msg}", where)]) from None
    return instance_from_dict(data, source=path, text=text)


def instance_from_dict(data: Any, *, source: str = "<instance>", text: str | None = None) -> tuple[Cell, Task]:
    """Build the (Cell, Task) an instance describes. ``source`` names it in messages; with ``text``
    (the JSON it was read from) messages also give the line and column of the offending key."""
    return _InstanceReader(source, text).read(data)


def instance_to_dict(cell: Cell, task: Task) -> dict:
    """The instance of ``cell`` and ``task``; raises ValueError, saying why, for a cell that has more
    than the format can say (buffers, per-location handling times, its own schemas or facts), rather
    than dropping it. Poses are left out: the instance gives travel times instead."""
    problems = _unrepresentable(cell)
    if problems:
        raise ValueError(f"cell {cell.name} cannot be written as an instance: " + "; ".join(problems))
    locations = [location.name for location in cell.locations]
    gripper_names = [gripper.name for gripper in cell.grippers]
    counted = gripper_names == _default_gripper_names(len(gripper_names))  # g1 … gn: written as a count
    data: dict = {
        "name": task.name,
        "grippers": len(gripper_names) if counted else gripper_names,
        "handling": cell.handling,
        "start": cell.start,
        "travel": {a: {b: cell.travel_time(a, b) for b in locations if b != a} for a in locations},
        "machines": {machine.name: {"process": dict(machine.process)} for machine in cell.machines},
        "types": {
            part_type.name: {"route": [list(stage.machines) for stage in part_type.route], "count": part_type.count}
            for part_type in task.types
        },
    }
    if task.groups:
        data["order"] = [list(group) for group in task.groups]
        if task.transition is not Transition.FINISHED:
            data["transition"] = task.transition.value
    return data


def _default_gripper_names(count: int) -> list[str]:
    return [f"g{i}" for i in range(1, count + 1)]


def _unrepresentable(cell: Cell) -> list[str]:
    problems = []
    sources = [location.name for location in cell.locations_of(LocationKind.SOURCE)]
    sinks = [location.name for location in cell.locations_of(LocationKind.SINK)]
    if sources != [SOURCE] or sinks != [SINK]:
        problems.append(f"the format has exactly one source named {SOURCE} and one sink named {SINK}")
    if cell.locations_of(LocationKind.BUFFER):
        problems.append("the format has no buffers")
    if any(location.handling not in (None, cell.handling) for location in cell.locations):
        problems.append("the format has one handling time for every location")
    if cell.schemas != DEFAULT_SCHEMAS or cell.facts:
        problems.append("the format has only the default domain's schemas and no extra facts")
    return problems


def path_text(path: KeyPath) -> str:
    """``types.A.route[1][0]``; a key that is not a plain name is quoted: ``machines["M 1"]``."""
    parts = []
    for key in path:
        if isinstance(key, int):
            parts.append(f"[{key}]")
        elif re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", key):
            parts.append(f".{key}" if parts else key)
        else:
            parts.append(f"[{json.dumps(key, ensure_ascii=False)}]")
    return "".join(parts) or "the instance"


def _shown(value: Any) -> str:
    """A value as JSON in a message, cut to 40 characters (only scalars are written out whole)."""
    if isinstance(value, (dict, list)):
        return "an object" if isinstance(value, dict) else "a list"
    return json.dumps(value)[:40]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _InstanceReader:
    """Checks an instance's JSON value key by key, collecting every mistake before giving up."""

    def __init__(self, source: str, text: str | None):
        self.source = source
        self.text = text
        self.lines = LineIndex.of(text or "")
        self.diagnostics: list[Diagnostic] = []

    def fail(self, path: KeyPath, message: str) -> None:
        self.diagnostics.append(error(f"{path_text(path)}: {message}", self.span(path)))

    def span(self, path: KeyPath) -> Span:
        if self.text is None:
            return Span(self.source, 1, 1)
        return self.lines.span(self.source, locate_json(self.text, path))

    # -- small typed readers --------------------------------------------------------------------------

    def table(self, value: Any, path: KeyPath, allowed: Sequence[str] | None = None) -> dict:
        if not isinstance(value, dict):
            self.fail(path, f"expected an object, found {_shown(value)}")
            return {}
        if allowed is not None:
            for key in value:
                if key not in allowed:
                    self.fail(path + (key,), f"unknown key '{key}' (expected one of: {', '.join(allowed)})")
        return value

    def required(self, table: dict, key: str, path: KeyPath) -> Any:
        """The value at ``key``, or :data:`MISSING` (reported) when the key is absent."""
        if key not in table:
            self.fail(path, f"missing '{key}'")
            return MISSING
        return table[key]

    def seconds(self, value: Any, path: KeyPath) -> float | None:
        if not _is_number(value) or not 0 <= value <= MAX_SECONDS:
            self.fail(path, f"expected a time in seconds (a number from 0 to {MAX_SECONDS:g}), found {_shown(value)}")
            return None
        return float(value)

    def whole(self, value: Any, path: KeyPath, minimum: int, maximum: int) -> int | None:
        if not isinstance(value, int) or isinstance(value, bool) or not minimum <= value <= maximum:
            self.fail(path, f"expected a whole number from {minimum} to {maximum:,}, found {_shown(value)}")
            return None
        return value

    def names(self, value: Any, path: KeyPath, what: str) -> list[str]:
        if not isinstance(value, list) or not value:
            self.fail(path, f"expected a non-empty list of {what}")
            return []
        good = []
        for index, name in enumerate(value):
            if not isinstance(name, str) or not name:
                self.fail(path + (index,), f"expected a name, found {_shown(name)}")
            else:
                good.append(name)
        return good

    # -- the instance ---------------------------------------------------------------------------------

    def read(self, data: Any) -> tuple[Cell, Task]:
        for path, why in unusable_numbers(data, None):
            self.fail(path, why)
        if self.diagnostics:
            raise DiagnosticError(self.diagnostics)
        top = self.table(data, (), TOP_KEYS)
        if not isinstance(data, dict):
            raise DiagnosticError(self.diagnostics)
        name = top.get("name", Path(self.source).stem)
        if not isinstance(name, str) or not name:
            self.fail(("name",), "expected a non-empty string")
            name = Path(self.source).stem
        grippers = self.grippers(self.required(top, "grippers", ()))
        handling_value = self.required(top, "handling", ())
        handling = self.seconds(handling_value, ("handling",)) if handling_value is not MISSING else None
        machines = self.machines(self.required(top, "machines", ()))
        locations = [SOURCE, SINK, *machines]
        start = top.get("start", SOURCE)
        if start not in locations:
            self.fail(("start",), f"'{start}' is not a location (one of: {', '.join(locations)})")
        travel_value = self.required(top, "travel", ())
        travel = self.travel(travel_value, locations) if travel_value is not MISSING else {}
        types = self.types(self.required(top, "types", ()), machines)
        groups = self.order(top.get("order", []), [part_type.name for part_type in types])
        transition = self.transition(top.get("transition", Transition.FINISHED.value))
        if self.diagnostics:
            raise DiagnosticError(self.diagnostics)
        assert handling is not None, "a missing or wrong handling time has been reported"
        cell = Cell(
            name=name,
            robot=Robot(),
            grippers=tuple(Gripper(gripper) for gripper in grippers),
            locations=(
                Location(SOURCE, LocationKind.SOURCE),
                Location(SINK, LocationKind.SINK),
                *(Location(machine, LocationKind.MACHINE, process=process) for machine, process in machines.items()),
            ),
            handling=handling,
            travel=travel,
            schemas=DEFAULT_SCHEMAS,
            start=start,
            source=None if self.source.startswith("<") else self.source,
        )
        return cell, Task(name, tuple(types), groups, transition)

    def grippers(self, value: Any) -> list[str]:
        if isinstance(value, list):
            names = self.names(value, ("grippers",), "gripper names")
            for index, gripper in enumerate(names):
                if gripper in names[:index]:
                    self.fail(("grippers", index), f"gripper '{gripper}' is named twice")
            return names
        count = self.whole(value, ("grippers",), 1, MAX_GRIPPERS) if value is not MISSING else None
        return _default_gripper_names(count or 0)

    def machines(self, value: Any) -> dict[str, dict[str, float]]:
        machines: dict[str, dict[str, float]] = {}
        written = self.table(value, ("machines",)) if value is not MISSING else {}
        if len(written) > MAX_LOCATIONS - 2:
            self.fail(("machines",), f"{len(written)} machines; an instance may have at most {MAX_LOCATIONS - 2}")
            return machines
        for machine, spec in written.items():
            path: KeyPath = ("machines", machine)
            if machine in (SOURCE, SINK) or not machine:
                self.fail(path, f"a machine cannot be named '{machine}' ({SOURCE} and {SINK} are the source and sink)")
                continue
            table = self.table(spec, path, ("process",))
            process_value = self.required(table, "process", path) if isinstance(spec, dict) else MISSING
            process = self.table(process_value, path + ("process",)) if process_value is not MISSING else {}
            machines[machine] = {
                part_type: seconds
                for part_type, time in process.items()
                if (seconds := self.seconds(time, path + ("process", part_type))) is not None
            }
        return machines

    def travel(self, value: Any, locations: list[str]) -> dict[tuple[str, str], float]:
        table = self.table(value, ("travel",))
        travel: dict[tuple[str, str], float] = {}
        for origin, row in table.items():
            if origin not in locations:
                self.fail(("travel", origin), f"'{origin}' is not a location (one of: {', '.join(locations)})")
                continue
            for destination, time in self.table(row, ("travel", origin)).items():
                path: KeyPath = ("travel", origin, destination)
                if destination not in locations:
                    self.fail(path, f"'{destination}' is not a location (one of: {', '.join(locations)})")
                elif (seconds := self.seconds(time, path)) is None:
                    continue
                elif destination == origin:
                    if seconds != 0:
                        self.fail(path, "travel from a location to itself takes 0 s")
                else:
                    travel[(origin, destination)] = seconds
        if table:
            for origin in locations:
                row = table.get(origin)
                if row is None:
                    self.fail(("travel",), f"missing the travel times from {origin}")
                elif isinstance(row, dict):
                    for destination in locations:
                        if destination != origin and destination not in row:
                            self.fail(("travel", origin), f"missing the travel time from {origin} to {destination}")
        return travel

    def types(self, value: Any, machines: dict[str, dict[str, float]]) -> list[PartType]:
        types = []
        for type_name, spec in self.table(value, ("types",)).items() if value is not MISSING else ():
            path: KeyPath = ("types", type_name)
            if not type_name:
                self.fail(path, "a part type needs a name")
                continue
            table = self.table(spec, path, ("route", "count"))
            if not isinstance(spec, dict):
                continue
            count_value = self.required(table, "count", path)
            count = self.whole(count_value, path + ("count",), 0, MAX_PARTS_PER_TASK) \
                if count_value is not MISSING else None
            route_value = self.required(table, "route", path)
            stages = []
            if route_value is not MISSING and not isinstance(route_value, list):
                self.fail(path + ("route",), "expected a list of stages, each a list of machines")
            for index, stage_value in enumerate(route_value if isinstance(route_value, list) else ()):
                stage_path = path + ("route", index)
                stage = self.names(stage_value, stage_path, "alternative machines")
                for position, machine in enumerate(stage):
                    if machine not in machines:
                        known = ", ".join(machines) or "none"
                        self.fail(stage_path + (position,), f"'{machine}' is not a machine (machines: {known})")
                    elif type_name not in machines[machine]:
                        self.fail(
                            ("machines", machine, "process"),
                            f"missing the processing time of type {type_name} on {machine} (its route uses {machine})",
                        )
                stages.append(Stage(tuple(stage)))
            if count is not None:
                types.append(PartType(type_name, tuple(stages), count))
        total = sum(part_type.count for part_type in types)
        if total > MAX_PARTS_PER_TASK:
            self.fail(("types",), f"the instance makes {total:,} parts; an instance may have at most "
                                  f"{MAX_PARTS_PER_TASK:,}")
            return []
        self.unique_part_names(types)
        return types

    def unique_part_names(self, types: list[PartType]) -> None:
        clash = shared_part_name((t.name, t.count) for t in types)
        if clash is not None:
            part, first, second = clash
            self.fail(("types", second), f"part {part} would be both a {first} and a {second}; rename one of the types")

    def order(self, value: Any, type_names: list[str]) -> tuple[tuple[str, ...], ...]:
        if not isinstance(value, list):
            self.fail(("order",), "expected a list of groups, each a list of part types")
            return ()
        groups = []
        placed: set[str] = set()
        for index, group_value in enumerate(value):
            group = self.names(group_value, ("order", index), "part types")
            for position, type_name in enumerate(group):
                if type_name not in type_names:
                    self.fail(("order", index, position), f"'{type_name}' is not a part type")
                elif type_name in placed:
                    self.fail(("order", index, position), f"type {type_name} is in two groups")
                placed.add(type_name)
            groups.append(tuple(group))
        return tuple(groups)

    def transition(self, value: Any) -> Transition:
        try:
            return Transition(value)
        except ValueError:
            choices = ", ".join(f'"{t.value}"' for t in Transition)
            self.fail(("transition",), f"expected one of {choices}, found {_shown(value)}")
            return Transition.FINISHED
