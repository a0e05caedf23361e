"""The bookkeeping both code generators (cell modules, grammar modules) share: module names,
fingerprints for skipping up-to-date builds, the header they are read back from, and atomic writes.
(The Python they write comes from :mod:`coldc.codegen.python_source`.)
"""

from __future__ import annotations

import ast
import hashlib
import keyword
import os
import re
import secrets
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coldrt.diagnostics import Diagnostic

_ATTEMPTS = 100  # tries at a new temporary name: with 48 random bits, a second try is all but never needed
_FINGERPRINT_LINE = re.compile(r"# fingerprint: ([0-9a-f]{64})$", re.MULTILINE)


@dataclass(frozen=True)
class BuildResult:
    """What a build did: the module's path, and whether it was written (False: already up to date)."""

    module: Path
    written: bool
    warnings: tuple[Diagnostic, ...] = ()


def module_name(source: str, prefix: str) -> str:
    """A Python module name for a source file: its stem with every other character turned into ``_``
    (``prefix`` before a stem that is empty or starts with a digit, ``_`` after a keyword)."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", Path(source).stem)
    if not name or name[0].isdigit():
        name = prefix + name
    return name + "_" if keyword.iskeyword(name) else name


def compiler_files() -> list[Path]:
    """The compiler's stages that decide a generated module's bytes: the COLD front end, the cell
    files and the code generators (not the commands, whose changes never change a module)."""
    compiler = Path(__file__).resolve().parents[1]
    return [path for stage in ("cold", "cellfiles", "codegen") for path in (compiler / stage).iterdir()
            if path.suffix in (".py", ".lark")]


def generator_digest(package_files: Iterable[Path], *texts: str) -> bytes:
    """A digest of the generator itself (its files and templates), so that a changed compiler never
    keeps a module built by the old one."""
    digest = hashlib.sha256()
    for path in sorted(package_files):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    for text in texts:
        digest.update(text.encode("utf-8") + b"\0")
    return digest.digest()


def fingerprint(sources: Iterable[tuple[str, bytes]], generator: bytes) -> str:
    """What a module built from these (name, bytes) sources depends on, as hex: equal fingerprints,
    equal modules."""
    digest = hashlib.sha256()
    for name, data in sources:
        digest.update(name.encode("utf-8", "surrogateescape") + b"\0" + data + b"\0")
    digest.update(generator)
    return digest.hexdigest()


def write_atomically(target: Path, text: str, encoding: str = "ascii") -> None:
    """Write ``text`` to ``target`` so that an interrupted build (or a full disk) never leaves half a
    file: a temporary file beside it, renamed over it once complete.

    The file gets the permissions of any file the user writes (0666 less the umask), not the 0600
    of :func:`tempfile.mkstemp`: it is source code, for other users and tools to read.
    """
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = _new_file_beside(target)
    try:
        with os.fdopen(handle, "w", encoding=encoding, newline="\n") as stream:
            stream.write(text)
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def _new_file_beside(target: Path) -> tuple[int, Path]:
    """A new hidden file in ``target``'s folder, opened for writing, that no one else has opened."""
    for _ in range(_ATTEMPTS):
        temporary = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
        try:
            return os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), temporary
        except FileExistsError:
            continue
    raise FileExistsError(f"no new temporary file beside {target}")


def read_header(target: Path, lines: int = 4) -> str | None:
    """The first lines of an existing generated module (None when it cannot be read)."""
    try:
        with target.open(encoding="ascii", errors="replace") as stream:
            return "".join(stream.readline() for _ in range(lines))
    except OSError:
        return None


def existing_fingerprint(target: Path) -> str | None:
    """The fingerprint recorded in an existing module's header, if there is one."""
    head = read_header(target)
    match = _FINGERPRINT_LINE.search(head) if head else None
    return match.group(1) if match else None


def header_literal(head: str, label: str) -> Any:
    """The Python literal after ``# label: `` in a header (our own ascii-only writing), or None.

    Read with :func:`ast.literal_eval`, which evaluates literals only, never code.
    """
    for line in head.splitlines():
        if line.startswith(f"# {label}: "):
            try:
                return ast.literal_eval(line[len(label) + 4:])
            except (ValueError, SyntaxError):
                return None
    return None
