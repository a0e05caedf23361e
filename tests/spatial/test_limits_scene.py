"""Scene files past coldrt.limits: refused at file:line:col, never a traceback (issue 18)."""

import pytest
from hypothesis import given, settings
from support.hostile import mutations, refused_only_with_diagnostics, sparse_file

from coldrt.diagnostics import DiagnosticError
from coldrt.limits import SourceKind
from coldrt.spatial.scene_file import load_scene, scene_from_toml

SCENE = '[scene]\nname = "table"\n\n[objects.box]\nposition = [0.4, 0.1, 0.0]\nkind = "box"\ncolor = "blue"\n'


def errors(text: str) -> list[str]:
    with pytest.raises(DiagnosticError) as raised:
        scene_from_toml(text, "s.toml")
    return [f"{d.span.line}:{d.span.col}: {d.message}" for d in raised.value.diagnostics]


def test_nan_and_huge_positions_are_refused_where_they_are_written():
    assert errors(SCENE.replace("[0.4, 0.1, 0.0]", "[nan, 0.1, 0.0]")) == ["5:13: a number must be finite, not nan"]
    assert errors(SCENE.replace("[0.4, 0.1, 0.0]", "[1e308, 0.1, 0.0]")) == [
        "5:1: objects.box.position must be three numbers [x, y, z] (metres, at most 1000 either way)"]


def test_deep_arrays_and_long_numbers_are_refused_with_a_message():
    deep = "[" * 3000 + "]" * 3000
    assert errors(SCENE.replace("[0.4, 0.1, 0.0]", deep)) == ["5:76: nested more than 64 levels deep"]
    assert errors(SCENE.replace("0.4", "4" * 4301)) == ["5:13: a number of 4301 digits; at most 100 are read"]


def test_a_scene_larger_than_the_limit_or_not_a_regular_file_is_not_read(tmp_path):
    path = sparse_file(tmp_path / "big.toml", SourceKind.TOML.max_bytes + 1)
    with pytest.raises(DiagnosticError, match="more than the 1 MiB a cell, task or scene file may have"):
        load_scene(path)
    with pytest.raises(DiagnosticError, match="it is not a regular file"):
        load_scene("/dev/zero")


PIECES = ["[", "]", "{", "}", "=", '"', "#", "\n", ",", "nan", "inf", "1e308", "9" * 30, " ", "position = ",
          "[objects.x]", "-", "."]


@settings(max_examples=300)
@given(mutations(SCENE, PIECES))
def test_fuzz_a_mutated_scene_gives_diagnostics_never_an_exception(text):
    refused_only_with_diagnostics(lambda: scene_from_toml(text, "s.toml"))
