"""RAPID text → a checked syntax tree (:mod:`coldrt.rapid.syntax_tree`), for the subset coldc emits and
hand-written programs of the same kind.

The verifier executes what this reader produces, so the reader would rather refuse than guess: every
construct outside the subset (docs/rapid.md) is reported at its ``file:line:col`` as
"not supported by coldc's RAPID reader: …", every syntax error as "expected …", and the instructions
it knows are checked against their signatures, so a ``MoveL`` node always has its four required
arguments in order. Parsing is :mod:`coldrt.rapid.parser`, the module-wide rules are
:mod:`coldrt.rapid.module_checks`; this module puts them together.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from coldrt.diagnostics import DiagnosticError, Span, error
from coldrt.limits import SourceKind, SourceRefused, read_source_text
from coldrt.rapid.module_checks import module_problems, program_problems
from coldrt.rapid.parser import parse_module
from coldrt.rapid.syntax_tree import Module


def read_rapid(text: str, path: str = "<rapid>") -> Module:
    """Parse and check one RAPID module. Raises DiagnosticError (``path:line:col``) on any problem."""
    module = parse_module(text, path)
    diagnostics = module_problems(module)
    if diagnostics:
        raise DiagnosticError(diagnostics)
    return module


def read_rapid_program(paths: Sequence[str | Path]) -> tuple[Module, ...]:
    """The modules of one program (``.mod`` and ``.sys`` files loaded together), checked together:
    a module may use the routines and data the others declare without LOCAL (tool and work-object
    data in a system module, say). Every problem of every module is reported at once."""
    modules = tuple(parse_module(_text_of(path), str(path)) for path in paths)
    diagnostics = program_problems(modules)
    if diagnostics:
        raise DiagnosticError(diagnostics)
    return modules


def read_rapid_file(path: str | Path) -> Module:
    """Read a ``.mod`` file (UTF-8, as coldc writes them; emitted modules are plain ASCII)."""
    return read_rapid(_text_of(path), str(path))


def _text_of(path: str | Path) -> str:
    try:
        return read_source_text(path, SourceKind.RAPID)
    except SourceRefused as refused:
        raise DiagnosticError([error(f"cannot read the file: {refused.reason}", Span(str(path), 1, 1))]) from None
