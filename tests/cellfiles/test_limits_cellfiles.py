"""Cell and task files past coldrt.limits: refused at file:line:col, quickly, never a traceback (issue 18)."""

import tempfile
import textwrap
import time
from pathlib import Path

from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from support.hostile import mutations, sparse_file
from support.paths import ROOT

from coldc.cellfiles.cellfile import check_file
from coldc.commands.cli import main
from coldrt.limits import MAX_LOCATIONS, MAX_PARTS_PER_TASK, SourceKind

CELL = (ROOT / "cells" / "parallel.toml").read_text(encoding="utf-8")


def task_text(count: str | int, cell: str | None = None) -> str:
    named = f'cell = "{cell}"\n' if cell is not None else ""
    return f'[task]\nname = "t"\n{named}\n[types.A]\ncount = {count}\nroute = ["lathe"]\n'


def write(tmp_path, text, name="task.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return str(path)


def found(path):
    return [(d.span.line, d.span.col, d.message) for d in check_file(path)]


def test_a_count_of_four_billion_parts_is_refused_at_the_count_before_any_part_is_named(tmp_path):
    started = time.monotonic()
    assert found(write(tmp_path, task_text(4294967296))) == [
        (5, 9, f"'count' must be at least 1 and at most {MAX_PARTS_PER_TASK:,} (the parts a task may have)")]
    assert time.monotonic() - started < 5


def test_the_parts_of_all_types_together_are_limited_and_the_limit_itself_is_accepted(tmp_path):
    at_limit = write(tmp_path, task_text(MAX_PARTS_PER_TASK), "at_limit.toml")
    assert found(at_limit) == []
    two_types = task_text(MAX_PARTS_PER_TASK) + '\n[types.B]\ncount = 1\nroute = ["lathe"]\n'
    assert found(write(tmp_path, two_types)) == [
        (4, 2, f"the task makes {MAX_PARTS_PER_TASK + 1:,} parts; a task may have at most {MAX_PARTS_PER_TASK:,}")]


def test_nan_in_a_quaternion_is_refused_where_it_is_written(tmp_path):
    cell = CELL.replace('base = { xyz = "0 0 0 mm" }', 'base = { xyz = "0 0 0 mm", quat = [nan, 0, 0, 0] }')
    assert found(write(tmp_path, cell, "cell.toml")) == [(11, 36, "a number must be finite, not nan")]


def test_infinite_and_absurd_travel_times_are_refused(tmp_path):
    infinite = write(tmp_path, CELL.replace("IN = { lathe = 0.13", "IN = { lathe = inf"), "inf.toml")
    assert (83, 16, "a number must be finite, not inf") in found(infinite)
    huge = write(tmp_path, CELL.replace("IN = { lathe = 0.13", "IN = { lathe = 1e308"), "huge.toml")
    assert (83, 16, "'lathe' is beyond the largest time a cell may give (86400 s, docs/limits.md)") in found(huge)


def test_integers_of_401_and_4301_digits_are_refused_with_a_message(tmp_path):
    for digits in (401, 4301):
        path = write(tmp_path, task_text("9" * digits), f"d{digits}.toml")
        assert found(path) == [(5, 9, f"a number of {digits} digits; at most 100 are read")]


def test_an_integer_beyond_64_bits_is_refused_as_toml_requires(tmp_path):
    assert found(write(tmp_path, task_text(2**63))) == [
        (5, 9, "an integer must fit in 64 bits (TOML's integers), within ±9.2e18")]


def test_arrays_nested_1000_and_3000_deep_are_refused_at_the_first_bracket_too_deep(tmp_path):
    for depth in (1000, 3000):
        path = write(tmp_path, '[task]\nname = "t"\nx = ' + "[" * depth + "]" * depth + "\n", f"n{depth}.toml")
        assert found(path) == [(3, 5 + 64, "nested more than 64 levels deep")]


def test_brackets_and_digits_inside_strings_and_comments_are_not_counted(tmp_path):
    text = task_text(1) + 'note = "' + "[" * 100 + "9" * 200 + '"  # ' + "{" * 100 + "\n"
    messages = [message for _, _, message in found(write(tmp_path, text))]
    assert messages == ["unknown key 'note' in [types.A] (did you mean 'route'?)"]


def test_a_task_naming_dev_zero_as_its_cell_is_refused_quickly_at_the_cell_key(tmp_path):
    started = time.monotonic()
    assert found(write(tmp_path, task_text(1, "/dev/zero"))) == [
        (3, 8, "the task's cell '/dev/zero' is not a readable cell file: cannot read the file: it is not a "
               "regular file")]
    assert time.monotonic() - started < 5


def test_a_named_file_that_is_no_cell_file_is_one_error_that_shows_none_of_its_lines(tmp_path):
    (tmp_path / "secret.txt").write_text("password = hunter2 and more\nsecond secret line\n", encoding="utf-8")
    (tmp_path / "binary.bin").write_bytes(b"first secret\n\xff\xfe\nsecond secret\n")
    for named in ("secret.txt", "binary.bin"):
        task = write(tmp_path, task_text(1, named), f"task_{named}.toml")
        result = CliRunner().invoke(main, ["check", task])
        assert result.exit_code == 1
        assert "secret" not in result.output.replace(named, "") and "hunter2" not in result.output
        assert len(found(task)) == 1 and found(task)[0][:2] == (3, 8)


def test_a_named_toml_file_without_a_cell_table_is_not_taken_for_a_cell(tmp_path):
    write(tmp_path, '[tool]\nname = "x"\n', "other.toml")
    assert found(write(tmp_path, task_text(1, "other.toml"))) == [
        (3, 8, f"the task's cell '{tmp_path / 'other.toml'}' is not a cell file: it has no [cell] table")]


def test_a_cell_file_larger_than_the_limit_is_refused_by_its_size_unread(tmp_path):
    path = sparse_file(tmp_path / "big.toml", SourceKind.TOML.max_bytes + 1)
    assert found(str(path)) == [(1, 1, f"cannot read the file: it has {SourceKind.TOML.max_bytes + 1:,} bytes, "
                                       "more than the 1 MiB a cell, task or scene file may have")]


def test_a_urdf_that_is_a_device_is_an_error_not_something_to_read(tmp_path):
    cell = CELL.replace('model = "IRB120"', 'model = "IRB120"\nurdf = "/dev/zero"')
    assert (11, 8, "'urdf' names '/dev/zero', which is not read: it is not a regular file") in found(
        write(tmp_path, cell, "cell.toml"))


def test_physical_quantities_beyond_their_range_are_refused(tmp_path):
    cases = [
        ('size = "150 300 100 mm"', 'size = "150 300 1e7 m"', "largest length a cell may give (1000 m"),
        ('mass = "0.4 kg"', 'mass = "4000 kg"', "largest mass a cell may give (2000 kg"),
        ('approach = "100 mm"', 'approach = "2000 m"', "largest length a cell may give (1000 m"),
        ('rpy = "180 0 0 deg"', 'rpy = "1e9 0 0 deg"', "largest angle a cell may give"),
    ]
    for index, (original, changed, expected) in enumerate(cases):
        cell = write(tmp_path, CELL.replace(original, changed, 1), f"c{index}.toml")
        messages = [message for _, _, message in found(cell)]
        assert any(expected in message for message in messages), messages


def test_a_crawling_speed_cannot_derive_travel_times_of_years(tmp_path):
    poses_only = CELL[:CELL.index("[travel]")] + '[travel]\nspeed = "1e-9 m/s"\n'
    messages = [message for _, _, message in found(write(tmp_path, poses_only, "cell.toml"))]
    assert any("more than the 86400 s a time may be: raise 'speed'" in message for message in messages), messages


def test_more_locations_than_the_limit_are_refused_before_their_pairs_are_read(tmp_path):
    locations = "".join(f'[locations.b{i}]\nkind = "buffer"\n' for i in range(MAX_LOCATIONS + 1))
    text = '[cell]\nname = "c"\nhandling = "1 s"\n[grippers.g1]\n[locations]\n' + locations
    assert (5, 1, f"{MAX_LOCATIONS + 1} locations; a cell may have at most {MAX_LOCATIONS}") in found(
        write(tmp_path, text, "cell.toml"))


TOML_PIECES = ["[", "]", "{", "}", "=", '"', "'", "#", "\n", ",", ".", "nan", "inf", "-", "e", "9" * 30, "1e308", "0x",
               "[[", "count = ", "quat = [", " ", "\\", "mm", "deg"]


def checked_as_file(text: str) -> None:
    """``check_file`` gives diagnostics for ``text`` (written to a file), each with a place; it never raises."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzzed.toml"
        path.write_text(text, encoding="utf-8")
        for diagnostic in check_file(str(path)):
            assert diagnostic.span.line >= 1 and diagnostic.message


@settings(max_examples=300)
@given(mutations(CELL, TOML_PIECES))
def test_fuzz_a_mutated_cell_file_gives_diagnostics_never_an_exception(text):
    checked_as_file(text)


@settings(max_examples=100)
@given(st.lists(st.sampled_from(TOML_PIECES), max_size=20), st.integers(min_value=-10, max_value=2**70))
def test_fuzz_a_mutated_task_file_gives_diagnostics_never_an_exception(pieces, count):
    checked_as_file(task_text(count) + "".join(pieces))
