"""Reading a COLD grammar's files: the main file and, depth first, every file it imports.

The checker needs every declaration of every file before it can resolve a name, and an import that
cannot be read is a diagnostic at the import, not an exception; reading the files is kept apart from
checking what they say.
"""

from __future__ import annotations

import os
from pathlib import Path

from coldc.cold import nodes
from coldc.cold.parser import parse
from coldrt.diagnostics import Diagnostic, Span, error
from coldrt.limits import SourceKind, SourceRefused, read_source_text


class SourceLoader:
    """Reads the main file and, depth first, each file it imports (relative to the importer)."""

    def __init__(self) -> None:
        self.files: list[nodes.SourceFile] = []
        self.diagnostics: list[Diagnostic] = []
        self.failed_main = False
        self._loaded: set[Path] = set()

    def load(self, path: str, at: Span, chain: tuple[Path, ...]) -> None:
        identity = Path(path).resolve()
        try:
            text = read_source_text(path, SourceKind.COLD)
        except SourceRefused as refused:
            self.diagnostics.append(error(f"cannot read '{path}': {refused.reason}", at))
            self.failed_main = not chain
            return
        self._loaded.add(identity)
        source, problems = parse(text, path)
        self.diagnostics.extend(problems)
        if source is None:
            self.failed_main = self.failed_main or not chain
            return
        self.files.append(source)
        for declaration in source.declarations:
            if isinstance(declaration, nodes.ImportDeclaration):
                self._import(path, declaration, chain + (identity,))

    def _import(self, importer: str, declaration: nodes.ImportDeclaration, chain: tuple[Path, ...]) -> None:
        shown = os.path.normpath(os.path.join(os.path.dirname(importer), declaration.path.value))
        span = declaration.path.span
        if not declaration.path.value.endswith(".cold"):
            self.diagnostics.append(error(f"an import names a .cold file, not '{declaration.path.value}'", span))
            return
        try:
            identity = Path(shown).resolve()
            exists = Path(shown).is_file()
        except (OSError, ValueError):  # a name the file system cannot hold (a NUL byte, too long)
            identity, exists = None, False
        if identity in chain:
            cycle = " -> ".join(p.name for p in chain[chain.index(identity):] + (identity,))
            self.diagnostics.append(error(f"import cycle: {cycle}", span))
        elif not exists:
            self.diagnostics.append(error(f"imported file '{shown}' does not exist", span))
        elif identity not in self._loaded:
            self.load(shown, span, chain)

