"""Instructions to landmarks: a machine-tending meaning frame becomes the planner's :class:`Task`.

``examples/machine_tending.cold`` computes ``{jobs, order}``; each job is ``{type, count, route}``
with a route of ``stage(...)`` values (docs/cold.md §9). :func:`task_from_frame` maps that frame onto
:class:`coldrt.cell.task.Task`, using the cell to turn what the user said into machines: a machine's own
name, a machine class (all machines whose name is the class word, alone or followed by a non-letter:
``mill`` → ``mill1``, ``mill_2``), or a pointed-at machine (a gesture target). The user's stages are
the planner's landmarks.

What cannot be mapped is not guessed: every problem is a typed :class:`LandmarkProblem` (which job,
which slot, what to offer instead) and all of them are raised together in one
:class:`LandmarkError`, so the dialog can turn each into a question. docs/spatial.md ("Landmarks")
documents the rules.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

from coldrt.cell.cell import Cell, LocationKind
from coldrt.cell.task import PartType, Stage, Task, Transition
from coldrt.cold.meaning import Record, RouteStage, Symbol, Target, Value
from coldrt.limits import MAX_PARTS_PER_TASK


class ProblemKind(str, Enum):
    MALFORMED = "malformed"  # the frame does not have the documented shape (a grammar's or caller's mistake)
    MISSING_COUNT = "missing_count"
    INVALID_COUNT = "invalid_count"
    MISSING_TYPE = "missing_type"
    DUPLICATE_TYPE = "duplicate_type"
    MISSING_ROUTE = "missing_route"
    UNKNOWN_MACHINE = "unknown_machine"
    NOT_A_MACHINE = "not_a_machine"
    EMPTY_CLASS = "empty_class"
    NO_PROCESS_TIME = "no_process_time"
    UNKNOWN_ORDER = "unknown_order"


_SLOTS = {
    ProblemKind.MISSING_COUNT: "count", ProblemKind.INVALID_COUNT: "count",
    ProblemKind.MISSING_TYPE: "type", ProblemKind.DUPLICATE_TYPE: "type",
    ProblemKind.UNKNOWN_ORDER: "order", ProblemKind.MALFORMED: "jobs",
}


@dataclass(frozen=True)
class LandmarkProblem:
    """One thing the frame says that the cell cannot turn into a task.

    ``job`` and ``stage`` are 0-based positions in the frame (None: not about one job or stage);
    ``subject`` is the machine, type or value concerned; ``options`` what the user could say instead.
    """

    kind: ProblemKind
    message: str
    job: int | None = None
    stage: int | None = None
    subject: str | None = None
    options: tuple[str, ...] = ()

    @property
    def slot(self) -> str:
        """The job-frame slot a dialog question about this problem would fill."""
        return _SLOTS.get(self.kind, "route")


class LandmarkError(Exception):
    """Raised when a frame cannot become a task; carries every problem found."""

    def __init__(self, problems: tuple[LandmarkProblem, ...]):
        self.problems = problems
        super().__init__("; ".join(problem.message for problem in problems))


_ORDERS = {"free": None, **{transition.value: transition for transition in Transition}}


def task_from_frame(frame: Value, cell: Cell, *, name: str = "instruction",
                    known_routes: Mapping[str, tuple[Stage, ...]] | None = None,
                    default_type: str | None = None) -> Task:
    """The task an instruction frame asks for in ``cell``; raises :class:`LandmarkError`.

    ``known_routes`` gives the routes of part types named earlier (a quota job such as "make five of
    type a" has no route of its own). A job that names no type gets ``default_type`` when given,
    else the one part type every machine of its route processes (if exactly one is left once the
    other jobs' types are taken); otherwise the type is a MISSING_TYPE problem.
    """
    return _Mapper(cell, dict(known_routes or {}), default_type).task(frame, name)


def machine_class(cell: Cell, word: str) -> tuple[str, ...]:
    """The machines of ``cell`` that a class word stands for, in cell order (case-insensitive)."""
    if not word:
        return ()
    pattern = re.compile(re.escape(word) + r"(?![a-z])", re.IGNORECASE)
    return tuple(m.name for m in cell.machines if pattern.match(m.name))


class _Mapper:
    def __init__(self, cell: Cell, known_routes: dict[str, tuple[Stage, ...]], default_type: str | None):
        self.cell = cell
        self.known_routes = known_routes
        self.default_type = default_type
        self.problems: list[LandmarkProblem] = []

    def problem(self, kind: ProblemKind, message: str, job: int | None = None, stage: int | None = None,
                **details) -> None:
        """Record a problem; its message starts with where it is ("job 1, stage 2: ...")."""
        where = ", ".join(f"{label} {position + 1}" for label, position in (("job", job), ("stage", stage))
                          if position is not None)
        self.problems.append(LandmarkProblem(kind, f"{where}: {message}" if where else message, job, stage,
                                             **details))

    def task(self, frame: Value, name: str) -> Task:
        jobs = frame.get("jobs") if isinstance(frame, Record) else None
        if not isinstance(frame, Record) or not isinstance(jobs, tuple) or not jobs:
            raise LandmarkError((LandmarkProblem(
                ProblemKind.MALFORMED, "an instruction frame is a record {jobs, order} with at least one job"),))
        transition = self.order(frame.get("order"))
        said = [self.said_type(index, job) for index, job in enumerate(jobs)]
        types: list[PartType] = []
        total = 0
        for index, job in enumerate(jobs):
            part_type = self.part_type(index, job, said)
            if part_type is not None:
                types.append(part_type)
                total += part_type.count
                if total > MAX_PARTS_PER_TASK:  # each count is within the limit, all of them are not
                    self.problem(ProblemKind.INVALID_COUNT, f"{total:,} parts in all is more than one task may"
                                 f" have ({MAX_PARTS_PER_TASK:,})", job=index, subject=str(part_type.count))
        self.check_distinct(types)
        if self.problems:
            raise LandmarkError(tuple(self.problems))
        groups = tuple((t.name,) for t in types) if transition is not None else ()
        return Task(name=name, types=tuple(types), groups=groups, transition=transition or Transition.FINISHED)

    def order(self, value: Value) -> Transition | None:
        word = value.name if isinstance(value, Symbol) else "free" if value is None else None
        if word not in _ORDERS:
            self.problem(ProblemKind.UNKNOWN_ORDER, f"unknown order {_shown(value)}: use #free, #finished or #entered",
                         subject=_shown(value), options=tuple(f"#{o}" for o in _ORDERS))
            return None
        return _ORDERS[word]

    def said_type(self, index: int, job: Value) -> str | None:
        value = job.get("type") if isinstance(job, Record) else None
        if isinstance(value, Symbol):
            value = value.name
        if value is None or (isinstance(value, str) and value.strip()):
            return value
        self.problem(ProblemKind.MALFORMED, f"a part type is a name, not {_shown(value)}", job=index)
        return None

    def part_type(self, index: int, job: Value, said: list[str | None]) -> PartType | None:
        if not isinstance(job, Record):
            self.problem(ProblemKind.MALFORMED, "a job is a record {type, count, route}", job=index)
            return None
        count = self.count(index, job.get("count"))
        type_name = said[index]
        written_route = job.get("route")
        if written_route is None:
            route = self.known_route(index, type_name)
        else:
            route = self.route(index, written_route)
            if route is not None and type_name is None:
                type_name = self.unnamed_type(index, route, said)
        if route is None or type_name is None or count is None:
            return None
        if not self.processes(index, route, type_name):
            return None
        return PartType(name=type_name, route=route, count=count)

    def count(self, index: int, value: Value) -> int | None:
        if value is None:
            self.problem(ProblemKind.MISSING_COUNT, "how many parts is not said", job=index)
            return None
        if (not isinstance(value, (int, float)) or isinstance(value, bool) or not float(value).is_integer()
                or value < 1):
            self.problem(ProblemKind.INVALID_COUNT, f"a count is a whole number of at least 1, "
                         f"not {_shown(value)}", job=index, subject=_shown(value))
            return None
        if value > MAX_PARTS_PER_TASK:
            self.problem(ProblemKind.INVALID_COUNT, f"{int(value):,} parts is more than one task may have"
                         f" ({MAX_PARTS_PER_TASK:,})", job=index, subject=_shown(value))
            return None
        return int(value)

    def known_route(self, index: int, type_name: str | None) -> tuple[Stage, ...] | None:
        if type_name is None:
            self.problem(ProblemKind.MISSING_TYPE, "the job names neither a route nor a part type",
                         job=index, options=tuple(sorted(self.known_routes)))
            return None
        if type_name not in self.known_routes:
            self.problem(ProblemKind.MISSING_ROUTE, f"the route of type {type_name!r} is not known",
                         job=index, subject=type_name)
            return None
        # checked like a spoken route: it may come from another cell or an older instruction
        return self.stages(index, tuple(RouteStage(stage.machines) for stage in self.known_routes[type_name]))

    def route(self, index: int, value: Value) -> tuple[Stage, ...] | None:
        if not isinstance(value, tuple) or not value or not all(isinstance(s, RouteStage) for s in value):
            self.problem(ProblemKind.MALFORMED, "a route is a non-empty list of stage(...) values", job=index)
            return None
        return self.stages(index, value)

    def stages(self, index: int, route: tuple[RouteStage, ...]) -> tuple[Stage, ...] | None:
        stages = [self.stage(index, position, stage) for position, stage in enumerate(route)]
        mapped = tuple(s for s in stages if s is not None)
        return mapped if len(mapped) == len(stages) else None

    def stage(self, index: int, position: int, stage: RouteStage) -> Stage | None:
        machines: list[str] = []
        ok = bool(stage.machines)
        if not ok:
            self.problem(ProblemKind.MALFORMED, "a stage names no machine", job=index, stage=position)
        for value in stage.machines:
            expanded = self.machines(index, position, value)
            ok &= expanded is not None
            machines.extend(m for m in expanded or () if m not in machines)  # "the mill or one of the mills"
        return Stage(tuple(machines)) if ok else None

    def machines(self, index: int, position: int, value: Value) -> tuple[str, ...] | None:
        """A stage's value as machines: a name or pointed-at target (else a class), or a #class symbol."""
        where = {"job": index, "stage": position}
        names = tuple(m.name for m in self.cell.machines)
        if isinstance(value, Symbol):
            members = machine_class(self.cell, value.name)
            if not members:
                self.problem(ProblemKind.EMPTY_CLASS, f"the cell {self.cell.name!r} has no machine of the class "
                             f"{value.name!r}", subject=value.name, options=names, **where)
                return None
            return members
        word = value.name if isinstance(value, Target) else value
        if not isinstance(word, str) or not word:
            self.problem(ProblemKind.MALFORMED, f"{_shown(value)} does not name a machine", **where)
            return None
        location = next((loc for loc in self.cell.locations if loc.name == word), None)
        if location is not None and location.kind is not LocationKind.MACHINE:
            self.problem(ProblemKind.NOT_A_MACHINE, f"{word!r} is a {location.kind.value}, not a machine",
                         subject=word, options=names, **where)
            return None
        if location is not None:
            return (word,)
        members = () if isinstance(value, Target) else machine_class(self.cell, word)
        if not members:
            self.problem(ProblemKind.UNKNOWN_MACHINE, f"the cell {self.cell.name!r} has no machine {word!r}"
                         + ("" if isinstance(value, Target) else " and no machine of that class")
                         + f" (its machines: {', '.join(names) or 'none'})", subject=word, options=names, **where)
            return None
        return members

    def unnamed_type(self, index: int, route: tuple[Stage, ...], said: list[str | None]) -> str | None:
        if self.default_type is not None:
            return self.default_type
        common = set.intersection(*(set(self.cell.location(m).process) for s in route for m in s.machines))
        options = tuple(sorted(common - {t for t in said if t is not None}))
        if len(options) == 1:
            return options[0]
        self.problem(ProblemKind.MISSING_TYPE, "which part type is not said"
                     + (f" (the route can make {', '.join(options)})" if options else
                        " and no part type can take this whole route"), job=index, options=options)
        return None

    def processes(self, index: int, route: tuple[Stage, ...], type_name: str) -> bool:
        ok = True
        for position, stage in enumerate(route):
            for machine in stage.machines:
                if type_name not in self.cell.location(machine).process:
                    self.problem(ProblemKind.NO_PROCESS_TIME, f"machine {machine!r} does not process type "
                                 f"{type_name!r} (no processing time in the cell)", job=index, stage=position,
                                 subject=machine)
                    ok = False
        return ok

    def check_distinct(self, types: list[PartType]) -> None:
        seen: set[str] = set()
        for part_type in types:
            if part_type.name in seen:
                self.problem(ProblemKind.DUPLICATE_TYPE, f"type {part_type.name!r} is given by two jobs; a type has "
                             "one route and one count", subject=part_type.name)
            seen.add(part_type.name)


def _shown(value: Value) -> str:
    """A frame value as a message shows it (symbols as COLD writes them)."""
    return f"#{value.name}" if isinstance(value, Symbol) else repr(value)
