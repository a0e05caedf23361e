"""The limits on what coldc and its runtime read, declared once (docs/limits.md lists them with their messages).

Every reader of a user's file refuses input past these limits with a message at ``file:line:col``
before the input can cost memory or time out of proportion: a 70-byte task file must not name four
billion parts, and ``/dev/zero`` named as a cell must not be read at all. Each limit is far above what
a real cell, task, grammar or program needs, so only absurd or hostile input meets it.
"""

from __future__ import annotations

import math
import os
import stat
from enum import Enum
from pathlib import Path

MIB = 1024 * 1024


class SourceKind(Enum):
    """A kind of file coldc reads: how messages call it and the most bytes it may have."""

    COLD = ("a COLD grammar", 1 * MIB)  # the bundled grammars are 5–15 KB
    TOML = ("a cell, task or scene file", 1 * MIB)  # the bundled cells are under 3 KB
    INSTANCE = ("an instance", 4 * MIB)  # a 300-machine travel table is under 4 MB of JSON
    RAPID = ("a RAPID module", 4 * MIB)  # a real module is under 1 MB; emitted ones take about 1 KB a part
    SESSION = ("a session file", 1 * MIB)  # a session is a few hundred events of one line each
    URDF = ("a URDF", 4 * MIB)  # the bundled IRB 120 is 8 KB; meshes live in files of their own

    def __init__(self, label: str, max_bytes: int):
        self.label = label
        self.max_bytes = max_bytes


MAX_NESTING = 64
"""Arrays and tables inside each other in TOML and JSON, brackets and blocks inside each other in
RAPID. Real files nest three or four levels; the parsers recurse once a level, so this keeps them far
from Python's recursion limit."""

MAX_OPERATORS = 200
"""Operators in one RAPID statement (a real one has a handful): each makes the syntax tree a level
deeper, and the checks and the interpreter recurse once a level."""

MAX_NUMBER_DIGITS = 100
"""Digits in one number written in TOML, JSON or RAPID. A double has 17 significant digits; longer
numbers are typos or attacks, and Python refuses to convert integers of more than 4300 digits."""

TOML_INTEGER_RANGE = (-(2**63), 2**63 - 1)
"""TOML's integers are 64-bit (the TOML 1.0 specification requires an error for any other)."""

MAX_PARTS_PER_TASK = 10_000
"""Parts in one task, all types together, and so also in one type's count (a job): a day's production
of a cell at a few seconds a part. Naming the parts is linear in their number; planning is much
costlier, so large tasks are for the planner's budget to bound, not for memory to run out on."""

MAX_UTTERANCE_EVENTS = 300
"""Events (words, gestures, skipped fillers) one utterance takes; the session rejects later ones. A
chain of pieces is a right-recursive rule whose frame is rebuilt from its last piece on after every
word, so a word costs time in proportion to the utterance so far (28 ms at word 300 on a 2-core
machine); spoken instructions are 10 to 60 words."""

MAX_LOCATIONS = 500
"""Locations of one cell (machines, buffers, the source and the sink): travel times are read for
every ordered pair, 250,000 pairs at this limit. Real cells have tens."""

MAX_GRIPPERS = 64
"""Grippers of one cell (each is a resource the planner tracks); a tool changer holds a handful."""

MAX_SECONDS = 86_400.0
"""The longest time a cell may state (a processing, handling or travel time, a timeout, a fusion
window): one day. Longer is a slip of the unit; with it, the sum of every time in a task stays where
a double still resolves the validator's tolerance of 1e-5 s."""

MAX_METRES = 1_000.0
"""The largest coordinate or size of a cell or scene, in metres (robot cells are a few metres across)."""

MAX_RADIANS = 4 * math.pi
"""The largest angle a pose may give, two turns either way (people write -180…180 or 0…360 deg)."""

MAX_KILOGRAMS = 2_000.0
"""The largest mass of a gripper or part; the largest ABB arms carry 800 kg."""

MAX_METRES_PER_SECOND = 100.0
"""The largest nominal speed; an IRB 120's TCP reaches about 6 m/s."""

RAPID_NUM_MAX = 3.40282347e38
"""RAPID's ``num`` is a 32-bit float: no literal or value beyond ±3.40282347E+38 exists on a controller."""


class SourceRefused(Exception):
    """A file that is not read at all: not a regular file, too large, or unreadable; ``reason`` says why."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def check_source_file(path: str | Path, kind: SourceKind) -> None:
    """Raise :class:`SourceRefused` unless ``path`` is a regular file of at most ``kind.max_bytes``.

    Only the file's status is looked at, so a device (``/dev/zero``) or a FIFO is refused unopened.
    """
    try:
        status = os.stat(path)
    except OSError as problem:
        raise SourceRefused((problem.strerror or "it cannot be read").lower()) from None
    except ValueError:  # a name the file system cannot hold (a NUL byte)
        raise SourceRefused("it is not a file name the system can open") from None
    if not stat.S_ISREG(status.st_mode):
        raise SourceRefused("it is not a regular file")
    if status.st_size > kind.max_bytes:
        raise SourceRefused(too_large(status.st_size, kind))


def read_source_bytes(path: str | Path, kind: SourceKind) -> bytes:
    """The bytes of a regular file of at most ``kind.max_bytes``; anything else raises :class:`SourceRefused`.

    The size is checked before reading and the read is bounded, so a file that grows while it is read
    never costs more than the limit either.
    """
    check_source_file(path, kind)
    try:
        with open(path, "rb") as stream:
            data = stream.read(kind.max_bytes + 1)
    except OSError as problem:
        raise SourceRefused((problem.strerror or "it cannot be read").lower()) from None
    if len(data) > kind.max_bytes:
        raise SourceRefused(too_large(len(data), kind))
    return data


def read_source_text(path: str | Path, kind: SourceKind) -> str:
    """:func:`read_source_bytes` decoded as UTF-8; text that is not UTF-8 raises :class:`SourceRefused` too."""
    try:
        return read_source_bytes(path, kind).decode("utf-8")
    except UnicodeDecodeError:
        raise SourceRefused("it is not UTF-8 text") from None


def too_large(size: int, kind: SourceKind) -> str:
    """Why a file of ``size`` bytes is refused as ``kind``."""
    return f"it has {size:,} bytes, more than the {kind.max_bytes // MIB} MiB {kind.label} may have"
