"""Typed access to the tables of cell and task files, reporting every mistake at ``file:line:col``.

The positions come from :mod:`coldrt.sourcetext` (the runtime's scene and instance readers share
it). :func:`read_toml` reads a file with the cell files' wording for what cannot be read, and
:class:`TableReader` is the typed access both loaders share: it fetches values of an expected type,
reports wrong types, missing values and unknown keys (with a "did you mean") as diagnostics, and
never raises for a user's mistake.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

from coldrt.diagnostics import Diagnostic, DiagnosticError, Span, error
from coldrt.limits import SourceKind, SourceRefused, read_source_bytes
from coldrt.sourcetext import KeyPath, LineIndex, TomlDocument, TomlSyntaxError, parse_toml, value_at


def read_toml(path: str) -> TomlDocument:
    """Read and parse a TOML file; a file that is unreadable, not a regular file, larger than
    :mod:`coldrt.limits` allows or not valid TOML raises DiagnosticError."""
    try:
        raw = read_source_bytes(path, SourceKind.TOML)
    except SourceRefused as refused:
        raise DiagnosticError([error(f"cannot read the file: {refused.reason}", Span(path, 1, 1))]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        where = LineIndex.of(raw).span(path, exc.start)
        raise DiagnosticError([error("the file is not valid UTF-8", where)]) from None
    try:
        return parse_toml(text, path)
    except TomlSyntaxError as exc:
        message = f"TOML syntax error: {exc.reason[:1].lower()}{exc.reason[1:]}"
        raise DiagnosticError([error(message, exc.span)]) from None


_TYPE_NAMES: dict[type, str] = {str: "a string", list: "an array", dict: "a table"}


def describe_type(value: Any) -> str:
    """How a user would call the TOML type of ``value`` in a message."""
    if isinstance(value, bool):
        return "true or false"
    if isinstance(value, (int, float)):
        return "a number"
    return _TYPE_NAMES.get(type(value), "a date or time")


def suggestion(word: str, candidates: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest candidate, or nothing when none is close."""
    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


class TableReader:
    """Typed access to one table of a :class:`TomlDocument` that records mistakes as diagnostics.

    Each getter returns ``None`` (and records an error) when a value is missing or of the wrong
    type, so a loader can carry on and report every problem in one run.
    """

    def __init__(self, document: TomlDocument, path: KeyPath, diagnostics: list[Diagnostic], label: str):
        self.document = document
        self.path = path
        self.diagnostics = diagnostics
        self.label = label  # how messages name this table, e.g. "[locations.lathe]"
        value = value_at(document.data, path)
        self.data: Mapping[str, Any] = value if isinstance(value, dict) else {}

    def error(self, message: str, span: Span, *notes: str) -> None:
        self.diagnostics.append(error(message, span, *notes))

    def span(self, key: str | int | None = None) -> Span:
        return self.document.span(self.path if key is None else self.path + (key,))

    def key_span(self, key: str) -> Span:
        return self.document.key_span(self.path + (key,))

    def has(self, key: str) -> bool:
        return key in self.data

    def check_keys(self, allowed: Iterable[str]) -> None:
        """Report every key that is not ``allowed``, suggesting the closest allowed one."""
        allowed = list(allowed)
        for key in self.data:
            if key not in allowed:
                listing = ", ".join(allowed)
                self.error(
                    f"unknown key '{key}' in {self.label}{suggestion(key, allowed)}",
                    self.key_span(key),
                    f"allowed here: {listing}",
                )

    def _get(self, key: str, accepts: tuple[type, ...], wanted: str, required: bool) -> Any:
        if key not in self.data:
            if required:
                self.error(f"{self.label} needs '{key}' ({wanted})", self.span())
            return None
        value = self.data[key]
        if isinstance(value, bool) and bool not in accepts:
            value_ok = False
        else:
            value_ok = isinstance(value, accepts)
        if not value_ok:
            self.error(f"'{key}' in {self.label} must be {wanted}, not {describe_type(value)}", self.span(key))
            return None
        return value

    def string(self, key: str, required: bool = False) -> str | None:
        return self._get(key, (str,), "a string", required)

    def boolean(self, key: str, required: bool = False) -> bool | None:
        return self._get(key, (bool,), "true or false", required)

    def integer(self, key: str, required: bool = False) -> int | None:
        return self._get(key, (int,), "an integer", required)

    def array(self, key: str, required: bool = False) -> list | None:
        return self._get(key, (list,), "an array", required)

    def value(self, key: str, accepts: tuple[type, ...], wanted: str, required: bool = False) -> Any:
        """A value that may take several TOML types (e.g. a number or a string with a unit)."""
        return self._get(key, accepts, wanted, required)

    def table(self, key: str, label: str, required: bool = False) -> TableReader | None:
        if self._get(key, (dict,), "a table", required) is None:
            return None
        return TableReader(self.document, self.path + (key,), self.diagnostics, label)
