"""Positions in user-written files and the messages that point at them.

Every stage that reads text a user wrote (COLD grammars, cell files, RAPID programs) reports problems
as :class:`Diagnostic` values with a :class:`Span`, so the command line and editors can show
``path:line:col: severity: message`` followed by the offending line and a caret. Lines and columns are
1-based, as editors count them.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import NamedTuple


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"


class Span(NamedTuple):
    """A region of a source file; ``end_line``/``end_col`` are inclusive-exclusive like slices.

    A named tuple rather than a frozen dataclass: as immutable and ordered, and four times as quick
    to make — the COLD front end makes one for every node of a file.
    """

    path: str
    line: int
    col: int
    end_line: int | None = None
    end_col: int | None = None

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Diagnostic:
    severity: Severity
    message: str
    span: Span
    notes: tuple[str, ...] = field(default=())

    @property
    def is_error(self) -> bool:
        return self.severity is Severity.ERROR

    def as_dict(self) -> dict:
        return {
            "path": self.span.path,
            "line": self.span.line,
            "col": self.span.col,
            "severity": self.severity.value,
            "message": self.message,
        }


def error(message: str, span: Span, *notes: str) -> Diagnostic:
    return Diagnostic(Severity.ERROR, message, span, tuple(notes))


def warning(message: str, span: Span, *notes: str) -> Diagnostic:
    return Diagnostic(Severity.WARNING, message, span, tuple(notes))


class DiagnosticError(Exception):
    """Raised by a stage that cannot go on; carries every diagnostic found so far."""

    def __init__(self, diagnostics: Sequence[Diagnostic]):
        self.diagnostics = tuple(diagnostics)
        super().__init__("\n".join(f"{d.span}: {d.severity.value}: {d.message}" for d in self.diagnostics))


def sort_key(diagnostic: Diagnostic) -> tuple:
    return (diagnostic.span.path, diagnostic.span.line, diagnostic.span.col, diagnostic.message)


def render_text(diagnostic: Diagnostic, source: str | None) -> str:
    """``path:line:col: severity: message``, then the source line and a caret under the column."""
    head = f"{diagnostic.span}: {diagnostic.severity.value}: {diagnostic.message}"
    lines = [head]
    if source is not None:
        source_lines = source.splitlines()
        if 1 <= diagnostic.span.line <= len(source_lines):
            text = source_lines[diagnostic.span.line - 1].expandtabs(1)
            width = 1
            if diagnostic.span.end_line == diagnostic.span.line and diagnostic.span.end_col:
                width = max(1, diagnostic.span.end_col - diagnostic.span.col)
            shown, column = _around(text, diagnostic.span.col - 1)
            lines.append(f"  {shown}")
            lines.append("  " + " " * column + "^" + "~" * (min(width, len(shown) - column) - 1))
    lines.extend(f"  note: {note}" for note in diagnostic.notes)
    return "\n".join(lines)


SHOWN_LINE = 160
"""The most characters of a source line a message shows: a minified or binary file may have one line
of megabytes, of which the part around the column is what helps."""


def _around(text: str, column: int) -> tuple[str, int]:
    """``text`` cut to :data:`SHOWN_LINE` characters around ``column`` (0-based; "..." marks a cut),
    and where that column is in what is shown."""
    if len(text) <= SHOWN_LINE:
        return text, column
    start = min(max(0, column - SHOWN_LINE // 2), len(text) - SHOWN_LINE)
    head = "..." if start > 0 else ""
    tail = "..." if start + SHOWN_LINE < len(text) else ""
    return head + text[start:start + SHOWN_LINE] + tail, column - start + len(head)


def render_json(diagnostics: Iterable[Diagnostic]) -> str:
    return json.dumps([d.as_dict() for d in diagnostics], indent=2, ensure_ascii=False)
