"""Scene files: a scene written in TOML (docs/spatial.md), read with every mistake reported at file:line:col."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from coldrt.diagnostics import DiagnosticError, Span, error
from coldrt.limits import MAX_METRES, SourceKind, SourceRefused, read_source_text
from coldrt.sourcetext import TomlDocument, TomlSyntaxError, parse_toml
from coldrt.spatial.scene import DEFAULT_ROBOT, DEFAULT_VIEWER, ObjectScene, Observer, SceneObject
from coldrt.spatial.vectors import Vector

KeyPath = tuple[str, ...]  # table keys leading to a value in a scene file

_SCENE_KEYS = ("scene", "viewer", "robot", "objects")
_OBSERVER_KEYS = ("position", "direction")
_OBJECT_KEYS = ("position", "kind", "color", "shape", "size")


def load_scene(path: str | Path) -> ObjectScene:
    """Read a scene file (docs/spatial.md); every mistake is a DiagnosticError at file:line:col."""
    try:
        text = read_source_text(path, SourceKind.TOML)
    except SourceRefused as refused:
        raise DiagnosticError([error(f"cannot read {str(path)!r}: {refused.reason}", Span(str(path), 1, 1))]) from None
    return scene_from_toml(text, str(path))


def scene_from_toml(text: str, path: str = "<scene>") -> ObjectScene:
    """A scene from the text of a scene file; ``path`` names it in diagnostics."""
    try:
        document = parse_toml(text, path)
    except TomlSyntaxError as problem:
        raise DiagnosticError([error(f"not valid TOML: {problem.reason}", problem.span)]) from None
    return _SceneReader(document).read()


@dataclass
class _SceneReader:
    """Typed access to a parsed scene file; each diagnostic points where its key (or, for a table, its
    header) was written."""

    document: TomlDocument
    diagnostics: list = field(default_factory=list)

    def read(self) -> ObjectScene:
        data = dict(self.document.data)
        self.check_keys(data, (), _SCENE_KEYS)
        header = self.table(data, ("scene",))
        self.check_keys(header, ("scene",), ("name",))
        name = self.word(header, ("scene", "name")) or Path(self.document.path).stem
        viewer = self.observer(data, "viewer", DEFAULT_VIEWER)
        robot = self.observer(data, "robot", DEFAULT_ROBOT)
        objects = []
        for object_name, entry in self.table(data, ("objects",)).items():
            where = ("objects", object_name)
            if not isinstance(entry, dict):
                self.fail(f"objects.{object_name} must be a table of attributes", where)
                continue
            self.check_keys(entry, where, _OBJECT_KEYS)
            position = self.vector(entry, where + ("position",), required=True)
            attributes = {key: self.word(entry, where + (key,)) for key in _OBJECT_KEYS[1:]}
            if position is not None:
                objects.append(SceneObject.at(object_name, position, **attributes))
        if self.diagnostics:
            raise DiagnosticError(self.diagnostics)
        return ObjectScene(tuple(objects), viewer, robot, name)

    def observer(self, data: dict, key: str, default: Observer) -> Observer:
        table = self.table(data, (key,))
        self.check_keys(table, (key,), _OBSERVER_KEYS)
        position = self.vector(table, (key, "position")) or default.position
        direction = self.vector(table, (key, "direction")) or default.direction
        if math.hypot(direction[0], direction[1]) < 1e-9:
            self.fail(f"{key}.direction needs a horizontal part: a vertical or zero direction has no left "
                      "or front", (key, "direction"))
            return default
        return Observer(position, direction)

    def table(self, data: dict, path: KeyPath) -> dict:
        value = data.get(path[-1], {})
        if not isinstance(value, dict):
            self.fail(f"{'.'.join(path)} must be a table", path)
            return {}
        return value

    def word(self, table: dict, path: KeyPath) -> str | None:
        value = table.get(path[-1])
        if value is not None and (not isinstance(value, str) or not value.strip()):
            self.fail(f"{'.'.join(path)} must be a non-empty text", path)
            return None
        return value

    def vector(self, table: dict, path: KeyPath, required: bool = False) -> Vector | None:
        value = table.get(path[-1])
        if value is None:
            if required:
                self.fail(f"{'.'.join(path[:-1])} needs a {path[-1]} = [x, y, z] (metres)", path[:-1])
            return None
        if (not isinstance(value, list) or len(value) != 3
                or not all(isinstance(c, (int, float)) and not isinstance(c, bool) and abs(c) <= MAX_METRES
                           for c in value)):
            self.fail(f"{'.'.join(path)} must be three numbers [x, y, z] (metres, at most {MAX_METRES:g} "
                      "either way)", path)
            return None
        return (float(value[0]), float(value[1]), float(value[2]))

    def check_keys(self, table: dict, path: KeyPath, allowed: tuple[str, ...]) -> None:
        for key in table:
            if key not in allowed:
                where = ".".join(path) or "the scene file"
                self.fail(f"unknown key {key!r} in {where} (known: {', '.join(allowed)})", path + (key,))

    def fail(self, message: str, path: KeyPath) -> None:
        where = self.document.written_at(path)
        self.diagnostics.append(error(message, Span(where.path, where.line, where.col)))
