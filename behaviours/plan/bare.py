"""The bare OMPL + validity loop: the reference the ``bench plan`` overhead ratio divides by.

``bare_plan`` is the least code that solves the same query with the same planner and settings as
``PlanningJob``: seed, one ``SimpleSetup``, one ``solve`` of the time limit (the same ``solve``
helper: a plain ``ss.solve(time_limit)`` except for the one-call planners), the same simplification and
interpolation, waypoints as lists. It has no time slicing, no goal wrapping and no pre-checks
beyond the ones OMPL itself needs to return quickly (start and goal in bounds and valid), so
``leaf time / bare time`` measures what the framework adds. It builds the problem with the same
``build_setup`` (one goal: ``setStartAndGoalStates``; several: ``ob.GoalStates``), so for the same
seed both search identically and return the same path.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from harvest_bt.behaviours.plan.joint_planner import (
    Bounds,
    PlannerSettings,
    Query,
    Validity,
    build_setup,
    extract_path,
    goal_list,
    seed_ompl,
    solve,
    within_bounds,
)


@dataclass(frozen=True)
class BareResult:
    """``solved`` (an exact solution), its waypoints, the solve time and the total time (seconds)."""

    solved: bool
    path: list[list[float]] = field(default_factory=list)
    solve_time_s: float = 0.0
    total_time_s: float = 0.0
    status: str = ""


def bare_plan(start: Sequence[float], goal: Sequence[float] | Sequence[Sequence[float]], bounds: Bounds,
              valid: Validity, settings: PlannerSettings = PlannerSettings()) -> BareResult:
    """Solve one query in a single ``ss.solve(settings.time_limit)`` call (see the module docstring)."""
    t0 = time.perf_counter()
    dim = len(start)
    goals = goal_list(goal, dim)
    lower, upper = list(bounds[0]), list(bounds[1])
    for q in [list(start), *goals]:
        if not within_bounds(q, lower, upper) or not valid(q):
            return BareResult(False, status="invalid start or goal", total_time_s=time.perf_counter() - t0)
    query = Query([float(v) for v in start], goals, list(range(len(goals))), lower, upper)
    seed_ompl(settings.seed)
    ss = build_setup(query, lambda state: valid(state[0:dim]), settings)
    t1 = time.perf_counter()
    status = solve(ss, settings.time_limit, settings)
    solve_time = time.perf_counter() - t1
    path = extract_path(ss, settings)[0] if ss.haveExactSolutionPath() else []
    del ss
    return BareResult(bool(path), path, solve_time, time.perf_counter() - t0, status.asString())
