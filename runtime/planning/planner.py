"""POPStar: plan and schedule a cell's work from the user's landmarks (docs/planner.md, thesis Paper D).

``plan(cell, task)`` grounds the cell's STRIPS schemas against the task (:mod:`coldrt.cell.domain`),
checks that the task can be done at all (:mod:`coldrt.planning.popstar.analysis`), and searches for a
partial-order plan ⟨A, O, L⟩ of minimal makespan (:mod:`coldrt.planning.popstar.search`). The result holds the
plan (steps with the resources they occupy, ordering constraints, causal links), its earliest-start
schedule, and how the search went. Before it is returned, the schedule is checked by the independent
validator (:mod:`coldrt.planning.validate`): a schedule it rejects is a planner bug, raised as
:class:`ScheduleRejected` rather than printed as if it were a plan. The planner obeys whatever schemas
the cell carries: preconditions, add and delete lists and durations all come from them.

Outcomes: a :class:`PlanResult`; :class:`Infeasible` when the task cannot be done (its ``reason`` says
why in the user's terms); :class:`BudgetExhausted` when the node or time budget ran out before any
complete plan was found. With a plan in hand a budget running out just ends the anytime search early:
the best plan so far comes back, with ``stats.stopped == "budget"``. docs/planner.md has the details.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from coldrt.cell.cell import Cell
from coldrt.cell.domain import ground
from coldrt.cell.schedule import MOVE, PROCESS, Schedule
from coldrt.cell.task import Task
from coldrt.collector import collector_paused
from coldrt.planning.popstar import analysis
from coldrt.planning.popstar.compiled import Compiled
from coldrt.planning.popstar.partial_plan import CausalLink, PartialOrderPlan, Step
from coldrt.planning.popstar.search import Search
from coldrt.planning.validate import Violation, validate

__all__ = ["plan", "format_result", "PlanResult", "SearchStats", "Infeasible", "BudgetExhausted", "ScheduleRejected",
           "PartialOrderPlan", "Step", "CausalLink", "DEFAULT_MAX_WIDTH"]

DEFAULT_MAX_WIDTH = 32
"""The widest beam pass the anytime search runs once it holds a plan (when no budget stops it first).
32 keeps tasks of up to ten parts under 2 s and twenty parts under 10 s on a 2-core machine; wider
passes rarely gain more than 1 % (docs/planner.md, Measurements)."""


class Infeasible(Exception):
    """The task cannot be done in this cell. ``kind`` is ``"route"``, ``"unreachable"`` or
    ``"deadlock"`` (see :mod:`coldrt.planning.popstar.analysis`); ``reason`` says why in the user's terms."""

    def __init__(self, kind: str, reason: str):
        self.kind = kind
        self.reason = reason
        super().__init__(reason)


class BudgetExhausted(Exception):
    """The node or time budget ran out before the search found any complete plan."""

    def __init__(self, nodes: int, seconds: float):
        self.nodes = nodes
        self.seconds = seconds
        super().__init__(
            f"the planning budget ran out after {nodes} nodes and {seconds:.2f} s before any complete plan")


class ScheduleRejected(Exception):
    """An internal error: the schedule POPStar found breaks the semantics its validator checks."""

    def __init__(self, violations: tuple[Violation, ...]):
        self.violations = violations
        shown = "; ".join(str(violation) for violation in violations[:3])
        more = f" and {len(violations) - 3} more" if len(violations) > 3 else ""
        super().__init__(f"internal error: the planner's schedule fails its validator: {shown}{more}")


@dataclass(frozen=True)
class SearchStats:
    """How the search went. ``stopped``: ``"exhaustive"`` (a pass cut nothing: the plan is optimal in
    the search space), ``"max-width"`` (the widest pass ran) or ``"budget"``."""

    nodes: int
    seconds: float
    passes: int
    width: int
    stopped: str

    @property
    def optimal(self) -> bool:
        return self.stopped == "exhaustive"


@dataclass(frozen=True)
class PlanResult:
    plan: PartialOrderPlan
    schedule: Schedule
    stats: SearchStats

    @property
    def makespan(self) -> float:
        return self.schedule.makespan


def plan(
    cell: Cell, task: Task, *, max_nodes: int | None = None, max_seconds: float | None = None,
    max_width: int = DEFAULT_MAX_WIDTH,
) -> PlanResult:
    """The best plan POPStar finds for ``task`` in ``cell`` within the budget (None: no limit of that kind)."""
    started = time.monotonic()
    problem = ground(cell, task)
    reason = analysis.route_problem(problem)
    if reason:
        raise Infeasible("route", reason)
    reachable = analysis.relaxed_reachable(problem)
    reason = analysis.unreachable_landmark(problem, reachable)
    if reason:
        raise Infeasible("unreachable", reason)
    compiled = Compiled(problem, reachable)
    with collector_paused():
        outcome = Search(compiled, max_nodes=max_nodes, max_seconds=max_seconds, max_width=max_width).run()
    seconds = time.monotonic() - started
    if outcome.best is None:
        if outcome.out_of_budget:
            raise BudgetExhausted(outcome.nodes, seconds)
        raise Infeasible("deadlock", analysis.deadlock(compiled, outcome.furthest))
    stopped = "budget" if outcome.out_of_budget else "exhaustive" if outcome.exhaustive else "max-width"
    partial_order = outcome.best.plan(compiled)
    schedule = partial_order.schedule()
    violations = validate(cell, task, schedule)
    if violations:
        raise ScheduleRejected(violations)
    return PlanResult(
        plan=partial_order,
        schedule=schedule,
        stats=SearchStats(outcome.nodes, seconds, outcome.passes, outcome.width, stopped),
    )


def format_result(result: PlanResult) -> str:
    """A plan for people: makespan and search statistics, the robot's actions in order with their
    times, then each machine's processing. The planning time is left out: the same plan always
    reads the same."""
    stats = result.stats
    lines = [
        f"makespan {result.makespan:.3f} s",
        f"search: {stats.nodes} nodes, {stats.passes} passes, beam width {stats.width}, "
        f"{'optimal in the search space' if stats.optimal else f'stopped: {stats.stopped}'}",
        "",
        "robot:",
    ]
    for action in result.schedule.robot_actions():
        if action.op == MOVE:
            what = f"{action.origin} -> {action.destination}"
        else:
            by = f" with {action.gripper}" if action.gripper else ""
            what = f"{action.part or ''} at {action.location or ''}{by}"
        lines.append(f"  {action.start:9.3f} - {action.end:9.3f}  {action.op:<7} {what}")
    processes = sorted((a for a in result.schedule.actions if a.op == PROCESS),
                       key=lambda a: (a.location or "", a.start, a.part or ""))
    if processes:
        lines += ["", "machines:"]
        lines += [f"  {a.start:9.3f} - {a.end:9.3f}  {a.location:<8} {a.part}" for a in processes]
    return "\n".join(lines)
