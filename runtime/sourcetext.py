"""Where every key of a TOML or JSON source file was written, so that diagnostics can say ``file:line:col``.

tomllib and json parse correctly but forget where things were. Cell, task and scene files (TOML) and
benchmark instances (JSON) must report mistakes where the user wrote them, so this one module maps a
key path — the tuple of table keys and array indexes that leads to a value, e.g.
``("locations", "lathe", "process", "A")`` or ``("route", 1, 0)`` — to its place in the text. The
runtime reads scenes and instances without the compiler, so the reader lives here and the compiler's
cell and task files use it too.

* :func:`parse_toml` re-scans (already valid) TOML once and records the span of every key and value
  and the place of every character of every string value (a schema's precondition list is a string
  whose mistakes are reported inside it).
* :func:`locate_json` finds the offset of the value at a key path in JSON text.
* :func:`refuse_absurd_text` and :func:`unusable_numbers` enforce :mod:`coldrt.limits` on both: nesting
  and digits before the parser recurses or converts, NaN, infinities and TOML's integer range after.
* :class:`LineIndex` turns offsets into 1-based lines and columns for both.
"""

from __future__ import annotations

import bisect
import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from coldrt.diagnostics import DiagnosticError, Span, error
from coldrt.limits import MAX_NESTING, MAX_NUMBER_DIGITS, TOML_INTEGER_RANGE

KeyPath = tuple[str | int, ...]


@dataclass(frozen=True)
class LineIndex:
    """The offset of each line's first character, to turn offsets into 1-based (line, column)."""

    starts: tuple[int, ...]

    @classmethod
    def of(cls, text: str | bytes) -> LineIndex:
        """The lines of ``text``; offsets into bytes count bytes, into a string characters."""
        if isinstance(text, bytes):
            return cls((0, *(m.end() for m in re.finditer(b"\n", text))))
        return cls((0, *(m.end() for m in re.finditer("\n", text))))

    def position(self, offset: int) -> tuple[int, int]:
        index = bisect.bisect_right(self.starts, offset) - 1
        return index + 1, offset - self.starts[index] + 1

    def span(self, path: str, start: int, end: int | None = None) -> Span:
        """The characters ``start:end`` of the file at ``path`` (only where they start without ``end``)."""
        line, col = self.position(start)
        if end is None:
            return Span(path, line, col)
        end_line, end_col = self.position(end)
        return Span(path, line, col, end_line, end_col)


def _end_of_text(text: str) -> int:
    """Where a syntax error "at the end" is shown: after the last character, before a final line break."""
    for ending in ("\r\n", "\n"):
        if text.endswith(ending):
            return len(text) - len(ending)
    return len(text)


def value_at(data: Any, path: KeyPath) -> Any:
    """The value at ``path`` in parsed data, or None when there is none."""
    for key in path:
        try:
            data = data[key]
        except (KeyError, IndexError, TypeError):
            return None
    return data


# -- limits -------------------------------------------------------------------------------------------

_STRINGS_AND_COMMENTS = (
    r'"""(?:[^\\]|\\.)*?"""',  # a multi-line basic string
    r"'''.*?'''",  # a multi-line literal string
    r'"(?:[^"\\\n]|\\.)*"',  # a basic string (and JSON's strings)
    r"'[^'\n]*'",  # a literal string
    r"#[^\n]*",  # a comment
)
_BRACKETS_AND_WORDS = (r"[\[\]{}]", r"[\w.+:-]+")
_TOML_TOKENS = re.compile("|".join(_STRINGS_AND_COMMENTS + _BRACKETS_AND_WORDS), re.DOTALL)
_JSON_TOKENS = re.compile("|".join((r'"(?:[^"\\]|\\.)*"',) + _BRACKETS_AND_WORDS), re.DOTALL)
_DIGIT = re.compile(r"[0-9]")


def refuse_absurd_text(text: str, path: str, syntax: str) -> None:
    """Raise DiagnosticError at the first bracket nested deeper than :data:`~coldrt.limits.MAX_NESTING`
    or number longer than :data:`~coldrt.limits.MAX_NUMBER_DIGITS` digits in TOML or JSON ``text``.

    It runs before the parser, which would recurse once a level and convert any number of digits; it
    skips strings and comments, so text inside them is never taken for brackets or numbers.
    """
    tokens = _TOML_TOKENS if syntax == "toml" else _JSON_TOKENS
    depth = 0
    for match in tokens.finditer(text):
        token = match.group()
        if token in ("[", "{"):
            depth += 1
            problem = f"nested more than {MAX_NESTING} levels deep" if depth > MAX_NESTING else None
        elif token in ("]", "}"):
            depth = max(depth - 1, 0)
            problem = None
        elif token[0] in "\"'#":
            problem = None
        else:
            digits = len(_DIGIT.findall(token))
            problem = f"a number of {digits} digits; at most {MAX_NUMBER_DIGITS} are read" \
                if digits > MAX_NUMBER_DIGITS else None
        if problem is not None:
            where = LineIndex.of(text).span(path, match.start())
            raise DiagnosticError([error(problem, where)])


def unusable_numbers(data: Any, integer_range: tuple[int, int] | None) -> list[tuple[KeyPath, str]]:
    """``(key path, why)`` for every NaN or infinite number in parsed ``data`` and, with ``integer_range``,
    every integer outside it; walked without recursion, in the order the values were written."""
    found: list[tuple[KeyPath, str]] = []
    pending: list[tuple[KeyPath, Any]] = [((), data)]
    while pending:
        key_path, value = pending.pop()
        if isinstance(value, dict):
            pending.extend((key_path + (key,), item) for key, item in reversed(value.items()))
        elif isinstance(value, list):
            pending.extend((key_path + (index,), item) for index, item in reversed(list(enumerate(value))))
        elif isinstance(value, float) and not math.isfinite(value):
            found.append((key_path, f"a number must be finite, not {value}"))
        elif (isinstance(value, int) and not isinstance(value, bool) and integer_range is not None
              and not integer_range[0] <= value <= integer_range[1]):
            found.append((key_path, "an integer must fit in 64 bits (TOML's integers), within ±9.2e18"))
    return found


# -- TOML ---------------------------------------------------------------------------------------------


class TomlSyntaxError(ValueError):
    """Text that tomllib rejects: its reason (tomllib's words, without the position) and where."""

    def __init__(self, reason: str, span: Span):
        super().__init__(f"{span}: {reason}")
        self.reason = reason
        self.span = span


@dataclass(frozen=True)
class TomlDocument:
    """A parsed TOML file: its values (``data``) and where each key and value was written."""

    path: str
    text: str
    data: Mapping[str, Any]
    key_spans: Mapping[KeyPath, Span]
    value_spans: Mapping[KeyPath, Span]
    string_offsets: Mapping[KeyPath, tuple[int, ...]] = field(repr=False)
    line_starts: tuple[int, ...] = field(repr=False, default=(0,))  # offset of each line's first character

    def span(self, path: KeyPath) -> Span:
        """The value at ``path``, else its key, else the nearest enclosing thing that was written."""
        for prefix_length in range(len(path), -1, -1):
            prefix = path[:prefix_length]
            if prefix in self.value_spans:
                return self.value_spans[prefix]
            if prefix in self.key_spans:
                return self.key_spans[prefix]
        return Span(self.path, 1, 1)

    def key_span(self, path: KeyPath) -> Span:
        return self.key_spans.get(path) or self.span(path)

    def written_at(self, path: KeyPath) -> Span:
        """A table where its header starts, anything else where its key is (else what encloses it)."""
        if isinstance(value_at(self.data, path), dict) and path in self.value_spans:
            header = self.value_spans[path]
            if self.text[self._offset(header) : self._offset(header) + 1] == "[":
                return header
        return self.key_span(path)

    def text_span(self, path: KeyPath, start: int, end: int) -> Span:
        """The characters ``start:end`` of the string value at ``path`` (the whole value if unknown)."""
        offsets = self.string_offsets.get(path)
        if offsets is None:
            return self.span(path)
        last = len(offsets) - 1  # offsets[-1] is the closing quote
        first = offsets[min(max(start, 0), last)]
        stop = offsets[min(max(end - 1, 0), last)] + 1 if end > start else first + 1
        return self._lines().span(self.path, first, stop)

    def _lines(self) -> LineIndex:
        return LineIndex(self.line_starts)

    def _offset(self, span: Span) -> int:
        return self.line_starts[span.line - 1] + span.col - 1


_TOMLLIB_POSITION = re.compile(r"\s*\((?:at line (\d+), column (\d+)|at end of document)\)$")


def parse_toml(text: str, path: str) -> TomlDocument:
    """Parse TOML text; text tomllib rejects raises :class:`TomlSyntaxError` at tomllib's position, and
    text past :mod:`coldrt.limits` (nesting, digits, NaN, infinities, 64-bit integers) DiagnosticError."""
    refuse_absurd_text(text, path, "toml")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(str(exc), text, path) from None
    locator = _Locator(text)
    locator.scan()
    offsets = {
        key_path: positions
        for key_path, (decoded, positions) in locator.strings.items()
        if value_at(data, key_path) == decoded  # keep only what provably matches tomllib's reading
    }
    lines = locator.lines
    keys = {key_path: lines.span(path, start, end) for key_path, (start, end) in locator.keys.items()}
    values = {key_path: lines.span(path, start, end) for key_path, (start, end) in locator.values.items()}
    document = TomlDocument(path, text, data, keys, values, offsets, lines.starts)
    unusable = unusable_numbers(data, TOML_INTEGER_RANGE)
    if unusable:
        raise DiagnosticError([error(why, document.span(key_path)) for key_path, why in unusable])
    return document


def _syntax_error(message: str, text: str, path: str) -> TomlSyntaxError:
    match = _TOMLLIB_POSITION.search(message)
    reason = message[: match.start()] if match else message
    if match and match.group(1):
        span = Span(path, int(match.group(1)), int(match.group(2)))
    else:
        span = LineIndex.of(text).span(path, _end_of_text(text))
    return TomlSyntaxError(reason, span)


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_DATE_TIME = re.compile(r"\d{4}-\d{2}-\d{2}[Tt ]\d{2}:\d{2}(?::\d{2}(?:\.\d+)?)?(?:[Zz]|[+-]\d{2}:\d{2})?")
_BARE_VALUE = re.compile(r"[^\s,\]\}#]+")
_ESCAPES = {"b": "\b", "t": "\t", "n": "\n", "f": "\f", "r": "\r", '"': '"', "\\": "\\"}


def _matched_end(match: re.Match[str] | None) -> int:
    """The end of a match the locator relies on: tomllib has accepted the text, so it is there."""
    assert match is not None, "the locator scans text tomllib has accepted"
    return match.end()


class _Locator:
    """Walks valid TOML text and records the offsets of every key, value and string character.

    It relies on tomllib having accepted the text, so it never has to recover from bad syntax.
    """

    def __init__(self, text: str):
        self.text = text
        self.i = 0
        self.lines = LineIndex.of(text)
        self.keys: dict[KeyPath, tuple[int, int]] = {}
        self.values: dict[KeyPath, tuple[int, int]] = {}
        self.strings: dict[KeyPath, tuple[str, tuple[int, ...]]] = {}
        self.array_tables: dict[KeyPath, int] = {}

    def scan(self) -> None:
        table: KeyPath = ()
        while True:
            self._skip_blank(newlines=True)
            if self.i >= len(self.text):
                return
            if self.text[self.i] == "[":
                table = self._header()
            else:
                self._key_value(table)

    def _header(self) -> KeyPath:
        start = self.i
        array = self.text.startswith("[[", self.i)
        self.i += 2 if array else 1
        parts = self._key()
        self.i += 2 if array else 1
        resolved: KeyPath = ()
        for position, (name, key_start, key_end) in enumerate(parts):
            resolved += (name,)
            self.keys.setdefault(resolved, (key_start, key_end))
            is_last = position == len(parts) - 1
            if is_last and array:
                index = self.array_tables.get(resolved, 0)
                self.array_tables[resolved] = index + 1
                self.values.setdefault(resolved, (start, self.i))
                resolved += (index,)
                self.keys[resolved] = (key_start, key_end)
            elif resolved in self.array_tables:
                resolved += (self.array_tables[resolved] - 1,)
        self.values[resolved] = (start, self.i)
        return resolved

    def _key_value(self, base: KeyPath) -> None:
        full = base
        for name, start, end in self._key():
            full += (name,)
            self.keys.setdefault(full, (start, end))
        self._skip_blank()
        self.i += 1  # '='
        self._skip_blank()
        self._value(full)

    def _key(self) -> list[tuple[str, int, int]]:
        parts = []
        while True:
            self._skip_blank()
            start = self.i
            char = self.text[self.i]
            if char in "\"'":
                name, _ = self._string()
            else:
                match = _BARE_KEY.match(self.text, self.i)
                self.i = _matched_end(match)
                name = self.text[start : self.i]
            parts.append((name, start, self.i))
            self._skip_blank()
            if self.i < len(self.text) and self.text[self.i] == ".":
                self.i += 1
                continue
            return parts

    def _value(self, path: KeyPath) -> None:
        start = self.i
        char = self.text[self.i]
        if char in "\"'":
            self.strings[path] = self._string()
        elif char == "[":
            self._array(path)
        elif char == "{":
            self._inline_table(path)
        else:
            self.i = _matched_end(_DATE_TIME.match(self.text, self.i) or _BARE_VALUE.match(self.text, self.i))
        self.values[path] = (start, self.i)

    def _array(self, path: KeyPath) -> None:
        self.i += 1
        index = 0
        while True:
            self._skip_blank(newlines=True)
            if self.text[self.i] == "]":
                self.i += 1
                return
            self._value(path + (index,))
            index += 1
            self._skip_blank(newlines=True)
            if self.text[self.i] == ",":
                self.i += 1

    def _inline_table(self, path: KeyPath) -> None:
        self.i += 1
        while True:
            self._skip_blank(newlines=True)
            if self.text[self.i] == "}":
                self.i += 1
                return
            self._key_value(path)
            self._skip_blank(newlines=True)
            if self.text[self.i] == ",":
                self.i += 1

    def _skip_blank(self, newlines: bool = False) -> None:
        text = self.text
        while self.i < len(text):
            char = text[self.i]
            if char in " \t" or (newlines and char in "\r\n"):
                self.i += 1
            elif char == "#" and newlines:
                end = text.find("\n", self.i)
                self.i = len(text) if end < 0 else end
            else:
                return

    def _string(self) -> tuple[str, tuple[int, ...]]:
        """Decode the string at the cursor; return it with the source offset of each character.

        The last offset is the closing delimiter's, so an empty string still has a place.
        """
        text = self.text
        quote = text[self.i]
        multiline = text.startswith(quote * 3, self.i)
        self.i += 3 if multiline else 1
        if multiline and text.startswith("\r\n", self.i):
            self.i += 2
        elif multiline and text.startswith("\n", self.i):
            self.i += 1
        chars: list[str] = []
        offsets: list[int] = []
        while True:
            if multiline and text.startswith(quote * 3, self.i):
                run = 3
                while run < 5 and self.i + run < len(text) and text[self.i + run] == quote:
                    run += 1
                for extra in range(run - 3):
                    chars.append(quote)
                    offsets.append(self.i + extra)
                offsets.append(self.i + run - 3)
                self.i += run
                return "".join(chars), tuple(offsets)
            char = text[self.i]
            if not multiline and char == quote:
                offsets.append(self.i)
                self.i += 1
                return "".join(chars), tuple(offsets)
            if quote == '"' and char == "\\":
                self._escape(chars, offsets, multiline)
            elif char == "\r" and text.startswith("\r\n", self.i):
                chars.append("\n")
                offsets.append(self.i)
                self.i += 2
            else:
                chars.append(char)
                offsets.append(self.i)
                self.i += 1

    def _escape(self, chars: list[str], offsets: list[int], multiline: bool) -> None:
        text = self.text
        start = self.i
        kind = text[self.i + 1]
        if kind in _ESCAPES:
            chars.append(_ESCAPES[kind])
            self.i += 2
        elif kind in "uU":
            width = 4 if kind == "u" else 8
            chars.append(chr(int(text[self.i + 2 : self.i + 2 + width], 16)))
            self.i += 2 + width
        else:  # a line-ending backslash in a multi-line string: drop the newline and the blanks after it
            assert multiline
            self.i += 1
            while self.i < len(text) and text[self.i] in " \t\r\n":
                self.i += 1
            return
        offsets.append(start)


# -- JSON ---------------------------------------------------------------------------------------------

_WHITESPACE = re.compile(r"[ \t\n\r]*")
_DECODER = json.JSONDecoder()


def locate_json(text: str, path: KeyPath) -> int:
    """The offset in ``text`` of the value at ``path``, or of the innermost object or list on the
    way that exists (so a missing key points at the object that should hold it)."""
    position = _skip(text, 0)
    for key in path:
        opener = text[position : position + 1]
        if opener == "{" and isinstance(key, str):
            found = _member(text, position, key)
        elif opener == "[" and isinstance(key, int):
            found = _element(text, position, key)
        else:
            found = None
        if found is None:
            break
        position = found
    return position


def _skip(text: str, position: int) -> int:
    return _matched_end(_WHITESPACE.match(text, position))


def _member(text: str, position: int, wanted: str) -> int | None:
    position = _skip(text, position + 1)
    while text[position : position + 1] == '"':
        key, position = _DECODER.raw_decode(text, position)
        position = _skip(text, _skip(text, position) + 1)  # past ':'
        if key == wanted:
            return position
        _, position = _DECODER.raw_decode(text, position)
        position = _skip(text, position)
        if text[position : position + 1] != ",":
            return None
        position = _skip(text, position + 1)
    return None


def _element(text: str, position: int, wanted: int) -> int | None:
    position = _skip(text, position + 1)
    for index in range(wanted + 1):
        if text[position : position + 1] in ("]", ""):
            return None
        if index == wanted:
            return position
        _, position = _DECODER.raw_decode(text, position)
        position = _skip(text, position)
        if text[position : position + 1] != ",":
            return None
        position = _skip(text, position + 1)
    return None
