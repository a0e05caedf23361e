"""The cell commands never lose a file (issue 18): an output that is an input is a usage error, an input
that is no regular file is refused, and a write that fails leaves the previous output whole."""

import os

from click.testing import CliRunner
from support.paths import ROOT

from coldc.codegen import support
from coldc.commands.cli import main

CELL = ROOT / "cells" / "parallel.toml"
TASK = ROOT / "examples" / "tasks" / "parallel.toml"


def copies(tmp_path):
    cell, task = tmp_path / "cell.toml", tmp_path / "task.toml"
    cell.write_bytes(CELL.read_bytes())
    task.write_text(TASK.read_text(encoding="utf-8").replace("../../cells/parallel.toml", "cell.toml"),
                    encoding="utf-8")
    return cell, task


def test_rapid_refuses_to_write_its_module_over_the_cell(tmp_path):
    cell, task = copies(tmp_path)
    before = cell.read_bytes()
    result = CliRunner().invoke(main, ["rapid", str(cell), str(task), "-o", str(cell)])
    assert result.exit_code == 2
    assert f"-o '{cell}' is the CELL file: it would be overwritten" in result.output
    assert cell.read_bytes() == before


def test_rapid_refuses_an_eio_file_that_would_replace_an_input(tmp_path):
    cell, task = copies(tmp_path)
    os.rename(task, tmp_path / "m_EIO.cfg")
    result = CliRunner().invoke(main, ["rapid", str(cell), str(tmp_path / "m_EIO.cfg"), "-o", str(tmp_path / "m.mod")])
    assert result.exit_code == 2 and "is the TASK file: it would be overwritten" in result.output


def test_plan_refuses_a_gantt_chart_over_the_task_even_through_a_link(tmp_path):
    cell, task = copies(tmp_path)
    before = task.read_bytes()
    (tmp_path / "link.svg").symlink_to(task)
    for target in (task, tmp_path / "link.svg"):
        result = CliRunner().invoke(main, ["plan", str(cell), str(task), "--gantt", str(target)])
        assert result.exit_code == 2 and "is the TASK file: it would be overwritten" in result.output
    assert task.read_bytes() == before


def test_an_input_that_is_no_regular_file_is_a_usage_error_at_once(tmp_path):
    _, task = copies(tmp_path)
    result = CliRunner().invoke(main, ["plan", "/dev/zero", str(task)])
    assert result.exit_code == 2 and "CELL '/dev/zero' is not a regular file" in result.output


def test_a_write_that_fails_half_way_leaves_the_previous_chart_whole(tmp_path, monkeypatch):
    cell, task = copies(tmp_path)
    chart = tmp_path / "plan.svg"
    chart.write_text("<svg>the previous good chart</svg>", encoding="utf-8")

    def disk_full(source, target):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(support.os, "replace", disk_full)
    result = CliRunner().invoke(main, ["plan", str(cell), str(task), "--gantt", str(chart)])
    assert result.exit_code == 1 and f"cannot write {chart}: No space left on device" in result.output
    assert chart.read_text(encoding="utf-8") == "<svg>the previous good chart</svg>"
    assert sorted(path.name for path in tmp_path.iterdir()) == ["cell.toml", "plan.svg", "task.toml"]
