"""Dialog updates as JSON, for programs: what ``coldc repl --script FILE --json`` prints (docs/runtime.md §6).

The text form of an update (:func:`coldrt.dialog.session_file.render`) is for people; tests and outside
tools judge a session's outcome from this one instead, without parsing text: the status, what was not
understood, the notes, the question, the frame, and for an accepted instruction the task in the task
file's terms (docs/cells.md) or the pick-and-place command with its objects' scene names.
"""

from __future__ import annotations

import json
from collections.abc import Iterable

from coldrt.cell.cell import Cell
from coldrt.cell.task import Task
from coldrt.cold.meaning import Record, Relation, RouteStage, Selection, Symbol, Target, Value
from coldrt.dialog.dialog import DialogSession, DialogUpdate
from coldrt.dialog.frame_paths import Path
from coldrt.dialog.session_file import SessionStep, exchanges
from coldrt.spatial.references import Outcome

JsonValue = None | bool | int | float | str | list["JsonValue"] | dict[str, "JsonValue"]


def outcome_json(update: DialogUpdate, cell: Cell | None = None) -> dict[str, JsonValue]:
    """One update as a JSON object. ``task`` (with ``cell``, named after it) or ``command`` is there
    only for an accepted instruction; ``frame`` is COLD's value as JSON (:func:`value_json`)."""
    question = update.question
    found: dict[str, JsonValue] = {
        "status": update.status.value,
        "accepted": update.accepted,
        "message": update.message,
        "ignored": list(update.ignored),
        "notes": list(update.notes),
        "says": list(update.feedback),
        "question": None if question is None else {
            "turn": question.turn, "text": question.text, "expect": question.expect,
            "path": list(question.path), "options": list(question.options)},
        "frame": value_json(update.frame),
        "references": [{"path": list(r.path), "outcome": r.outcome.value, "objects": list(r.objects)}
                       for r in update.references],
    }
    if update.accepted and update.task is not None:
        found["task"] = task_json(update.task, cell)
    elif update.accepted and isinstance(update.frame, Record) and "act" in update.frame:
        found["command"] = command_json(update)
    return found


def task_json(task: Task, cell: Cell | None = None) -> dict[str, JsonValue]:
    """A task as a task file writes it: each type's count and route (a stage is its alternatives), the
    order between the types (``free``, ``finished`` or ``entered``) and their groups."""
    found: dict[str, JsonValue] = {
        "types": [{"type": t.name, "count": t.count, "route": [list(stage.machines) for stage in t.route]}
                  for t in task.types],
        "order": task.transition.value if task.groups else "free",
        "groups": [list(group) for group in task.groups],
    }
    return {"cell": cell.name, **found} if cell is not None else found


def command_json(update: DialogUpdate) -> dict[str, JsonValue]:
    """A pick-and-place command: its act, the object by its scene name and the destination (None
    when the command has none), as the dialog resolved them."""
    frame = update.frame
    assert isinstance(frame, Record)
    resolved = {r.path: r.objects[0] for r in update.references if r.outcome is Outcome.RESOLVED}
    where = frame.get("where")
    destination: JsonValue = None
    if isinstance(where, Record) and "ref" in where:
        destination = {"relation": value_json(where.get("relation")),
                       "name": _name(where["ref"], ("where", "ref"), resolved)}
    act = frame.get("act")
    return {"act": act.name if isinstance(act, Symbol) else value_json(act),
            "object": _name(frame.get("what"), ("what",), resolved), "destination": destination}


def _name(value: Value, path: Path, resolved: dict[Path, str]) -> str | None:
    """The scene object a reference resolved to, or the target pointed at (a location)."""
    if path in resolved:
        return resolved[path]
    return value.name if isinstance(value, Target) else None


def value_json(value: Value) -> JsonValue:
    """A COLD value as JSON: records as objects, lists as arrays, and the values JSON has no type for
    as one-key objects: ``{"symbol": "red"}``, ``{"target": {"kind": ..., "name": ...}}``,
    ``{"select": {...}}``, ``{"relation": ..., "ref": ...}``, ``{"stage": [...]}``."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, Symbol):
        return {"symbol": value.name}
    if isinstance(value, Target):
        return {"target": {"kind": value.kind, "name": value.name}}
    if isinstance(value, tuple):
        return [value_json(item) for item in value]
    if isinstance(value, Record):
        return {key: value_json(item) for key, item in value.entries}
    if isinstance(value, Selection):
        said = {name: getattr(value, name) for name in ("kind", "name", "color", "shape", "size", "where", "which")}
        return {"select": {name: value_json(item) for name, item in said.items() if item is not None}}
    if isinstance(value, Relation):
        relation: dict[str, JsonValue] = {"relation": value.relation.value, "ref": value_json(value.ref)}
        return relation if value.frame is None else {**relation, "frame": value_json(value.frame)}
    if isinstance(value, RouteStage):
        return {"stage": [value_json(machine) for machine in value.machines]}
    return str(value)


def json_lines(session: DialogSession, steps: Iterable[SessionStep], cell: Cell | None = None) -> str:
    """Every step as one JSON line: the step as written, then its update (:func:`outcome_json`)."""
    return "".join(json_line(step, update, cell) + "\n" for step, update in exchanges(session, steps))


def json_line(step: SessionStep, update: DialogUpdate, cell: Cell | None = None) -> str:
    """One step and its update as one line of JSON."""
    return json.dumps({"step": step.text, **outcome_json(update, cell)}, ensure_ascii=False)
