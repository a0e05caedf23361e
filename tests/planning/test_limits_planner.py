"""The planner never hands out a schedule its own validator rejects (issue 18): extreme but legal times
plan and validate, and a rejected schedule is an internal error, not a printed plan."""

import pytest
from support.planner_cells import instance

from coldrt.limits import MAX_SECONDS
from coldrt.planning import planner
from coldrt.planning.validate import Violation, validate


def test_the_longest_legal_times_give_a_schedule_the_validator_accepts():
    cell, task = instance({"M1": {"A": MAX_SECONDS, "B": 0.001}, "M2": {"A": MAX_SECONDS * 0.999}},
                          {"A": ([["M1", "M2"]], 3), "B": ([["M1"]], 2)},
                          grippers=2, handling=MAX_SECONDS, travel=lambda a, b: MAX_SECONDS / (1 + len(a + b)))
    result = planner.plan(cell, task)
    assert validate(cell, task, result.schedule) == ()
    assert result.makespan > MAX_SECONDS * 10


def test_times_at_the_other_end_plan_too():
    cell, task = instance({"M1": {"A": 1e-9}}, {"A": ([["M1"]], 4)}, handling=0.0, travel=1e-9)
    assert validate(cell, task, planner.plan(cell, task).schedule) == ()


def test_a_schedule_the_validator_rejects_is_raised_as_an_internal_error(monkeypatch):
    cell, task = instance({"M1": {"A": 2.0}}, {"A": ([["M1"]], 1)})
    rejection = Violation("makespan", "the makespan is not the last action's end")
    monkeypatch.setattr(planner, "validate", lambda *_: (rejection,))
    with pytest.raises(planner.ScheduleRejected, match="internal error: the planner's schedule fails its "
                                                       "validator: .*the makespan is not the last action's end"):
        planner.plan(cell, task)
