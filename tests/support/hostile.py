"""What the limit and fuzz tests of every reader share (issue 18): sparse oversized files, mutated
texts, and the check that a reader only ever refuses with diagnostics."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from hypothesis import strategies as st

from coldrt.diagnostics import DiagnosticError


def sparse_file(path: Path, size: int) -> Path:
    """A file of ``size`` bytes that occupies no disk: the size limits are checked without megabytes written."""
    with open(path, "wb") as stream:
        stream.truncate(size)
    return path


def mutations(text: str, pieces: list[str], joiner: str = "") -> st.SearchStrategy[str]:
    """``text`` with up to 12 of ``pieces`` put in at one place, replacing up to 40 characters there."""
    return st.builds(lambda at, put, cut: text[:at] + joiner.join(put) + text[at + cut:],
                     st.integers(min_value=0, max_value=len(text)), st.lists(st.sampled_from(pieces), max_size=12),
                     st.integers(min_value=0, max_value=40))


def refused_only_with_diagnostics(read: Callable[[], object]) -> None:
    """``read()`` either succeeds or raises DiagnosticError whose every diagnostic has a place and a message."""
    try:
        read()
    except DiagnosticError as refused:
        assert refused.diagnostics and all(d.span.line >= 1 and d.message for d in refused.diagnostics)
