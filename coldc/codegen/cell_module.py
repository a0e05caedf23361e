"""Cell → a generated Python module (``coldc build``), written from typed values by a safe literal writer.

The module rebuilds the very :class:`~coldrt.cell.cell.Cell` that :func:`coldc.cellfiles.cellfile.load_cell` read,
with constructor calls to :mod:`coldrt` classes, so an application or the runtime can use a cell
without the compiler. No text a user wrote is ever pasted into code: :func:`python_literal` turns
only str, int, float, bool, None, tuples, dicts, the cell's enums and frozen dataclasses of
:mod:`coldrt` into Python source, strings through :func:`ascii` (a valid literal for any string,
with quotes, backslashes, newlines and non-ASCII escaped), so the output is plain ASCII; the header's
comment lines hold one-line literals only, so no name, however long, reaches past its comment.

Builds are deterministic (same inputs, same bytes) and skipped when nothing changed: the module's
header records a fingerprint of the source file's bytes and path, the default domain's schemas and
the compiler itself, and a build whose fingerprint matches the existing module writes nothing.
"""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path
from typing import Any

import jinja2

from coldc import __version__
from coldc.cellfiles.cellfile import load_cell_with_warnings
from coldc.codegen import python_source
from coldc.codegen import support as codegen_support
from coldc.codegen.support import BuildResult
from coldrt.cell import cell as cell_module
from coldrt.cell import domain, strips
from coldrt.cell.cell import Cell
from coldrt.diagnostics import DiagnosticError, Span, error

CONSTRUCTORS: dict[type, str] = {
    cell_module.Cell: "coldrt.cell.cell",
    cell_module.Robot: "coldrt.cell.cell",
    cell_module.Gripper: "coldrt.cell.cell",
    cell_module.Location: "coldrt.cell.cell",
    cell_module.LocationKind: "coldrt.cell.cell",
    cell_module.Pose: "coldrt.cell.cell",
    strips.Schema: "coldrt.cell.strips",
    strips.Parameter: "coldrt.cell.strips",
    strips.Atom: "coldrt.cell.strips",
    strips.Duration: "coldrt.cell.strips",
}
"""Every class the literal writer may name, with the module the generated code imports it from."""


def python_literal(value: Any, indent: str = "") -> str:
    """Python source for ``value``, a cell or any part of one (see :func:`python_source.python_literal`)."""
    return python_source.python_literal(value, indent, CONSTRUCTORS)


def module_name(source: str) -> str:
    """A Python module name for a cell file: its stem with every other character turned into ``_``."""
    return codegen_support.module_name(source, "cell_")


def _template_text() -> str:
    return (resources.files("coldc.codegen.templates") / "cell.py.j2").read_text(encoding="utf-8")


def _compiler_digest() -> bytes:
    """Everything besides the source that decides the module's bytes: the compiler's files, the
    template and the default domain's schemas, so a changed compiler never keeps a stale module."""
    return codegen_support.generator_digest(
        codegen_support.compiler_files(), _template_text(),
        repr((domain.DEFAULT_SCHEMAS, domain.KINDS)))


def fingerprint(source: str, source_bytes: bytes) -> str:
    """What a module built from ``source`` depends on, as hex: equal fingerprints, equal modules."""
    return codegen_support.fingerprint([(source, source_bytes)], _compiler_digest())


def render_cell_module(cell: Cell, source: str, source_bytes: bytes) -> str:
    """The module's text for ``cell`` read from ``source`` (whose bytes were ``source_bytes``)."""
    environment = jinja2.Environment(autoescape=False, keep_trailing_newline=True, undefined=jinja2.StrictUndefined)
    template = environment.from_string(_template_text())
    sha256 = hashlib.sha256(source_bytes).hexdigest()
    return template.render(
        version=__version__,
        source_header=python_source.one_line_literal(source),
        source_literal=python_literal(source),
        source_sha256=sha256,
        source_sha256_literal=python_literal(sha256),
        fingerprint=fingerprint(source, source_bytes),
        imports=python_source.import_lines((module, cls.__name__) for cls, module in CONSTRUCTORS.items()),
        cell_literal=python_literal(cell, ""),
    )


def build_cell(source: str, out_dir: str, force: bool = False) -> BuildResult:
    """Write ``out_dir/<module_name(source)>.py`` for the cell file ``source``, unless it is up to date.

    Raises DiagnosticError for an unreadable or wrong cell file, and, unless ``force``, for a target that
    is not this cell's module (see `codegen_support.check_replaceable`); writes atomically, so an
    interrupted build never leaves half a module.
    """
    try:
        source_bytes = Path(source).read_bytes()
    except OSError as exc:
        raise DiagnosticError([error(f"cannot read the file: {exc.strerror}", Span(source, 1, 1))]) from None
    target = Path(out_dir) / f"{module_name(source)}.py"
    if not force:
        codegen_support.check_replaceable(target, source)
    expected = fingerprint(source, source_bytes)
    if codegen_support.existing_fingerprint(target) == expected:
        return BuildResult(target, written=False)
    cell, warnings = load_cell_with_warnings(source)
    text = render_cell_module(cell, source, source_bytes)
    try:
        codegen_support.write_atomically(target, text)
    except OSError as exc:
        raise DiagnosticError([error(f"cannot write the module: {exc.strerror}", Span(str(target), 1, 1))]) from None
    return BuildResult(target, written=True, warnings=warnings)
