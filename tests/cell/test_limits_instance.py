"""Instance files past coldrt.limits: refused at line:col with their JSON path, never a traceback (issue 18)."""

import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from support.hostile import mutations, refused_only_with_diagnostics, sparse_file

from coldrt.cell.instance import load_instance
from coldrt.diagnostics import DiagnosticError
from coldrt.limits import MAX_PARTS_PER_TASK, SourceKind

EXAMPLE = """{
  "name": "par-g2-n6",
  "grippers": 2,
  "handling": 1.0,
  "travel": {"IN": {"OUT": 1.2, "M1": 0.9}, "OUT": {"IN": 1.2, "M1": 0.5}, "M1": {"IN": 0.9, "OUT": 0.5}},
  "machines": {"M1": {"process": {"A": 12.0}}},
  "types": {"A": {"route": [["M1"]], "count": 6}}
}
"""


def errors(tmp_path, text: str) -> list[str]:
    path = tmp_path / "instance.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DiagnosticError) as raised:
        load_instance(path)
    return [f"{d.span.line}:{d.span.col}: {d.message}" for d in raised.value.diagnostics]


def test_nan_and_infinities_are_refused_where_they_are_written(tmp_path):
    text = EXAMPLE.replace('"handling": 1.0', '"handling": NaN').replace('"M1": 0.9}', '"M1": 1e999}')
    assert errors(tmp_path, text) == ["4:15: handling: a number must be finite, not nan",
                                      "5:39: travel.IN.M1: a number must be finite, not inf"]


def test_a_time_of_1e308_seconds_is_refused(tmp_path):
    assert errors(tmp_path, EXAMPLE.replace('"A": 12.0', '"A": 1e308')) == [
        "6:40: machines.M1.process.A: expected a time in seconds (a number from 0 to 86400), found 1e+308",
        "6:34: machines.M1.process: missing the processing time of type A on M1 (its route uses M1)"]


def test_huge_counts_and_gripper_counts_are_refused_before_anything_is_named(tmp_path):
    text = EXAMPLE.replace('"count": 6', '"count": 4294967296').replace('"grippers": 2', '"grippers": 1000000000')
    assert errors(tmp_path, text) == [
        "3:15: grippers: expected a whole number from 1 to 64, found 1000000000",
        f"7:47: types.A.count: expected a whole number from 0 to {MAX_PARTS_PER_TASK:,}, found 4294967296"]


def test_the_parts_of_all_types_together_are_limited(tmp_path):
    text = EXAMPLE.replace('"types": {"A": {"route": [["M1"]], "count": 6}}',
                           '"types": {"A": {"route": [["M1"]], "count": 6000}, "B": {"route": [], "count": 6000}}')
    assert errors(tmp_path, text) == [f"7:12: types: the instance makes 12,000 parts; an instance may have at most "
                                      f"{MAX_PARTS_PER_TASK:,}"]


def test_integers_of_401_and_4301_digits_are_refused(tmp_path):
    for digits in (401, 4301):
        assert errors(tmp_path, EXAMPLE.replace('"count": 6', '"count": ' + "9" * digits)) == [
            f"7:47: a number of {digits} digits; at most 100 are read"]


def test_a_list_nested_5000_deep_is_refused_at_its_65th_level(tmp_path):
    assert errors(tmp_path, '{"name": ' + "[" * 5000 + "]" * 5000 + "}") == ["1:73: nested more than 64 levels deep"]


def test_an_instance_larger_than_the_limit_is_refused_by_its_size(tmp_path):
    path = sparse_file(tmp_path / "big.json", SourceKind.INSTANCE.max_bytes + 1)
    with pytest.raises(DiagnosticError, match="more than the 4 MiB an instance may have"):
        load_instance(path)


def test_a_device_is_not_read_as_an_instance():
    with pytest.raises(DiagnosticError, match="cannot read the instance: it is not a regular file"):
        load_instance("/dev/zero")


JSON_PIECES = ["[", "]", "{", "}", ":", ",", '"', "NaN", "Infinity", "-", "1e999", "9" * 40, "null", "true",
               '"count"', '"types"', " ", "\\", "0.5"]


@settings(max_examples=300)
@given(mutations(EXAMPLE, JSON_PIECES))
def test_fuzz_a_mutated_instance_gives_diagnostics_never_an_exception(text):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzzed.json"
        path.write_text(text, encoding="utf-8")
        refused_only_with_diagnostics(lambda: load_instance(path))
