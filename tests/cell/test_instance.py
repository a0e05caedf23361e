"""The neutral instance format: the shared example loads, round trips, and every mistake is named by
its JSON path and line:col."""

import json
from dataclasses import replace

import pytest
from support.paths import ROOT

from coldrt.cell.cell import Location, LocationKind
from coldrt.cell.domain import DEFAULT_SCHEMAS
from coldrt.cell.instance import (
    instance_from_dict,
    instance_to_dict,
    load_instance,
    path_text,
)
from coldrt.cell.task import Transition
from coldrt.diagnostics import DiagnosticError
from coldrt.sourcetext import locate_json

BENCHMARKS = ROOT / "benchmarks" / "instances"

EXAMPLE = """{
  "name": "par-g2-n6",
  "grippers": 2,
  "handling": 1.0,
  "start": "IN",
  "travel": {"IN": {"OUT": 1.2, "M1": 0.9, "M2": 1.7}, "OUT": {"IN": 1.2, "M1": 0.5, "M2": 1.1},
             "M1": {"IN": 0.9, "OUT": 0.5, "M2": 0.8}, "M2": {"IN": 1.7, "OUT": 1.1, "M1": 0.8}},
  "machines": {"M1": {"process": {"A": 12.0}}, "M2": {"process": {"A": 20.0}}},
  "types": {"A": {"route": [["M1"], ["M2"]], "count": 6}}
}
"""


def write(tmp_path, text: str) -> str:
    path = tmp_path / "instance.json"
    path.write_text(text, encoding="utf-8")
    return str(path)


def errors(tmp_path, text: str) -> list[str]:
    with pytest.raises(DiagnosticError) as raised:
        load_instance(write(tmp_path, text))
    return [f"{d.span.line}:{d.span.col}: {d.message}" for d in raised.value.diagnostics]


def test_the_shared_example_loads(tmp_path):
    cell, task = load_instance(write(tmp_path, EXAMPLE))
    assert cell.name == task.name == "par-g2-n6"
    assert [g.name for g in cell.grippers] == ["g1", "g2"]
    assert [(loc.name, loc.kind) for loc in cell.locations] == [
        ("IN", LocationKind.SOURCE), ("OUT", LocationKind.SINK), ("M1", LocationKind.MACHINE),
        ("M2", LocationKind.MACHINE),
    ]
    assert all(location.pose is None for location in cell.locations)
    assert cell.schemas == DEFAULT_SCHEMAS and cell.start == "IN" and cell.handling == 1.0
    assert cell.travel_time("OUT", "M2") == 1.1 and cell.travel_time("M1", "M1") == 0.0
    assert cell.process_time("M2", "A") == 20.0
    (part_type,) = task.types
    assert [stage.machines for stage in part_type.route] == [("M1",), ("M2",)] and part_type.count == 6
    assert task.groups == ()


def test_round_trip_keeps_everything():
    data = json.loads(EXAMPLE)
    data["types"]["B"] = {"route": [["M2", "M1"]], "count": 2}
    data["machines"]["M1"]["process"]["B"] = 3.0
    data["machines"]["M2"]["process"]["B"] = 4.0
    data["order"] = [["A"], ["B"]]
    data["transition"] = "entered"
    data["grippers"] = ["left", "right"]
    cell, task = instance_from_dict(data)
    assert task.groups == (("A",), ("B",)) and task.transition is Transition.ENTERED
    assert [g.name for g in cell.grippers] == ["left", "right"]
    assert instance_to_dict(cell, task) == data


def test_every_bundled_benchmark_instance_loads_and_round_trips():
    paths = sorted(BENCHMARKS.glob("*.json"))
    assert len(paths) >= 8
    for path in paths:
        data = json.loads(path.read_text(encoding="utf-8"))
        cell, task = load_instance(path)
        assert instance_to_dict(cell, task) == {"start": "IN", **data}, path.name


def test_a_missing_travel_pair_names_the_row(tmp_path):
    text = EXAMPLE.replace('"OUT": {"IN": 1.2, "M1": 0.5, "M2": 1.1}', '"OUT": {"IN": 1.2, "M1": 0.5}')
    assert errors(tmp_path, text) == ["6:63: travel.OUT: missing the travel time from OUT to M2"]


def test_an_unknown_machine_in_a_route_points_at_it(tmp_path):
    text = EXAMPLE.replace('[["M1"], ["M2"]]', '[["M1"], ["M2", "M9"]]')
    assert errors(tmp_path, text) == ["9:44: types.A.route[1][1]: 'M9' is not a machine (machines: M1, M2)"]


def test_a_missing_process_time_names_the_machine(tmp_path):
    text = EXAMPLE.replace('"M2": {"process": {"A": 20.0}}', '"M2": {"process": {}}')
    assert errors(tmp_path, text) == [
        "8:66: machines.M2.process: missing the processing time of type A on M2 (its route uses M2)"
    ]


def test_several_mistakes_are_reported_together(tmp_path):
    text = EXAMPLE.replace('"grippers": 2', '"grippers": true').replace('"handling": 1.0', '"handling": -1')
    text = text.replace('"count": 6', '"count": 6, "colour": "red"')
    assert errors(tmp_path, text) == [
        "3:15: grippers: expected a whole number from 1 to 64, found true",
        "4:15: handling: expected a time in seconds (a number from 0 to 86400), found -1",
        "9:68: types.A.colour: unknown key 'colour' (expected one of: route, count)",
    ]


def test_missing_keys_point_at_the_object_that_lacks_them(tmp_path):
    text = '{\n  "grippers": 1,\n  "types": {"A": {"route": []}}\n}\n'
    assert errors(tmp_path, text) == [
        "1:1: the instance: missing 'handling'",
        "1:1: the instance: missing 'machines'",
        "1:1: the instance: missing 'travel'",
        "3:18: types.A: missing 'count'",
    ]


def test_invalid_json_gives_the_parsers_position(tmp_path):
    assert errors(tmp_path, '{"grippers": 1,\n "handling": }') == ["2:14: not valid JSON: Expecting value"]


def test_names_that_would_clash(tmp_path):
    data = json.loads(EXAMPLE)
    data["types"] = {"A": {"route": [], "count": 11}, "A1": {"route": [], "count": 1}}
    data["machines"]["IN"] = {"process": {}}
    data["order"] = [["A"], ["A", "C"]]
    with pytest.raises(DiagnosticError) as raised:
        instance_from_dict(data, source="made.json")
    assert [d.message for d in raised.value.diagnostics] == [
        "machines.IN: a machine cannot be named 'IN' (IN and OUT are the source and sink)",
        "types.A1: part A11 would be both a A and a A1; rename one of the types",
        "order[1][0]: type A is in two groups",
        "order[1][1]: 'C' is not a part type",
    ]
    assert {str(d.span) for d in raised.value.diagnostics} == {"made.json:1:1"}


def test_a_cell_the_format_cannot_hold_is_refused_not_trimmed(tmp_path):
    cell, task = load_instance(write(tmp_path, EXAMPLE))
    with_buffer = replace(cell, locations=cell.locations + (Location("B1", LocationKind.BUFFER),))
    with pytest.raises(ValueError, match="no buffers"):
        instance_to_dict(with_buffer, task)
    slow_in = replace(cell, locations=(replace(cell.locations[0], handling=3.0),) + cell.locations[1:])
    with pytest.raises(ValueError, match="one handling time"):
        instance_to_dict(slow_in, task)
    with pytest.raises(ValueError, match="default domain"):
        instance_to_dict(replace(cell, schemas=DEFAULT_SCHEMAS[1:]), task)


def test_paths_and_locations():
    assert path_text(("types", "A", "route", 1, 0)) == "types.A.route[1][0]"
    assert path_text(("machines", "M 1")) == 'machines["M 1"]'
    text = '{"a": [1, {"b": 2}], "c": 3}'
    assert text[locate_json(text, ("a", 1, "b")):].startswith("2}")
    assert text[locate_json(text, ("a", 1, "zz")):].startswith('{"b"')
    assert text[locate_json(text, ("c",)):].startswith("3}")
