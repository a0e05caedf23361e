"""Generated modules read like code written by hand: actions name the grammar's captures and say
where in the grammar they come from, lines keep to the project's line length, imports are only of
coldrt and the standard library, files get ordinary permissions, and ruff finds nothing in them."""

import ast
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.modules import import_module_file
from support.paths import EXAMPLES, FROZEN_GRAMMARS, ROOT

from coldc.codegen import python_source
from coldc.codegen.cell_module import build_cell
from coldc.codegen.grammar_module import build_grammar
from coldrt.cold.events import Word
from coldrt.cold.meaning import Record, Symbol

GRAMMARS = sorted(EXAMPLES.glob("*.cold"))
CELLS = sorted((ROOT / "cells").glob("*.toml"))


@pytest.fixture(scope="module")
def modules(tmp_path_factory):
    """Every bundled example grammar and cell, built."""
    out = tmp_path_factory.mktemp("modules")
    built = [build_grammar(str(path), str(out / "grammars")).module for path in GRAMMARS]
    return built + [build_cell(str(path), str(out / "cells")).module for path in CELLS]


def line_of(path: Path, text: str) -> int:
    """The number of the one line of ``path`` that holds ``text``."""
    numbers = [number for number, line in enumerate(path.read_text().splitlines(), 1) if text in line]
    assert len(numbers) == 1, (path, text)
    return numbers[0]


def test_an_action_names_its_captures_and_where_it_comes_from(frozen_grammars):
    text = Path(frozen_grammars["machine_tending"].__file__).read_text()
    line = line_of(FROZEN_GRAMMARS / "machine_tending.cold", "order: #free")
    assert (f"\n\n# machine_tending.cold:{line}\ndef _action_0(m):\n    [j, more] = m.values\n"
            "    return Record((('jobs', _lib.concat((j,), more)), ('order', Symbol('free'))))\n\n\n") in text
    assert "m.values[" not in text


def test_places_are_the_files_relative_to_the_main_one_and_their_lines(tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "places.cold").write_text(
        'grammar places;\n\nrule place = "home" => #home | "away" => #away;\n', encoding="utf-8")
    source = tmp_path / "main.cold"
    source.write_text('grammar main;\nimport "parts/places.cold";\nstart go;\nmodality speech : words;\n'
                      'rule go\n  = "go" place:where => {to: where}\n  | "come" place:where => {to: where}\n'
                      '  | "stay" place:unused => {to: #here}\n  | "wait";\n', encoding="utf-8")
    module_path = build_grammar(str(source), str(tmp_path / "out")).module
    text = module_path.read_text()
    assert "# main.cold:6, 7\ndef _action_0(m):\n    [where] = m.values\n    return Record((('to', where),))\n" in text
    assert "# main.cold:8\ndef _action_1(m):\n    return Record((('to', Symbol('here')),))\n" in text
    assert "# main.cold:9\ndef _action_2(m):\n    return m.words\n" in text
    assert "# parts/places.cold:3\ndef _action_3(m):\n    return Symbol('home')\n" in text
    assert "# parts/places.cold:3\ndef _action_4(m):\n    return Symbol('away')\n" in text
    assert str(tmp_path) not in text
    module = import_module_file(module_path)
    assert module.parse([Word("come", 0.0), Word("away", 1.0)]).frame == Record((("to", Symbol("away")),))
    assert module.parse([Word("wait", 0.0)]).frame == "wait"


def test_identical_actions_are_shared_only_when_their_code_is(tmp_path):
    source = tmp_path / "g.cold"
    source.write_text('grammar g;\nstart go;\nmodality speech : words;\nrule go\n  = "a" place:x => x\n'
                      '  | "b" place:x => x\n  | "c" place:y => y;\nrule place = "home";\n', encoding="utf-8")
    module_path = build_grammar(str(source), str(tmp_path / "out")).module
    text = module_path.read_text()
    assert "# g.cold:5, 6\ndef _action_0(m):\n    [x] = m.values\n    return x\n" in text
    assert "# g.cold:7\ndef _action_1(m):\n    [y] = m.values\n    return y\n" in text
    # what no action uses is not imported
    assert "import library as _lib" not in text and "coldrt.cold.meaning" not in text
    assert import_module_file(module_path).parse([Word("c", 0.0), Word("home", 1.0)]).frame == "home"


def test_a_long_list_of_places_is_broken_over_comment_lines(tmp_path):
    alternatives = "".join(f'  | "w{index}" place:x => x\n' for index in range(60))
    source = tmp_path / "g.cold"
    source.write_text('grammar g;\nstart go;\nmodality speech : words;\nrule go\n  = "w" place:x => x\n'
                      f'{alternatives};\nrule place = "home";\n', encoding="utf-8")
    text = build_grammar(str(source), str(tmp_path / "out")).module.read_text()
    comment = text[text.index("# g.cold:5, 6"):text.index("def _action_0(m):")].splitlines()
    assert len(comment) > 1 and all(line.startswith("# ") and len(line) <= python_source.LINE_WIDTH
                                    for line in comment)
    assert " ".join(line[1:].strip() for line in comment) == "g.cold:" + ", ".join(map(str, range(5, 66)))


def test_the_line_limit_is_the_projects():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert python_source.LINE_LIMIT == project["tool"]["ruff"]["line-length"]


def test_bundled_grammars_and_cells_keep_to_the_line_length(modules):
    assert len(modules) == len(GRAMMARS) + len(CELLS) >= 4
    for module in modules:
        long = [(number, len(line)) for number, line in enumerate(module.read_text().splitlines(), 1)
                if len(line) > python_source.LINE_LIMIT]
        assert not long, (module.name, long)


def test_generated_modules_import_only_coldrt_and_the_standard_library(modules):
    for module in modules:
        for node in ast.walk(ast.parse(module.read_text())):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                assert top == "coldrt" or top in sys.stdlib_module_names, (module.name, name)


def test_long_strings_and_long_actions_are_broken_within_the_limit(tmp_path):
    long_text = "a long message " * 20 + "with an end"
    field = "a_rather_long_field_name_for_a_record"
    source = tmp_path / "long.cold"
    source.write_text(
        'grammar long;\nstart go;\nmodality speech : words;\n'
        f'rule go = "go" thing:first_capture_with_a_long_name thing:second_capture_with_a_long_name\n'
        f'  => {{{field}: first_capture_with_a_long_name, {field}_2: second_capture_with_a_long_name,'
        f' {field}_3: "{long_text}", {field}_4: concat([first_capture_with_a_long_name], [1, 2, 3])}};\n'
        'rule thing = "x";\n', encoding="utf-8")
    module_path = build_grammar(str(source), str(tmp_path / "out")).module
    lines = module_path.read_text().splitlines()
    assert max(len(line) for line in lines) <= python_source.LINE_LIMIT
    assert "    return Record((" in lines
    frame = import_module_file(module_path).parse([Word("go", 0.0), Word("x", 1.0), Word("x", 2.0)]).frame
    assert frame == Record.of(**{field: "x", f"{field}_2": "x", f"{field}_3": long_text,
                                 f"{field}_4": ("x", 1, 2, 3)})


@settings(max_examples=150)
@given(st.recursive(st.one_of(st.text(max_size=300), st.integers(), st.none(), st.booleans()),
                    lambda children: st.one_of(st.lists(children, max_size=12).map(tuple),
                                               st.dictionaries(st.text(max_size=90), children, max_size=4)),
                    max_leaves=40),
       st.sampled_from(["", "    ", " " * 16]))
def test_the_literal_writer_keeps_values_exact_and_lines_within_the_limit(value, indent):
    text = python_source.python_literal(value, indent)
    assert ast.literal_eval(text) == value
    assert all(len(line) <= python_source.LINE_LIMIT for line in (indent + text).splitlines())
    assert text.isascii()


def test_a_long_import_is_broken_as_isort_does():
    short = python_source.import_lines([("coldrt.cold.meaning", "Symbol"), ("coldrt.cold.meaning", "Record")])
    assert short == ["from coldrt.cold.meaning import Record, Symbol"]
    names = [f"Name{index:02}" for index in range(20)]
    (broken,) = python_source.import_lines(("coldrt.cold.tables", name) for name in names)
    assert broken.splitlines() == ["from coldrt.cold.tables import (", *(f"    {name}," for name in names), ")"]


@pytest.mark.parametrize("mask", [0o022, 0o002, 0o077])
def test_modules_get_ordinary_permissions(tmp_path, mask):
    previous = os.umask(mask)
    try:
        grammar = build_grammar(str(EXAMPLES / "pick_and_place.cold"), str(tmp_path)).module
        cell = build_cell(str(ROOT / "cells" / "serial.toml"), str(tmp_path)).module
    finally:
        os.umask(previous)
    jsgf = grammar.with_name("pick_and_place.speech.jsgf")  # the speech grammar, beside the module
    for written in (grammar, cell, jsgf):
        assert written.stat().st_mode & 0o777 == 0o666 & ~mask
    assert sorted(path.name for path in tmp_path.iterdir()) == ["pick_and_place.py", "pick_and_place.speech.jsgf",
                                                                "serial.py"]


def test_ruff_finds_nothing_in_generated_modules(modules):
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed")
    done = subprocess.run([ruff, "check", "--isolated", "--no-cache", "--line-length",
                           str(python_source.LINE_LIMIT), *map(str, modules)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
