"""How every coldc command reports: diagnostics as ``path:line:col`` messages, and its exit status.

Exit status: 0 success, 1 errors in the user's input, 2 usage errors (click's own).
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from pathlib import Path
from typing import NoReturn

import click

from coldc.codegen.support import write_atomically
from coldrt.diagnostics import Diagnostic, DiagnosticError, render_json, render_text, sort_key
from coldrt.limits import SourceKind, SourceRefused, read_source_text


def _read_or_none(path: str) -> str | None:
    """The text a diagnostic's line is shown from; None for what is not read (a device, a file too large)."""
    try:
        return read_source_text(path, SourceKind.INSTANCE)  # the largest size of any kind coldc reads
    except SourceRefused:
        return None


def report(diagnostics: Iterable[Diagnostic], output_format: str = "text") -> bool:
    """Print diagnostics (sorted, to stderr for text) and say whether any of them is an error."""
    ordered = sorted(diagnostics, key=sort_key)
    if output_format == "json":
        click.echo(render_json(ordered))
    else:
        sources: dict[str, str | None] = {}
        for diagnostic in ordered:
            path = diagnostic.span.path
            if path not in sources:
                sources[path] = _read_or_none(path)
            click.echo(render_text(diagnostic, sources[path]), err=True)
    return any(d.is_error for d in ordered)


def fail(error: DiagnosticError) -> NoReturn:
    """Report a stage's diagnostics and exit 1."""
    report(error.diagnostics)
    sys.exit(1)


def write_output(path: str, text: str) -> None:
    """Write a file a command produces, atomically, creating its folder; a failure is a message and exit 1."""
    try:
        write_atomically(Path(path), text, encoding="utf-8")
    except OSError as problem:
        click.echo(f"error: cannot write {path}: {problem.strerror}", err=True)
        sys.exit(1)
