"""docs/limits.md states every limit coldrt.limits declares, with the value the readers enforce."""

import math

from support.paths import ROOT

from coldrt import limits

TABLE = (ROOT / "docs" / "limits.md").read_text(encoding="utf-8")


def test_every_file_kind_has_its_size_in_the_table():
    for kind in limits.SourceKind:
        assert f"| {kind.max_bytes // limits.MIB} MiB |" in TABLE, kind


def test_every_named_limit_has_its_value_in_the_table():
    rows = [
        f"| {limits.MAX_NESTING} levels |",
        f"| {limits.MAX_OPERATORS} |",
        f"| {limits.MAX_NUMBER_DIGITS} |",
        f"| {limits.MAX_PARTS_PER_TASK:,} |",
        f"| {limits.MAX_LOCATIONS} |",
        f"| {limits.MAX_UTTERANCE_EVENTS} |",
        f"| {limits.MAX_GRIPPERS} |",
        f"0 … {limits.MAX_SECONDS:,.0f} s",
        f"{limits.MAX_METRES:,.0f} m either way",
        f"({math.degrees(limits.MAX_RADIANS):.0f}°) either way",
        f"| {limits.MAX_KILOGRAMS:,.0f} kg |",
        f"| {limits.MAX_METRES_PER_SECOND:.0f} m/s |",
        f"±{limits.RAPID_NUM_MAX:.8E}",
    ]
    for row in rows:
        assert row in TABLE
