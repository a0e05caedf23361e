"""Python source from typed values, laid out within the project's line length: the safe literal writer
of both code generators, and the layout they share for the code around the literals (calls, tuples,
imports).

No text a user wrote is ever pasted into generated code: :func:`python_literal` turns only a closed
set of values (str, int, float, bool, None, tuples, dicts, and the enums and frozen dataclasses a
generator allows by name) into Python source, strings through :func:`ascii` — a valid literal for
any string, with quotes, backslashes, newlines and non-ASCII escaped — so the output is plain ASCII.
The layout keeps that so: it breaks lines only between the items of a group (after a comma) and
between the pieces of a long string, each piece again written through :func:`ascii`.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from functools import cache
from types import MappingProxyType
from typing import Any, NamedTuple, cast

LINE_WIDTH = 100
"""The width a group must fit in to stay on one line; what comes before it on its line (``name=``,
``TABLES = ``) may take the line up to :data:`LINE_LIMIT`, never further."""
LINE_LIMIT = 120
"""The project's line length ([tool.ruff] in pyproject.toml), which generated modules keep to too."""
INDENT = "    "
_SPLIT_LENGTH = 20  # a string literal longer than this may have to be split over lines
_WORDS = re.compile(r"\S+\s*|\s+")

Constructors = Mapping[type, str]
"""The classes a literal may name (enums, frozen dataclasses), with the module that defines them."""
_NO_CONSTRUCTORS: Constructors = MappingProxyType({})


class _Document(NamedTuple):
    """A group's one-line source and the parts of each item (text, or nested groups); a value that
    is not a group is just its text. (A named tuple: a module's tables make a million of these.)"""

    flat: str
    opening: str
    items: tuple[tuple[Source, ...], ...]
    closing: str
    packed: bool = False  # items are scalars: a broken group fills each line with as many as fit


class _LongStringLiteral(str):
    """A long string's literal that keeps the string, so that the layout can split it where the line
    would pass :data:`LINE_LIMIT`; elsewhere it is just its text (joined, measured, written)."""

    value: str


Source = str | _Document
"""Python source to lay out: a text (a long string literal may still be split), or a group."""


def python_literal(value: Any, indent: str = "", constructors: Constructors = _NO_CONSTRUCTORS) -> str:
    """Python source that evaluates to ``value``; lines longer than :data:`LINE_WIDTH` are broken.

    A value that fits on its line stays on one line; a longer group puts one item per line, nested
    one level deeper, and decides again for each item. A string that would pass :data:`LINE_LIMIT`
    becomes adjacent literals in parentheses, a line each, cut after spaces where it has them. Every
    value is rendered once (its one-line form is kept for those decisions), so the cost stays linear
    however deep the nesting.

    Raises TypeError for anything outside the closed set of values (plus ``constructors``), and
    ValueError for non-finite floats (which have no literal).
    """
    return layout(literal_source(value, constructors), indent)


def one_line_literal(value: Any) -> str:
    """:func:`python_literal` on one line, however long: for headers that are read back line by line."""
    source = literal_source(value)
    return source if isinstance(source, str) else source.flat


def literal_source(value: Any, constructors: Constructors = _NO_CONSTRUCTORS) -> Source:
    """``value`` as source still to lay out (see :func:`python_literal`), to nest in generated code."""
    scalar = _scalar(value)  # first: most of a module's values are names and numbers
    if scalar is not None:
        return scalar
    kind: type = type(value)
    if kind is float:
        if not math.isfinite(value):
            raise ValueError(f"no Python literal for {value!r}")
        return repr(value)
    if kind is tuple:
        scalars = [_scalar(item) for item in value]
        if value and None not in scalars:  # parser tables: long runs of numbers and names
            texts = cast(list[str], scalars)
            return _Document(f"({', '.join(texts)}{',' if len(texts) == 1 else ''})", "(",
                             tuple([(text,) for text in texts]), ")", packed=True)
        items = tuple([(literal_source(item, constructors) if text is None else text,)
                       for text, item in zip(scalars, value)])
        return group("(", items, ")", single="," if len(items) == 1 else "")
    if kind is dict:
        return group("{", [(literal_source(key, constructors), ": ", literal_source(item, constructors))
                           for key, item in value.items()], "}")
    if kind not in constructors:
        raise TypeError(f"no literal for {kind.__name__}")
    if isinstance(value, enum.Enum):
        return f"{kind.__name__}.{value.name}"
    return group(f"{kind.__name__}(", [(keyword, literal_source(getattr(value, name), constructors))
                                       for name, keyword in _value_fields(kind)], ")")


def _scalar(value: Any) -> str | None:
    """The source of a str, int, bool or None; None for anything else (floats need checking)."""
    kind: type = type(value)
    if kind is str:
        text = ascii(value)
        if len(text) <= _SPLIT_LENGTH:
            return text
        literal = _LongStringLiteral(text)
        literal.value = value
        return literal
    if kind is int or kind is bool or value is None:
        return repr(value)
    return None


@cache
def _value_fields(kind: type) -> tuple[tuple[str, str], ...]:
    """A dataclass's fields that are part of its value (spans and other position-only fields are not),
    each with its keyword (``name=``)."""
    if not dataclasses.is_dataclass(kind):
        raise TypeError(f"no literal for {kind.__name__}")
    return tuple((field.name, f"{field.name}=") for field in dataclasses.fields(kind) if field.compare)


# --- groups of generated code ---------------------------------------------------------------------


def group(opening: str, items: Iterable[tuple[Source, ...]], closing: str, single: str = "") -> Source:
    """A group whose items (each made of parts) are separated by commas: a call, a tuple, a dict.

    ``single`` follows a lone item on one line: ``(x,)`` is a tuple, ``(x)`` would not be. Broken
    over lines, every item ends with a comma, which keeps a tuple of one a tuple.
    """
    items = tuple(items)
    flat = ", ".join([_flat_item(item) for item in items])
    return _Document(opening + flat + single + closing, opening, items, closing)


def _flat_item(parts: tuple[Source, ...]) -> str:
    """An item's one-line source (most items are one part: a module's tables have a million)."""
    if len(parts) == 1:
        part = parts[0]
        return part if isinstance(part, str) else part.flat
    return "".join([part if isinstance(part, str) else part.flat for part in parts])


def packed(opening: str, texts: Sequence[Source], closing: str, single: str = "") -> Source:
    """A group of short items (numbers, names) that, broken, fills each line with as many as fit."""
    flat = ", ".join([text if isinstance(text, str) else text.flat for text in texts])
    return _Document(opening + flat + single + closing, opening, tuple((text,) for text in texts), closing,
                     packed=True)


def import_lines(names: Iterable[tuple[str, str]]) -> list[str]:
    """``from module import name, ...`` for these (module, name) pairs, modules and names sorted, as
    isort writes them: a line per module, or one name per line in parentheses when that is too long."""
    modules: dict[str, set[str]] = {}
    for module, name in names:
        modules.setdefault(module, set()).add(name)
    lines = []
    for module, imported in sorted(modules.items()):
        line = f"from {module} import {', '.join(sorted(imported))}"
        if len(line) > LINE_LIMIT:
            line = f"from {module} import (\n" + "".join(f"{INDENT}{name},\n" for name in sorted(imported)) + ")"
        lines.append(line)
    return lines


def layout(source: Source, indent: str = "", lead: int = 0) -> str:
    """The text of ``source`` starting ``lead`` characters after ``indent`` on its first line."""
    return _layout(source, indent, lead, 0)


def _flat(source: Source) -> str:
    return source if isinstance(source, str) else source.flat


def _layout(source: Source, indent: str, lead: int, trail: int) -> str:
    """``trail``: the characters that follow on the line (a comma, ``: value``). A string, which has no
    better place to break, is split only when it would pass the line limit."""
    if isinstance(source, str):
        if type(source) is _LongStringLiteral and len(indent) + lead + len(source) + trail > LINE_LIMIT:
            pieces = _pieces(source.value, LINE_WIDTH - len(indent) - len(INDENT))
            return "(\n" + "".join(indent + INDENT + piece + "\n" for piece in pieces) + indent + ")"
        return source
    width = len(indent) + len(source.flat)
    if width <= LINE_WIDTH and width + lead + trail <= LINE_LIMIT or not source.items:
        return source.flat
    inner = indent + INDENT
    if source.packed:
        return source.opening + "\n" + _filled(source.items, inner) + indent + source.closing
    return source.opening + "\n" + "".join(_item(item, inner) for item in source.items) + indent + source.closing


def _item(parts: tuple[Source, ...], inner: str) -> str:
    """One item of a broken group on its own line(s), with its comma."""
    text = inner
    for position, part in enumerate(parts):
        if type(part) is str:
            text += part
        else:
            column = len(text) - text.rfind("\n") - 1
            trail = sum(len(_flat(rest)) for rest in parts[position + 1:]) + 1
            text += _layout(part, inner, column - len(inner), trail)
    return text + ",\n"


def _filled(items: tuple[tuple[Source, ...], ...], inner: str) -> str:
    """The items each followed by a comma, as many to a line as fit in LINE_WIDTH; a long string that
    fits on no line has lines of its own."""
    lines, line = [], ""
    for (source,) in items:
        text = _flat(source)
        if line and len(inner) + len(line) + len(text) + 2 > LINE_WIDTH:
            lines.append(inner + line + "\n")
            line = ""
        if not line and type(source) is not str and len(inner) + len(text) + 1 > LINE_LIMIT:
            lines.append(inner + _layout(source, inner, 0, 1) + ",\n")
            continue
        line += (" " if line else "") + text + ","
    if line:
        lines.append(inner + line + "\n")
    return "".join(lines)


def _pieces(value: str, width: int) -> list[str]:
    """``value`` cut into string literals of at most ``width`` characters (at least 20), after a space
    where there is one; together they spell ``value`` exactly."""
    width = max(width, 20)
    pieces: list[str] = []
    current = ""
    for chunk in _WORDS.findall(value):
        if len(ascii(current + chunk)) <= width:
            current += chunk
            continue
        if current:
            pieces.append(current)
        current = chunk
        while len(ascii(current)) > width:
            cut = 1
            while len(ascii(current[:cut + 1])) <= width:
                cut += 1
            pieces.append(current[:cut])
            current = current[cut:]
    if current:
        pieces.append(current)
    return [ascii(piece) for piece in pieces]
