"""PDDL 2.1 export: a durative-action domain from a cell's schemas and a problem from its task.

The domain is written from ``cell.schemas`` (not from a fixed text), so constraints a user adds to
their cell's schemas carry over to any PDDL planner. The problem is written from the grounding in
:mod:`coldrt.cell.domain` — the same objects, static facts, initial state and goals POPStar searches over.

How the machine-tending semantics (docs/semantics.md) map onto PDDL 2.1:

* every schema is a durative action; its duration is a numeric function (``handling``, ``travel``,
  ``process_time``) or a constant; its preconditions hold at start, deletes happen at start, adds at
  end;
* the robot does one thing at a time: the robot's schemas take the lock ``robot_free`` at start and
  give it back at end; an action performed by another executor (``process``, by ``?m``) takes that
  object's lock ``idle ?m`` the same way, so a machine runs one processing at a time;
* kinds of location (machine, source, sink, buffer) are all the PDDL type ``location``, and a
  parameter of a narrower kind gets a static precondition such as ``is_machine ?m``: TAMER, the
  temporal planner the benchmarks run, rejects subtypes where their parent type is expected;
* the task's order between types becomes static ``waits_for ?p ?q`` facts and, on the schemas that take
  a part from the source, a quantified precondition that every part ``?p`` waits for has been
  delivered (or has entered its first machine) — the lifted form of the per-part gates of
  :func:`coldrt.cell.domain.ground`.

One difference remains and is documented for readers of PDDL plans: PDDL cannot force processing to
start the moment a load ends; a planner may start it later, which can only lengthen its plans.

Every name is made a PDDL identifier (lower case — PDDL is case-insensitive —, letters, digits and
``_``, a letter first, no PDDL keyword) by one :class:`PddlNames`, which keeps distinct names distinct.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from coldc.codegen.support import write_atomically
from coldrt.cell.cell import Cell
from coldrt.cell.domain import LOCATION_KINDS, ObjectKind, Problem, ground
from coldrt.cell.schedule import DROP, LOAD, PROCESS, Schedule
from coldrt.cell.strips import CONSTANT, ROBOT, Atom, Schema, TimeTable
from coldrt.cell.task import Task

RESERVED = frozenset(
    "define domain problem requirements types constants predicates functions action durative-action "
    "parameters duration condition effect precondition objects init goal metric and or not imply "
    "exists forall when at over start end all either object number minimize maximize total-time "
    "increase decrease assign scale-up scale-down".split()
)
ROBOT_LOCK = "robot_free"
EXECUTOR_LOCK = "idle"
WAITS_FOR = "waits_for"
PDDL_OBJECT = "object"  # PDDL's root type: the kind of whatever the cell's schemas do not type
DURATION_FUNCTIONS = {TimeTable.HANDLING: "handling", TimeTable.TRAVEL: "travel", TimeTable.PROCESS: "process_time"}
"""The numeric function that holds each of the cell's time tables."""


class PddlNames:
    """Assigns each original name a PDDL identifier, deterministically and without clashes.

    One table covers types, predicates, functions, actions and objects, because PDDL readers such as
    unified-planning's reject one identifier used for two of them; ``space`` tells a type ``machine``
    from a predicate ``machine``. Names are registered in a fixed order by the exporter; the first to
    want an identifier gets it, later ones a numbered variant (``m1``, ``m1_2``). ``original`` maps
    identifiers back to names, to read a planner's answer.
    """

    def __init__(self) -> None:
        self._ids: dict[tuple[str, str], str] = {}
        self.original: dict[str, str] = {}

    def __call__(self, name: str, space: str = "") -> str:
        key = (space, name)
        if key not in self._ids:
            base = re.sub(r"[^a-z0-9_]", "_", name.lower()).strip("_") or "x"
            if not base[0].isalpha():
                base = "n_" + base
            if base in RESERVED:
                base += "_"
            candidate, number = base, 1
            while candidate in self.original:
                number += 1
                candidate = f"{base}_{number}"
            self._ids[key] = candidate
            self.original[candidate] = name
        return self._ids[key]

    def predicate(self, predicate: str) -> str:
        return self(predicate, "predicate")

    def own(self, predicate: str) -> str:
        """A predicate of the export's own (locks, waits_for, is_machine), apart from the schemas'
        predicates: a user's ``robot_free`` stays a different predicate from the robot's lock."""
        return self(predicate, "own")

    def function(self, function: str) -> str:
        return self(function, "function")

    def action(self, schema_name: str) -> str:
        return self(schema_name, "action")

    def object(self, name: str) -> str:
        return self(name, "object")


@dataclass(frozen=True)
class PddlExport:
    """The two PDDL texts, the map from their identifiers back to the cell's and task's names, and
    the grounding they were written from (to read a planner's plan back)."""

    domain: str
    problem: str
    original: Mapping[str, str]
    grounding: Problem = field(repr=False, compare=False)

    def write(self, directory: str | Path) -> tuple[Path, Path]:
        """Write ``domain.pddl`` and ``problem.pddl`` into ``directory`` (created if needed), each
        atomically, so a failed write leaves the previous file whole."""
        directory = Path(directory)
        domain_path, problem_path = directory / "domain.pddl", directory / "problem.pddl"
        write_atomically(domain_path, self.domain, encoding="utf-8")
        write_atomically(problem_path, self.problem, encoding="utf-8")
        return domain_path, problem_path


def export_pddl(cell: Cell, task: Task) -> PddlExport:
    """The PDDL domain and problem of ``task`` in ``cell``."""
    return _Exporter(cell, task).export()


def _fmt(value: float) -> str:
    """A number PDDL readers accept (no exponent), exact to the microsecond."""
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return text if text not in ("", "-0") else "0"


class _Exporter:
    def __init__(self, cell: Cell, task: Task):
        self.cell = cell
        self.task = task
        self.problem: Problem = ground(cell, task)
        self.ids = PddlNames()
        self.gates = self._gates()
        self.executor_kinds = sorted(
            {_parameter_kind(schema, schema.executor) for schema in cell.schemas if schema.executor != ROBOT}
        )
        self._register_names()

    # -- what the grounding says about order ---------------------------------------------------------

    def _gates(self) -> dict[str, set[Atom]]:
        """Per part, the facts that must hold before it leaves the source: the preconditions the
        grounding adds to actions beyond their schema's."""
        gates: dict[str, set[Atom]] = {}
        entry_part = {atom: part for part, atom in self.problem.entry.items()}
        for action in self.problem.actions:
            binding = dict(zip((p.name for p in action.schema.parameters), action.args))
            schema_pre = {Atom(a.predicate, tuple(binding.get(x, x) for x in a.args)) for a in action.schema.pre}
            extra = action.pre - schema_pre
            for atom in action.delete:
                if atom in entry_part and extra:
                    gates.setdefault(entry_part[atom], set()).update(extra)
        return gates

    def _gate_predicate(self) -> str | None:
        predicates = {atom.predicate for atoms in self.gates.values() for atom in atoms}
        if len(predicates) > 1 or any(len(atom.args) != 1 for atoms in self.gates.values() for atom in atoms):
            raise ValueError(f"cannot express the task order in PDDL: gates {sorted(predicates)}")
        return next(iter(predicates), None)

    # -- names ---------------------------------------------------------------------------------------

    def _kinds(self) -> list[str]:
        kinds = set(self.problem.objects)
        for schema in self.cell.schemas:
            kinds.update(parameter.kind for parameter in schema.parameters)
        return sorted(kinds)

    def _predicates(self) -> dict[str, tuple[str, ...]]:
        """Each predicate with the kind of each argument, the narrowest one all its uses share
        (temporal planners such as TAMER check argument types strictly)."""
        object_kind = dict(self._objects())
        uses: dict[str, list[tuple[str, ...]]] = {}
        for schema in self.cell.schemas:
            kinds = {p.name: p.kind for p in schema.parameters}
            for atom in schema.pre + schema.add + schema.delete:
                uses.setdefault(atom.predicate, []).append(
                    tuple(kinds.get(arg, object_kind.get(arg, PDDL_OBJECT)) for arg in atom.args)
                )
        for atom in sorted(self.problem.static | self.problem.init | set(self.problem.goals)):
            uses.setdefault(atom.predicate, []).append(tuple(object_kind.get(a, PDDL_OBJECT) for a in atom.args))
        declared = {}
        for predicate, signatures in sorted(uses.items()):
            arity = len(signatures[0])
            if any(len(signature) != arity for signature in signatures):
                raise ValueError(f"predicate {predicate} is used with different numbers of arguments")
            declared[predicate] = tuple(_join(signature[i] for signature in signatures) for i in range(arity))
        return declared

    def _objects(self) -> list[tuple[str, str]]:
        """Every object with its most specific kind (a machine is a machine, not just a location)."""
        kind_of: dict[str, str] = {}
        for kind in sorted(self.problem.objects, key=lambda k: (k == ObjectKind.LOCATION, k)):
            for name in self.problem.objects[kind]:
                kind_of.setdefault(name, kind)
        return sorted(kind_of.items())

    def _register_names(self) -> None:
        """Give out identifiers in a fixed order, the fixed words of the export first, so that the
        same cell and task always give the same text."""
        for kind in [PDDL_OBJECT, ObjectKind.LOCATION, *self._kinds()]:
            self.type_(kind)
        for predicate in (ROBOT_LOCK, EXECUTOR_LOCK, WAITS_FOR, *(f"is_{k}" for k in self.location_subkinds())):
            self.ids.own(predicate)
        for predicate in self._predicates():
            self.ids.predicate(predicate)
        for function in DURATION_FUNCTIONS.values():
            self.ids.function(function)
        for schema in self.cell.schemas:
            self.ids.action(schema.name)
        for name, _ in self._objects():
            self.ids.object(name)

    def type_(self, kind: str) -> str:
        """The PDDL type of a kind: every kind of location is the one type ``location`` (see
        :meth:`kind_predicate`), anything else a type of its own."""
        if kind == PDDL_OBJECT:
            return PDDL_OBJECT
        return self.ids(ObjectKind.LOCATION if kind in LOCATION_KINDS else kind, "type")

    def kind_predicate(self, kind: str) -> str:
        """``is_machine`` and the like: the kind of a location as a static fact. Types stay flat
        because TAMER (unified-planning's temporal engine) rejects a machine where a location is
        expected, so a parameter of kind machine is a location with the precondition is_machine."""
        return self.ids.own(f"is_{kind}")

    def location_subkinds(self) -> list[str]:
        """The kinds of location that schema parameters name, other than ``location`` itself."""
        return sorted({p.kind for s in self.cell.schemas for p in s.parameters
                       if p.kind in LOCATION_KINDS and p.kind != ObjectKind.LOCATION})

    def time_function(self, table: str) -> str:
        """The numeric function of one of the cell's time tables."""
        return self.ids.function(DURATION_FUNCTIONS[table])

    # -- texts ---------------------------------------------------------------------------------------

    def export(self) -> PddlExport:
        return PddlExport(self._domain(), self._problem(), dict(self.ids.original), self.problem)

    def _type_decl(self) -> list[str]:
        others = [k for k in self._kinds() if k not in LOCATION_KINDS and k != PDDL_OBJECT]
        return [" ".join([self.type_(ObjectKind.LOCATION), *(self.type_(k) for k in others)]) + f" - {PDDL_OBJECT}"]

    def _domain(self) -> str:
        gate = self._gate_predicate()
        requirements = [":typing", ":durative-actions", ":numeric-fluents"]
        if gate is not None:
            requirements += [":universal-preconditions", ":disjunctive-preconditions"]
        signatures: dict[str, tuple[str, ...]] = {self.ids.own(ROBOT_LOCK): ()}
        if self.executor_kinds:
            signatures[self.ids.own(EXECUTOR_LOCK)] = (_join(self.executor_kinds),)
        if gate is not None:
            signatures[self.ids.own(WAITS_FOR)] = (ObjectKind.PART, ObjectKind.PART)
        signatures.update({self.ids.predicate(p): kinds for p, kinds in self._predicates().items()})
        signatures.update({self.kind_predicate(kind): (ObjectKind.LOCATION,) for kind in self.location_subkinds()})
        predicates = [
            "(" + " ".join([p, *(f"?a{i} - {self.type_(k)}" for i, k in enumerate(kinds))]) + ")"
            for p, kinds in sorted(signatures.items())
        ]
        location = self.type_(ObjectKind.LOCATION)
        functions = [
            f"({self.time_function(TimeTable.HANDLING)} ?l - {location})",
            f"({self.time_function(TimeTable.TRAVEL)} ?a - {location} ?b - {location})",
            f"({self.time_function(TimeTable.PROCESS)} ?m - {self.type_(ObjectKind.MACHINE)} "
            f"?p - {self.type_(ObjectKind.PART)})",
        ]
        constants = self._constants()
        lines = [
            f"; generated by coldc from the schemas of cell {_comment(self.cell.name)}",
            f"(define (domain {self.ids(self.cell.name, 'domain')})",
            f"  (:requirements {' '.join(requirements)})",
            "  (:types",
            *(f"    {line}" for line in self._type_decl()),
            "  )",
        ]
        if constants:
            lines += ["  (:constants", *(f"    {self.ids.object(c)} - {self.type_(k)}" for c, k in constants), "  )"]
        lines += ["  (:predicates", *(f"    {p}" for p in predicates), "  )"]
        lines += ["  (:functions", *(f"    {f}" for f in functions), "  )"]
        for schema in self.cell.schemas:
            lines += self._action(schema, gate)
        lines.append(")")
        return "\n".join(lines) + "\n"

    def _constants(self) -> list[tuple[str, str]]:
        """Object names written into schemas themselves (an argument without ``?``), with their kind."""
        kinds = dict(self._objects())
        used = sorted({arg for s in self.cell.schemas for a in s.pre + s.add + s.delete for arg in a.args
                       if not arg.startswith("?")})
        return [(c, kinds.get(c, PDDL_OBJECT)) for c in used]

    def _action(self, schema: Schema, gate: str | None) -> list[str]:
        variables = PddlNames()  # a schema's own scope: ?a-b and ?a_b must not become one variable

        def term(arg: str) -> str:
            return "?" + variables(arg[1:]) if arg.startswith("?") else self.ids.object(arg)

        def atom_text(atom: Atom) -> str:
            return "(" + " ".join([self.ids.predicate(atom.predicate), *(term(a) for a in atom.args)]) + ")"

        parameters = " ".join(f"{term(p.name)} - {self.type_(p.kind)}" for p in schema.parameters)
        if schema.executor == ROBOT:
            lock = f"({self.ids.own(ROBOT_LOCK)})"
        else:
            lock = f"({self.ids.own(EXECUTOR_LOCK)} {term(schema.executor)})"
        conditions = [f"(at start {lock})"]
        conditions += [f"(at start ({self.kind_predicate(p.kind)} {term(p.name)}))" for p in schema.parameters
                       if p.kind in self.location_subkinds()]
        conditions += [f"(at start {atom_text(a)})" for a in schema.pre]
        entry = next(iter(self.problem.entry.values()), None)
        if gate is not None and entry is not None:
            for atom in schema.delete:
                if atom.predicate == entry.predicate and atom.args and atom.args[0].startswith("?"):
                    quantified = "?" + variables("waiting_for")
                    conditions.append(
                        f"(at start (forall ({quantified} - {self.type_(ObjectKind.PART)}) "
                        f"(imply ({self.ids.own(WAITS_FOR)} {term(atom.args[0])} {quantified}) "
                        f"({self.ids.predicate(gate)} {quantified}))))"
                    )
        if schema.duration.function == CONSTANT:
            duration = _fmt(schema.duration.value)
        elif schema.duration.function in DURATION_FUNCTIONS:
            function = self.time_function(schema.duration.function)
            duration = "(" + " ".join([function, *(term(a) for a in schema.duration.args)]) + ")"
        else:
            raise ValueError(f"schema {schema.name}: cannot express the duration {schema.duration} in PDDL")
        effects = [f"(at start (not {lock}))", f"(at end {lock})"]
        effects += [f"(at start (not {atom_text(a)}))" for a in schema.delete if a not in schema.add]
        effects += [f"(at end {atom_text(a)})" for a in schema.add]
        return [
            f"  (:durative-action {self.ids.action(schema.name)}",
            f"    :parameters ({parameters})",
            f"    :duration (= ?duration {duration})",
            "    :condition (and",
            *(f"      {c}" for c in conditions),
            "    )",
            "    :effect (and",
            *(f"      {e}" for e in effects),
            "    )",
            "  )",
        ]

    def _fact(self, atom: Atom) -> str:
        return "(" + " ".join([self.ids.predicate(atom.predicate), *(self.ids.object(a) for a in atom.args)]) + ")"

    def _problem(self) -> str:
        constants = {c for c, _ in self._constants()}
        by_kind: dict[str, list[str]] = {}
        for obj, kind in self._objects():
            if obj not in constants:
                by_kind.setdefault(self.type_(kind), []).append(self.ids.object(obj))
        init = [f"({self.ids.own(ROBOT_LOCK)})"]
        for kind in self.executor_kinds:
            init += [f"({self.ids.own(EXECUTOR_LOCK)} {self.ids.object(o)})"
                     for o in self.problem.objects.get(kind, ())]
        init += sorted(self._fact(a) for a in self.problem.static | self.problem.init)
        for kind in self.location_subkinds():
            init += [f"({self.kind_predicate(kind)} {self.ids.object(o)})" for o in self.problem.objects.get(kind, ())]
        for part, atoms in sorted(self.gates.items()):
            waits_for = self.ids.own(WAITS_FOR)
            init += sorted(f"({waits_for} {self.ids.object(part)} {self.ids.object(a.args[0])})" for a in atoms)
        init += self._numbers()
        lines = [
            f"; generated by coldc: task {_comment(self.task.name)} in cell {_comment(self.cell.name)}",
            f"(define (problem {self.ids(self.task.name, 'problem')})",
            f"  (:domain {self.ids(self.cell.name, 'domain')})",
            "  (:objects",
            *(f"    {' '.join(names)} - {pddl_type}" for pddl_type, names in sorted(by_kind.items())),
            "  )",
            "  (:init",
            *(f"    {fact}" for fact in init),
            "  )",
            "  (:goal (and",
            *(f"    {self._fact(goal)}" for goal in self.problem.goals),
            "  ))",
            "  (:metric minimize (total-time))",
            ")",
        ]
        return "\n".join(lines) + "\n"

    def _numbers(self) -> list[str]:
        locations = self.problem.objects.get(ObjectKind.LOCATION, ())
        tables = (TimeTable.HANDLING, TimeTable.TRAVEL, TimeTable.PROCESS)
        handling, travel, process = (self.time_function(table) for table in tables)
        facts = [f"(= ({handling} {self.ids.object(place)}) {_fmt(self.cell.handling_time(place))})"
                 for place in locations]
        facts += [
            f"(= ({travel} {self.ids.object(a)} {self.ids.object(b)}) {_fmt(self.cell.travel_time(a, b))})"
            for a in locations for b in locations
        ]
        for machine in self.cell.machines:
            for part, type_name in self.task.parts():
                if type_name in machine.process:
                    time = _fmt(machine.process[type_name])
                    facts.append(f"(= ({process} {self.ids.object(machine.name)} {self.ids.object(part)}) {time})")
        return facts


def _join(kinds: Iterable[str]) -> str:
    """The narrowest kind covering all of ``kinds``: itself, ``location``, or ``object``."""
    distinct = set(kinds)
    if len(distinct) == 1:
        return distinct.pop()
    return ObjectKind.LOCATION if distinct <= set(LOCATION_KINDS) else PDDL_OBJECT


def _parameter_kind(schema: Schema, parameter: str) -> str:
    for p in schema.parameters:
        if p.name == parameter:
            return p.kind
    raise ValueError(f"schema {schema.name}: executor {parameter} is not one of its parameters")


def _comment(text: str) -> str:
    """Text safe inside a one-line PDDL comment."""
    return " ".join(text.split())


@dataclass(frozen=True)
class PlanStep:
    """One action of a PDDL planner's timed plan, in the plan's own identifiers."""

    start: float
    action: str
    args: tuple[str, ...]
    duration: float


def read_plan(export: PddlExport, steps: Iterable[PlanStep]) -> Schedule:
    """A PDDL planner's timed plan as a schedule in the cell's names.

    Robot actions keep the planner's times. PDDL cannot say that processing starts the moment a load
    ends, so a planner may start it later (TAMER, for one, separates actions by a small epsilon);
    the schedule starts each processing at the end of the load before it, as the semantics have it — which never
    delays anything that followed in the planner's plan. An action the export did not write raises
    KeyError.
    """
    by_name = {(action.schema.name, action.args): action for action in export.grounding.actions}
    timed = []
    for step in steps:
        schema = export.original[step.action.lower()]
        args = tuple(export.original[arg.lower()] for arg in step.args)
        timed.append(by_name[(schema, args)].scheduled(step.start, step.start + step.duration))
    timed.sort(key=lambda a: (a.start, a.end))
    actions = []
    for action in timed:
        if action.op == PROCESS:
            load = max(
                (a for a in timed if a.op == LOAD and a.part == action.part and a.location == action.location
                 and a.end <= action.start),
                key=lambda a: a.end, default=None,
            )
            if load is not None:
                action = replace(action, start=load.end, end=load.end + (action.end - action.start))
        actions.append(action)
    makespan = max((a.end for a in actions if a.op == DROP), default=0.0)
    return Schedule(makespan, tuple(actions))
