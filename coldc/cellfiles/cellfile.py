"""Cell files (TOML) → :class:`coldrt.cell.cell.Cell`, with a diagnostic at ``file:line:col`` for every mistake.

The format is documented key by key in docs/cells.md. The loader reads the whole file before it
gives up, so one run reports every problem: unknown keys (with a "did you mean"), missing or
mistyped values, quantities with a wrong or missing unit, names used twice, travel pairs nobody
gave, and schema texts that do not parse or use undeclared parameters. Nothing the user wrote is
changed silently: converting units is the only transformation, and derived travel times follow the
documented rule.

:func:`check_file` is what ``coldc check`` calls for every ``.toml`` file; it tells cell files
(a ``[cell]`` table) from task files (a ``[task]`` table) and checks both.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

from coldc.cellfiles import taskfile
from coldc.cellfiles.cellschemas import SchemaReader, parse_atom_text
from coldc.cellfiles.cellwarnings import approach_warnings, io_warnings, signal_name_warnings
from coldc.cellfiles.physical import read_pose, read_quantity, read_time, read_vector
from coldc.cellfiles.quantities import Dimension
from coldc.cellfiles.tomlsource import TableReader, read_toml, suggestion
from coldrt.cell.cell import Cell, Gripper, Location, LocationKind, Pose, Robot
from coldrt.cell.strips import Atom
from coldrt.diagnostics import Diagnostic, DiagnosticError, Span, error, warning
from coldrt.limits import MAX_GRIPPERS, MAX_LOCATIONS, MAX_SECONDS, SourceKind, SourceRefused, check_source_file
from coldrt.sourcetext import TomlDocument

RAPID_SIGNAL = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
"""I/O signal names go verbatim into RAPID (``SetDO``/``WaitDI``), so they must be RAPID identifiers."""

DERIVED_TRAVEL_DECIMALS = 2
"""Derived travel times are rounded to 0.01 s: they come from straight-line distance at a nominal
speed, so more digits would only pretend to a precision the estimate does not have."""

TOP_KEYS = ("cell", "robot", "grippers", "locations", "travel", "schemas")
CELL_KEYS = ("name", "handling", "start", "facts", "wait_timeout", "part_mass")
ROBOT_KEYS = ("model", "base", "urdf")
GRIPPER_KEYS = ("close_signal", "open_signal", "closed_signal", "opened_signal", "tcp", "mass", "cog", "grip_time")
LOCATION_KEYS = ("kind", "pose", "approach", "size", "handling", "process", "start_signal", "done_signal",
                 "ready_signal", "clear_signal", "part_signal")
TRAVEL_KEYS = ("speed", "symmetric", "times")
MACHINE_ONLY_KEYS = ("process", "start_signal", "done_signal", "ready_signal", "clear_signal")
SOURCE_ONLY_KEYS = ("part_signal",)


def load_cell(path: str) -> Cell:
    """Read a cell file; raise DiagnosticError carrying every diagnostic when any of them is an error."""
    return load_cell_with_warnings(path)[0]


def load_cell_with_warnings(path: str) -> tuple[Cell, tuple[Diagnostic, ...]]:
    """:func:`load_cell`, also giving the warnings of a cell file that has no errors."""
    cell, diagnostics = read_cell(read_toml(path))
    if cell is None or any(d.is_error for d in diagnostics):
        raise DiagnosticError(diagnostics)
    return cell, tuple(diagnostics)


def check_file(path: str) -> Sequence[Diagnostic]:
    """Every diagnostic for a cell file or a task file (told apart by a ``[cell]`` or ``[task]`` table).

    A task file that names its cell (``[task] cell = "…"``) is also checked against that cell.
    Never raises for a user's mistake.
    """
    try:
        document = read_toml(path)
    except DiagnosticError as exc:
        return exc.diagnostics
    has_cell, has_task = "cell" in document.data, "task" in document.data
    if has_cell and has_task:
        return [error("a file is either a cell ([cell]) or a task ([task]), not both", document.span(("task",)))]
    if has_task:
        return _check_task(document)
    if not has_cell:
        return [error("neither a cell file nor a task file: add a [cell] or a [task] table",
                      Span(path, 1, 1), "docs/cells.md describes both formats")]
    return read_cell(document)[1]


def _check_task(document: TomlDocument) -> list[Diagnostic]:
    cell_path = taskfile.cell_reference(document)
    cell: Cell | None = None
    diagnostics: list[Diagnostic] = []
    if cell_path is not None:
        cell, problems = _named_cell(cell_path, document.span(("task", "cell")))
        diagnostics.extend(problems)
    diagnostics.extend(taskfile.read_task(document, cell)[1])
    return diagnostics


def _named_cell(cell_path: str, named_at: Span) -> tuple[Cell | None, list[Diagnostic]]:
    """The cell a task file names, or None with its errors. A file that is no cell file at all (unreadable,
    not TOML, no ``[cell]``) is one error where the task names it: none of its lines is shown, since
    ``cell = "/etc/passwd"`` must not print that file."""
    try:
        named = read_toml(cell_path)
    except DiagnosticError as exc:
        first = exc.diagnostics[0]
        where = ""
        if (first.span.line, first.span.col) != (1, 1):
            where = f" (line {first.span.line}, column {first.span.col})"
        return None, [error(f"the task's cell '{cell_path}' is not a readable cell file: {first.message}{where}",
                            named_at)]
    if "cell" not in named.data:
        return None, [error(f"the task's cell '{cell_path}' is not a cell file: it has no [cell] table", named_at)]
    cell, diagnostics = read_cell(named)
    if cell is None or any(d.is_error for d in diagnostics):
        return None, diagnostics + [error(f"the task's cell '{cell_path}' has errors; the task is checked without it",
                                          named_at)]
    return cell, []  # the cell's warnings are for `coldc check` of the cell file


def read_cell(document: TomlDocument) -> tuple[Cell | None, list[Diagnostic]]:
    """The cell in a parsed TOML document and every diagnostic found (the cell is None if unusable)."""
    return _CellReader(document).read()


class _CellReader:
    def __init__(self, document: TomlDocument):
        self.document = document
        self.diagnostics: list[Diagnostic] = []
        self.top = TableReader(document, (), self.diagnostics, "the cell file")
        self.signals: dict[str, Span] = {}
        self.names: dict[str, tuple[str, Span]] = {}
        self.written_locations: list[str] = []  # every [locations.NAME], also those with mistakes
        self.grip_time_spans: dict[str, Span] = {}  # gripper → where its grip_time is written

    def error(self, message: str, span: Span, *notes: str) -> None:
        self.diagnostics.append(error(message, span, *notes))

    def read(self) -> tuple[Cell | None, list[Diagnostic]]:
        top = self.top
        if "task" in top.data and "cell" not in top.data:
            self.error("this is a task file ([task]); a cell file is expected here", top.span("task"))
            return None, self.diagnostics
        top.check_keys(TOP_KEYS)
        header = top.table("cell", "[cell]", required=True)
        name = header.string("name", required=True) if header is not None else None
        handling = read_time(header, "handling", required=True) if header is not None else None
        robot = self.robot(top.table("robot", "[robot]"))
        grippers = self.grippers(top.table("grippers", "[grippers]", required=True))
        locations = self.locations(top.table("locations", "[locations]", required=True))
        start = self.start(header, locations)
        wait_timeout = read_time(header, "wait_timeout") if header is not None else None
        if header is not None and wait_timeout is not None and not wait_timeout > 0:
            self.error("'wait_timeout' must be positive: every wait needs time to succeed", header.span("wait_timeout"))
        self.check_grip_times(grippers, locations, handling)
        part_mass = read_quantity(header, "part_mass", Dimension.MASS, bare_number_ok=True) if header else None
        if header is not None and part_mass is not None and not part_mass[0] > 0:
            self.error("'part_mass' must be positive", header.span("part_mass"))
        self.diagnostics.extend(io_warnings(grippers) + signal_name_warnings(grippers, locations)
                                + approach_warnings(locations))
        travel = self.travel(top.table("travel", "[travel]"), locations)
        facts = self.facts(header, locations)
        schema_table = top.table("schemas", "[schemas]")
        schemas = SchemaReader(self.document, self.diagnostics, facts).read(schema_table)
        if header is not None:
            header.check_keys(CELL_KEYS)
        if any(d.is_error for d in self.diagnostics) or name is None or handling is None:
            return None, self.diagnostics
        cell = Cell(name=name, robot=robot, grippers=grippers, locations=locations, handling=handling,
                    travel=travel, schemas=schemas, facts=tuple(atom for atom, _ in facts), start=start,
                    wait_timeout=Cell.wait_timeout if wait_timeout is None else wait_timeout,
                    part_mass=Cell.part_mass if part_mass is None else part_mass[0],
                    source=self.document.path)
        return cell, self.diagnostics

    # -- names and signals ------------------------------------------------------------------------

    def claim_name(self, name: str, what: str, span: Span) -> None:
        """Grippers and locations share one namespace: schema atoms name them as objects."""
        if not name.strip() or name.startswith("?"):
            self.error(f"{what} name {name!r} is not usable: it must not be blank or start with '?'", span)
        elif name in self.names:
            other, other_span = self.names[name]
            self.error(f"'{name}' is already the name of {other} (line {other_span.line})", span)
        else:
            self.names[name] = (what, span)

    def signal(self, table: TableReader, key: str) -> str | None:
        name = table.string(key)
        if name is None:
            return None
        span = table.span(key)
        if not RAPID_SIGNAL.fullmatch(name):
            self.error(f"signal name {name!r} is not a RAPID identifier (a letter, then letters, digits or '_', "
                       f"at most 32 characters)", span)
        elif name in self.signals:
            self.error(f"signal '{name}' is already used (line {self.signals[name].line})", span)
        else:
            self.signals[name] = span
        return name

    # -- sections ---------------------------------------------------------------------------------

    def robot(self, table: TableReader | None) -> Robot:
        if table is None:
            return Robot()
        table.check_keys(ROBOT_KEYS)
        model = table.string("model")
        base = read_pose(table.table("base", "[robot].base"))
        urdf = table.string("urdf")
        if urdf is not None:
            self.check_urdf(urdf, table)
        return Robot(model=Robot.model if model is None else model, base=base or Robot.base, urdf=urdf)

    def check_urdf(self, urdf: str, table: TableReader) -> None:
        """A missing URDF is a warning (the cell is still planned); one that exists but is no regular
        file of sane size is an error, since the simulation would read it whole."""
        written = Path(self.document.path).parent / urdf
        if not written.exists():
            self.diagnostics.append(warning(f"no file '{urdf}' next to the cell file", table.span("urdf"),
                                            "a relative 'urdf' is read relative to the cell file"))
            return
        try:
            check_source_file(written, SourceKind.URDF)
        except SourceRefused as refused:
            self.error(f"'urdf' names '{urdf}', which is not read: {refused.reason}", table.span("urdf"))

    def grippers(self, table: TableReader | None) -> tuple[Gripper, ...]:
        if table is None:
            return ()
        if not table.data:
            self.error("a cell needs at least one gripper: add a [grippers.NAME] table", table.span())
        if len(table.data) > MAX_GRIPPERS:
            self.error(f"{len(table.data)} grippers; a cell may have at most {MAX_GRIPPERS}", table.span())
            return ()
        grippers = []
        for name in table.data:
            gripper = table.table(name, f"[grippers.{name}]")
            if gripper is None:
                continue
            self.claim_name(name, "a gripper", table.key_span(name))
            gripper.check_keys(GRIPPER_KEYS)
            mass = read_quantity(gripper, "mass", Dimension.MASS, bare_number_ok=True)
            if not gripper.has("mass") or (mass is not None and not mass[0] > 0):
                self.diagnostics.append(warning(
                    f"gripper {name} has no positive 'mass': `coldc rapid` needs it for the gripper's tooldata",
                    gripper.span(), "give the gripper's mass, e.g. mass = \"0.4 kg\""))
            tcp = read_pose(gripper.table("tcp", f"[grippers.{name}].tcp"))
            grip_time = read_time(gripper, "grip_time")
            if grip_time is not None:
                self.grip_time_spans[name] = gripper.span("grip_time")
            grippers.append(Gripper(
                name=name,
                close_signal=self.signal(gripper, "close_signal"),
                open_signal=self.signal(gripper, "open_signal"),
                closed_signal=self.signal(gripper, "closed_signal"),
                opened_signal=self.signal(gripper, "opened_signal"),
                tcp=tcp or Gripper.tcp,
                mass=mass[0] if mass else 0.0,
                cog=read_vector(gripper, "cog", Dimension.LENGTH),
                grip_time=Gripper.grip_time if grip_time is None else grip_time,
                span=gripper.span(),
            ))
        return tuple(grippers)

    def check_grip_times(self, grippers: tuple[Gripper, ...], locations: tuple[Location, ...],
                         handling: float | None) -> None:
        """A grip time is part of the handling time (the planner counts handling as a whole), so it
        should not be longer than the shortest handling time; when it is, the plan is too optimistic."""
        own = {loc.name: handling if loc.handling is None else loc.handling for loc in locations}
        times = {name: seconds for name, seconds in own.items() if seconds is not None}
        if not times:
            return
        where, shortest = min(times.items(), key=lambda item: (item[1], item[0]))
        for gripper in grippers:
            if gripper.grip_time > shortest:
                self.diagnostics.append(warning(
                    f"gripper {gripper.name}'s grip_time ({gripper.grip_time:g} s) is longer than the handling "
                    f"time at {where} ({shortest:g} s), which includes it: planned times will be too short",
                    self.grip_time_spans[gripper.name], "the handling time covers the whole operation, grip included"))

    def locations(self, table: TableReader | None) -> tuple[Location, ...]:
        if table is None:
            return ()
        if len(table.data) > MAX_LOCATIONS:
            self.error(f"{len(table.data)} locations; a cell may have at most {MAX_LOCATIONS}", table.span())
            return ()
        locations = []
        unreadable = False
        self.written_locations = list(table.data)
        for name in table.data:
            location = table.table(name, f"[locations.{name}]")
            if location is None:
                continue
            self.claim_name(name, "a location", table.key_span(name))
            read = self.location(name, location)
            unreadable |= read is None
            if read is not None:
                locations.append(read)
        for kind, label in ((LocationKind.SOURCE, "source (IN)"), (LocationKind.SINK, "sink (OUT)")):
            count = sum(1 for location in locations if location.kind is kind)
            if count > 1 or (count == 0 and not unreadable):
                self.error(f"a cell needs exactly one {label} location (kind = \"{kind.value}\"), found {count}",
                           table.span())
        return tuple(locations)

    def location(self, name: str, table: TableReader) -> Location | None:
        table.check_keys(LOCATION_KEYS)
        kinds = [kind.value for kind in LocationKind]
        kind_name = table.string("kind", required=True)
        kind = None
        if kind_name is not None and kind_name not in kinds:
            self.error(f"unknown location kind '{kind_name}'{suggestion(kind_name, kinds)}; use one of "
                       f"{', '.join(kinds)}", table.span("kind"))
        elif kind_name is not None:
            kind = LocationKind(kind_name)
        for keys, owner, label in ((MACHINE_ONLY_KEYS, LocationKind.MACHINE, "machines"),
                                   (SOURCE_ONLY_KEYS, LocationKind.SOURCE, "the source")):
            misplaced = [key for key in keys if table.has(key)] if kind is not None and kind is not owner else []
            for key in misplaced:
                self.error(f"'{key}' belongs to {label}; {name} is a {kind_name}", table.key_span(key))
        approach = read_quantity(table, "approach", Dimension.LENGTH)
        if approach is not None and approach[0] < 0:
            self.error("'approach' must not be negative", table.span("approach"))
        size = read_vector(table, "size", Dimension.LENGTH)
        if size is not None and min(size) <= 0:
            self.error("every side of 'size' must be positive", table.span("size"))
        location = Location(  # read even without a valid kind, so that every other key is checked too
            name=name,
            kind=kind or LocationKind.BUFFER,
            pose=read_pose(table.table("pose", f"[locations.{name}].pose")),
            approach=approach[0] if approach else Location.approach,
            size=size,
            handling=read_time(table, "handling"),
            process=self.process(table.table("process", f"[locations.{name}].process")),
            start_signal=self.signal(table, "start_signal"),
            done_signal=self.signal(table, "done_signal"),
            ready_signal=self.signal(table, "ready_signal"),
            clear_signal=self.signal(table, "clear_signal"),
            part_signal=self.signal(table, "part_signal"),
            span=table.span(),
        )
        if kind is LocationKind.MACHINE and not location.process:
            self.diagnostics.append(warning(f"machine {name} processes no part type: add a 'process' table",
                                            table.span()))
        return location if kind is not None else None

    def process(self, table: TableReader | None) -> dict[str, float]:
        if table is None:
            return {}
        times = {}
        for part_type in table.data:
            seconds = read_time(table, part_type)
            if seconds is not None:
                times[part_type] = seconds
        return times

    def start(self, header: TableReader | None, locations: tuple[Location, ...]) -> str:
        sources = [location.name for location in locations if location.kind is LocationKind.SOURCE]
        default = sources[0] if sources else Cell.start
        written = header.string("start") if header is not None else None
        if header is None or written is None:
            return default
        names = [location.name for location in locations]
        if written not in names:
            self.error(f"start location '{written}' is not a location{suggestion(written, names)}",
                       header.span("start"))
        return written

    def facts(self, header: TableReader | None, locations: tuple[Location, ...]) -> list[tuple[Atom, Span]]:
        """``[cell].facts``; an argument that is no object of the cell (a gripper, a location or a part
        type with a processing time) is only a warning, since schemas may use objects of their own."""
        if header is None:
            return []
        objects = list(self.names) + sorted({t for location in locations for t in location.process})
        entries = header.array("facts")
        if entries is None:
            return []
        facts = []
        for index, entry in enumerate(entries):
            path = header.path + ("facts", index)
            if not isinstance(entry, str):
                self.error("each fact is a string such as \"may_use(g1, lathe)\"", self.document.span(path))
                continue
            for parsed in parse_atom_text(self.document, self.diagnostics, path, entry):
                span = self.document.text_span(path, parsed.at.start, parsed.at.end)
                for argument, piece in zip(parsed.atom.args, parsed.args_at):
                    where = self.document.text_span(path, piece.start, piece.end)
                    if argument.startswith("?"):
                        self.error(f"a fact names objects, not parameters: '{argument}'", where)
                    elif argument not in objects:
                        self.diagnostics.append(warning(
                            f"'{argument}' is not a gripper, location or part type of this cell"
                            f"{suggestion(argument, objects)}", where,
                            "fine if it names another object the schemas use"))
                facts.append((parsed.atom, span))
        return facts

    def travel(self, table: TableReader | None, locations: tuple[Location, ...]) -> dict[tuple[str, str], float]:
        """τ(a, b) for every ordered pair: the ``times`` table first, then its mirror, then derived."""
        names = [location.name for location in locations]
        given = self.travel_table(table, self.written_locations)
        speed = None
        symmetric = True
        if table is not None:
            table.check_keys(TRAVEL_KEYS)
            speed_values = read_quantity(table, "speed", Dimension.SPEED)
            if speed_values is not None and speed_values[0] <= 0:
                self.error("'speed' must be positive", table.span("speed"))
            elif speed_values is not None:
                speed = speed_values[0]
            symmetric = table.boolean("symmetric") is not False
        poses = {location.name: location.pose for location in locations}
        travel: dict[tuple[str, str], float] = {}
        missing: list[str] = []
        too_slow = False
        for origin in names:
            for destination in names:
                if origin == destination:
                    continue
                pair = (origin, destination)
                if pair in given:
                    travel[pair] = given[pair]
                elif symmetric and (destination, origin) in given:
                    travel[pair] = given[(destination, origin)]
                elif (speed is not None and (start := poses[origin]) is not None
                      and (end := poses[destination]) is not None):
                    travel[pair] = derived_travel_time(start, end, speed)
                    if travel[pair] > MAX_SECONDS and not too_slow and table is not None:
                        self.error(f"the travel time derived from {origin} to {destination} is {travel[pair]:g} s, "
                                   f"more than the {MAX_SECONDS:g} s a time may be: raise 'speed'", table.span("speed"))
                        too_slow = True  # one message for the speed, not one for every pair
                else:
                    missing.append(f"{origin} → {destination}")
        if missing:
            span = table.span() if table is not None else self.top.span()
            shown = ", ".join(missing[:6]) + (f" and {len(missing) - 6} more" if len(missing) > 6 else "")
            self.error(f"no travel time for {shown}", span,
                       "give them in [travel.times], or set [travel].speed and a pose for every location "
                       "to derive them")
        return travel

    def travel_table(self, table: TableReader | None, names: list[str]) -> dict[tuple[str, str], float]:
        """The written travel times; ``names`` are every location written, read correctly or not."""
        times = table.table("times", "[travel.times]") if table is not None else None
        if times is None:
            return {}
        given = {}
        for origin in times.data:
            row = times.table(origin, f"[travel.times.{origin}]")
            if row is None:
                continue
            if origin not in names:
                self.error(f"unknown location '{origin}'{suggestion(origin, names)}", times.key_span(origin))
                continue
            for destination in row.data:
                if destination not in names:
                    self.error(f"unknown location '{destination}'{suggestion(destination, names)}",
                               row.key_span(destination))
                    continue
                if destination == origin:
                    self.error(f"travel from {origin} to itself is always 0 s; remove it", row.key_span(destination))
                    continue
                seconds = read_time(row, destination)
                if seconds is not None:
                    given[(origin, destination)] = seconds
        return given


def derived_travel_time(origin: Pose, destination: Pose, speed: float) -> float:
    """Straight-line distance between two work poses at a nominal TCP speed, rounded to 0.01 s.

    A placeholder for travel derived from the robot's kinematics, which arrives with the verifier.
    """
    return round(math.dist(origin.xyz, destination.xyz) / speed, DERIVED_TRAVEL_DECIMALS) + 0.0
