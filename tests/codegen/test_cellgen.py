"""Generated cell modules: equal to the loaded cell, importable with only coldrt, safe for any name."""

import ast
import hashlib
import importlib.util
import itertools
import pickle
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from support.paths import ROOT

from coldc.cellfiles.cellfile import load_cell
from coldc.codegen.cell_module import CONSTRUCTORS, build_cell, module_name, python_literal
from coldc.codegen.python_source import LINE_LIMIT
from coldc.commands.cli import main
from coldrt.cell.cell import LocationKind, Pose
from coldrt.diagnostics import DiagnosticError

HOSTILE = [
    '"; import os; os.system("echo pwned") #',
    "back\\slash\\",
    "new\nline\r\n",
    "'''",
    'x""" + __import__("os").getcwd() + """',
    "ünïcødé ✓ 工",
    "{{ jinja }}{% raw %}",
    "\x00\x1b\u2028",
]


def toml_string(text):
    """A TOML basic string for any text: quotes, backslashes and control characters escaped."""
    out = []
    for char in text:
        if char in '"\\':
            out.append("\\" + char)
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def hostile_cell(cell_name, gripper, source, machine, sink, part_type, model):
    return textwrap.dedent(f"""\
        [cell]
        name = {toml_string(cell_name)}
        handling = "1.5 s"

        [robot]
        model = {toml_string(model)}

        [grippers.{toml_string(gripper)}]
        close_signal = "DO_CLOSE"

        [locations.{toml_string(source)}]
        kind = "source"
        pose = {{ xyz = "300 -300 150 mm" }}

        [locations.{toml_string(machine)}]
        kind = "machine"
        pose = {{ xyz = "450 0 250 mm", rpy = "180 0 0 deg" }}
        process = {{ {toml_string(part_type)} = "20 s" }}

        [locations.{toml_string(sink)}]
        kind = "sink"
        pose = {{ xyz = "300 300 150 mm" }}

        [travel]
        speed = "250 mm/s"
        """)


def import_module_file(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def assert_only_literals(module_text):
    """The CELL assignment consists of constructor calls of coldrt classes and plain literals only."""
    tree = ast.parse(module_text)
    cell_assignment = next(node for node in tree.body if isinstance(node, ast.Assign)
                           and node.targets[0].id == "CELL")
    allowed_names = {cls.__name__ for cls in CONSTRUCTORS}
    for node in ast.walk(cell_assignment.value):
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name) and node.func.id in allowed_names
        elif isinstance(node, ast.Name):
            assert node.id in allowed_names
        elif isinstance(node, ast.Attribute):
            assert isinstance(node.value, ast.Name) and node.value.id == "LocationKind"
        elif isinstance(node, ast.Constant):
            assert type(node.value) in (str, int, float, bool, type(None))
        else:
            assert isinstance(node, (ast.Tuple, ast.Dict, ast.keyword, ast.Load, ast.UnaryOp, ast.USub)), node


def build_and_import(source, out_dir, name):
    result = build_cell(source, out_dir)
    text = result.module.read_text(encoding="ascii")
    assert_only_literals(text)
    return result, import_module_file(result.module, name)


def test_fixed_hostile_names_come_back_exactly(tmp_path):
    names = {"cell_name": HOSTILE[0], "gripper": HOSTILE[1], "source": HOSTILE[2], "machine": HOSTILE[3],
             "sink": HOSTILE[4], "part_type": HOSTILE[5], "model": HOSTILE[6] + HOSTILE[7]}
    source = tmp_path / "hostile.toml"
    source.write_text(hostile_cell(**names), encoding="utf-8")
    _, module = build_and_import(str(source), str(tmp_path / "out"), "hostile_cell_module")
    cell = load_cell(str(source))
    assert module.CELL == cell
    assert module.CELL.name == HOSTILE[0] and module.GRIPPERS == (HOSTILE[1],)
    assert module.LOCATIONS == (HOSTILE[2], HOSTILE[3], HOSTILE[4])
    assert module.PROCESS == {HOSTILE[3]: {HOSTILE[5]: 20.0}}
    assert module.CELL.robot.model == HOSTILE[6] + HOSTILE[7]


def test_long_names_are_broken_within_the_line_length(tmp_path):
    names = [f"{index} a name that goes on and on " * 6 for index in range(7)]
    source = tmp_path / "long.toml"
    source.write_text(hostile_cell(*names), encoding="utf-8")
    result, module = build_and_import(str(source), str(tmp_path / "out"), "long_names_cell_module")
    body = result.module.read_text().splitlines()[3:]  # the header's comments hold the path on one line
    assert max(len(line) for line in body) <= LINE_LIMIT
    assert module.CELL == load_cell(str(source)) and module.CELL.robot.model == names[6]


MODULE_NUMBERS = itertools.count()
usable_name = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=12).filter(
    lambda name: name.strip() and not name.startswith("?"))


@settings(max_examples=25)
@given(st.lists(usable_name, min_size=4, max_size=4, unique=True), usable_name, usable_name, usable_name)
def test_any_names_survive_the_generated_module(objects, cell_name, part_type, model):
    gripper, source_name, machine, sink = objects
    with tempfile.TemporaryDirectory() as directory:
        source = Path(directory) / "cell.toml"
        source.write_text(hostile_cell(cell_name, gripper, source_name, machine, sink, part_type, model),
                          encoding="utf-8")
        _, module = build_and_import(str(source), directory, f"generated_{next(MODULE_NUMBERS)}")
        assert module.CELL == load_cell(str(source))
        assert module.CELL.location(machine).process == {part_type: 20.0}


def test_the_module_needs_only_coldrt(tmp_path):
    source = str(ROOT / "cells" / "parallel.toml")
    result = build_cell(source, str(tmp_path))
    program = (
        "import pickle, sys\n"
        "sys.modules['coldc'] = None  # any import of the compiler now fails\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "import parallel\n"
        "assert not [n for n, m in sys.modules.items() if n.startswith('coldc') and m is not None]\n"
        "sys.stdout.buffer.write(pickle.dumps((parallel.CELL, parallel.SCHEMAS, parallel.TRAVEL)))\n"
    )
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr.decode()
    cell, schemas, travel = pickle.loads(done.stdout)
    assert result.module.name == "parallel.py"
    assert cell == load_cell(source) and schemas == cell.schemas and travel == cell.travel


def test_header_names_the_source_and_its_hash(tmp_path):
    source = str(ROOT / "cells" / "serial.toml")
    text = build_cell(source, str(tmp_path)).module.read_text()
    digest = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    head = text.splitlines()[:3]
    assert head[0].startswith("# Generated by coldc") and repr(source) in head[0]
    assert head[1] == f"# source sha256: {digest}"
    assert f"SOURCE_SHA256 = '{digest}'" in text


def test_builds_are_deterministic_and_skipped_when_unchanged(tmp_path):
    source = tmp_path / "cell.toml"
    source.write_text((ROOT / "cells" / "serial.toml").read_text(), encoding="utf-8")
    first = build_cell(str(source), str(tmp_path / "a"))
    second = build_cell(str(source), str(tmp_path / "b"))
    assert first.written and second.written
    assert first.module.read_bytes() == second.module.read_bytes()
    again = build_cell(str(source), str(tmp_path / "a"))
    assert not again.written and again.module.read_bytes() == first.module.read_bytes()
    source.write_text(source.read_text().replace('process = { A = "25 s" }', 'process = { A = "26 s" }'))
    changed = build_cell(str(source), str(tmp_path / "a"))
    assert changed.written
    assert import_module_file(changed.module, "changed_cell").CELL.process_time("lathe", "A") == 26.0
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["cell.py"]  # no temporary files left


def test_a_stale_module_is_replaced_and_a_foreign_file_only_with_force(tmp_path):
    source = str(ROOT / "cells" / "serial.toml")
    target = tmp_path / "serial.py"
    target.write_text(f"# Generated by coldc 0.0.1 from the cell file {source!r} -- do not edit.\n"
                      "# fingerprint: " + "0" * 64 + "\n")
    assert build_cell(source, str(tmp_path)).written
    assert "CELL = Cell(" in target.read_text()
    target.write_text("# fingerprint: " + "0" * 64 + "\n")
    with pytest.raises(DiagnosticError, match="was not written by coldc build"):
        build_cell(source, str(tmp_path))
    assert build_cell(source, str(tmp_path), force=True).written


def test_python_literal_refuses_what_is_not_cell_data():
    assert python_literal((1, -2.5, None, True, "a'b")) == "(1, -2.5, None, True, \"a'b\")"
    assert python_literal((Pose((1.0, 2.0, 3.0)),)) == "(Pose(xyz=(1.0, 2.0, 3.0), quat=(1.0, 0.0, 0.0, 0.0)),)"
    assert python_literal(LocationKind.SINK) == "LocationKind.SINK"
    for value in ([1], {1, 2}, object(), b"bytes"):
        with pytest.raises(TypeError):
            python_literal(value)
    with pytest.raises(ValueError):
        python_literal(float("nan"))


def test_module_names():
    assert module_name("cells/serial.toml") == "serial"
    assert module_name("my cell-2.toml") == "my_cell_2"
    assert module_name("2cells.toml") == "cell_2cells"
    assert module_name("class.toml") == "class_"


def test_build_command(tmp_path):
    runner = CliRunner()
    source = str(ROOT / "cells" / "serial.toml")
    first = runner.invoke(main, ["build", source, "-o", str(tmp_path)])
    assert first.exit_code == 0 and f"wrote {tmp_path / 'serial.py'}" in first.output
    second = runner.invoke(main, ["build", source, "-o", str(tmp_path)])
    assert second.exit_code == 0 and "up to date" in second.output
    bad = tmp_path / "bad.toml"
    bad.write_text('[cell]\nname = "b"\nhandling = "2 mm"\n')
    failed = runner.invoke(main, ["build", str(bad), "-o", str(tmp_path)])
    assert failed.exit_code == 1 and f"{bad}:3:15: error: 'mm' is a unit of length" in failed.output
    assert not (tmp_path / "bad.py").exists()
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the output directory should go")
    unwritable = runner.invoke(main, ["build", source, "-o", str(blocked / "sub")])
    assert unwritable.exit_code == 1 and "cannot write the module" in unwritable.output
    grammar = tmp_path / "g.cold"
    grammar.write_text("grammar g;\n")
    refused = runner.invoke(main, ["build", str(grammar), "-o", str(tmp_path)])
    assert refused.exit_code == 1 and "this grammar has no rule to start from" in refused.output
