"""PDDL export: unified-planning's PDDL reader accepts it, it follows the cell's schemas, names become
distinct PDDL identifiers, the text is deterministic, and a temporal planner's plan read back from it
passes the schedule validator."""

import json
import re
from dataclasses import replace

import pytest
from click.testing import CliRunner
from support.paths import ROOT

from coldc.commands.cli import main
from coldc.export.pddl import PddlNames, PlanStep, export_pddl, read_plan
from coldrt.cell.instance import instance_from_dict, load_instance
from coldrt.cell.strips import Atom
from coldrt.planning.validate import validate

INSTANCES = ROOT / "benchmarks" / "instances"


def reader():
    pytest.importorskip("unified_planning")
    from unified_planning.io import PDDLReader

    return PDDLReader()


def parse(export, tmp_path):
    domain, problem = export.write(tmp_path)
    return reader().parse_problem(str(domain), str(problem))


def small(name: str, count: int = 1):
    data = json.loads((INSTANCES / f"{name}.json").read_text())
    for spec in data["types"].values():
        spec["count"] = count
    return instance_from_dict(data)


@pytest.mark.parametrize("name", ["serial-g2-n6", "ordered3-g2-n9", "entered3-g2-n9"])
def test_unified_planning_reads_the_export(name, tmp_path):
    cell, task = load_instance(INSTANCES / f"{name}.json")
    parsed = parse(export_pddl(cell, task), tmp_path)
    assert sorted(a.name for a in parsed.actions) == sorted(s.name for s in cell.schemas)
    assert len(parsed.goals[0].args if parsed.goals[0].is_and() else parsed.goals) == sum(t.count for t in task.types)
    parts = [o.name for o in parsed.all_objects if o.type.name == "part"]
    assert sorted(parts) == sorted(part.lower() for part, _ in task.parts())


def test_the_export_is_deterministic():
    cell, task = load_instance(INSTANCES / "mixed3-g2-n9.json")
    first, second = export_pddl(cell, task), export_pddl(*load_instance(INSTANCES / "mixed3-g2-n9.json"))
    assert (first.domain, first.problem) == (second.domain, second.problem)


def test_order_becomes_waits_for_facts_and_a_gate_on_pick():
    cell, task = small("ordered2-g2-n6", count=2)
    export = export_pddl(cell, task)
    assert "(waits_for b1 a1)" in export.problem and "(waits_for b2 a2)" in export.problem
    assert "(waits_for a1" not in export.problem
    pick = export.domain.split("(:durative-action pick")[1].split("(:durative-action")[0]
    assert "(imply (waits_for ?p ?waiting_for) (delivered ?waiting_for))" in pick
    entered = export_pddl(*small("entered3-g2-n9"))
    assert "(imply (waits_for ?p ?waiting_for) (entered ?waiting_for))" in entered.domain


def test_a_users_schema_change_carries_over(tmp_path):
    cell, task = small("serial-g2-n6")
    load = next(s for s in cell.schemas if s.name == "load")
    reserved = replace(load, pre=load.pre + (Atom("may_use", ("?g", "?m")),))
    cell = replace(
        cell,
        schemas=tuple(reserved if s is load else s for s in cell.schemas),
        facts=(Atom("may_use", ("g1", "M1")), Atom("may_use", ("g2", "M2"))),
    )
    export = export_pddl(cell, task)
    load_text = export.domain.split("(:durative-action load")[1].split("(:durative-action")[0]
    assert "(at start (may_use ?g ?m))" in load_text
    assert "(may_use g1 m1)" in export.problem and "(may_use g2 m2)" in export.problem
    assert "(may_use ?a0 - gripper ?a1 - location)" in export.domain
    parse(export, tmp_path)


def test_hostile_names_become_distinct_identifiers(tmp_path):
    data = json.loads((INSTANCES / "serial-g1-n4.json").read_text())
    rename = {"M1": "Lathe #1", "M2": "lathe_1"}
    text = json.dumps(data)
    for old, new in rename.items():
        text = text.replace(f'"{old}"', json.dumps(new))
    data = json.loads(text)
    data["grippers"] = ["and", "at"]
    data["types"] = {"a": data["types"]["A"], "A": {"route": [], "count": 1}}
    data["machines"]["Lathe #1"]["process"]["a"] = 8.0
    data["machines"]["lathe_1"]["process"]["a"] = 12.0
    cell, task = instance_from_dict(data)
    export = export_pddl(cell, task)
    identifiers = set(export.original)
    assert all(re.fullmatch(r"[a-z][a-z0-9_]*", identifier) for identifier in identifiers)
    originals = [export.original[i] for i in identifiers]
    for name in ["Lathe #1", "lathe_1", "and", "at", "a1", "A1"]:
        assert name in originals
    parsed = parse(export, tmp_path)
    assert len({o.name for o in parsed.all_objects}) == len(list(parsed.all_objects))


def test_name_table_keeps_spaces_apart_and_reserved_words_out():
    names = PddlNames()
    assert names("machine", "type") == "machine" and names("machine", "predicate") == "machine_2"
    assert names("At") == "at_" and names("9 lives") == "n_9_lives"
    assert names("M-1") == "m_1" and names("m_1") == "m_1_2"
    assert names("machine", "type") == "machine"


def test_the_cli_writes_both_files(tmp_path):
    result = CliRunner().invoke(main, ["export", "pddl", "--instance", str(INSTANCES / "serial-g1-n4.json"),
                                       "-o", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "domain.pddl").read_text().startswith("; generated by coldc")
    assert "(:goal (and" in (tmp_path / "out" / "problem.pddl").read_text()


def test_the_cli_reports_instance_mistakes_with_their_place(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{\n  "grippers": 0\n}\n')
    result = CliRunner().invoke(main, ["export", "pddl", "--instance", str(bad), "-o", str(tmp_path / "out")])
    assert result.exit_code == 1
    assert f"{bad}:2:15: error: grippers: expected a whole number from 1 to 64, found 0" in result.output
    assert not (tmp_path / "out").exists()


def test_a_temporal_planners_plan_reads_back_as_a_valid_schedule(tmp_path):
    pytest.importorskip("up_tamer")
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    get_environment().credits_stream = None
    cell, task = small("serial-g2-n6")
    export = export_pddl(cell, task)
    parsed = parse(export, tmp_path)
    with pytest.warns(UserWarning), OneshotPlanner(name="tamer") as planner:
        plan = planner.solve(parsed).plan
    steps = [PlanStep(float(start), a.action.name, tuple(str(p) for p in a.actual_parameters), float(duration))
             for start, a, duration in plan.timed_actions]
    schedule = read_plan(export, steps)
    assert validate(cell, task, schedule) == ()
    assert [a.op for a in schedule.robot_actions()] == [
        "pick", "move", "load", "unload", "move", "load", "unload", "move", "drop"
    ]


def test_a_users_predicate_never_merges_with_the_exports_own(tmp_path):
    cell, task = small("serial-g2-n6")
    load = next(s for s in cell.schemas if s.name == "load")
    clashing = replace(load, pre=load.pre + (Atom("robot_free", ("?g",)),))
    cell = replace(cell, schemas=tuple(clashing if s is load else s for s in cell.schemas),
                   facts=(Atom("robot_free", ("g1",)),))
    export = export_pddl(cell, task)
    load_text = export.domain.split("(:durative-action load")[1].split("(:durative-action")[0]
    assert "(at start (robot_free))" in load_text and "(at start (robot_free_2 ?g))" in load_text
    assert "(robot_free_2 g1)" in export.problem
    parse(export, tmp_path)
