"""The time-sliced OMPL joint planner on synthetic worlds: paths, failure reasons, slicing, determinism."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from harvest_bt.behaviours.plan.joint_planner import (
    NONDETERMINISTIC_PLANNERS,
    ONE_CALL_PLANNERS,
    PLANNERS,
    SLICE_INVARIANT_PLANNERS,
    FailureReason,
    JobState,
    PlannerSettings,
    PlanningJob,
    UnknownPlannerError,
    plan,
    wrap_into_bounds,
)
from harvest_bt.behaviours.plan.planning import planning_bounds
from plan_worlds import (
    BOUNDS_2D,
    BOUNDS_6D,
    GAP_2D,
    GOAL_2D,
    GOAL_6D,
    START_2D,
    START_6D,
    caged_goal_2d,
    motion_valid,
    path_valid,
    slab_6d,
    wall_2d,
)


RES = PlannerSettings().resolution


def sliced(start, goals, bounds, valid, settings, budget_s):
    """Plan with a job stepped in ``budget_s`` slices until it finishes."""
    job = PlanningJob(start, goals, bounds, valid, settings)
    while not job.done:
        job.step(budget_s)
    return job.result()


# --- paths around obstacles -------------------------------------------------------------------------


def test_2d_path_goes_through_the_gap_around_the_wall():
    assert not motion_valid(wall_2d, START_2D, GOAL_2D, step=0.01)  # the straight line collides
    settings = PlannerSettings(seed=1, resolution=0.01)
    result = plan(START_2D, GOAL_2D, BOUNDS_2D, wall_2d, settings)
    assert result.state is JobState.SUCCEEDED and result.reason is None
    assert result.path[0] == START_2D and result.path[-1] == pytest.approx(GOAL_2D)
    assert path_valid(wall_2d, result.path, step=0.01)
    crossing = [q for q in result.path if abs(q[0]) < 0.1]
    assert crossing and all(GAP_2D[0] < q[1] < GAP_2D[1] for q in crossing)
    assert result.path_length > math.dist(START_2D, GOAL_2D)
    assert result.path_length == pytest.approx(sum(math.dist(a, b) for a, b in zip(result.path, result.path[1:])))


def test_waypoints_are_at_most_one_resolution_apart():
    for resolution in (0.05, 0.01):
        result = plan(START_2D, GOAL_2D, BOUNDS_2D, wall_2d, PlannerSettings(seed=2, resolution=resolution))
        gaps = [math.dist(a, b) for a, b in zip(result.path, result.path[1:])]
        assert max(gaps) <= resolution + 1e-9
    coarse = plan(START_2D, GOAL_2D, BOUNDS_2D, wall_2d, PlannerSettings(seed=2, interpolate=False))
    assert 3 <= len(coarse.path) < 10  # vertices only: start, a few corners, goal


def test_6d_path_threads_the_window():
    valid = slab_6d(2)
    assert not motion_valid(valid, START_6D, GOAL_6D, step=0.01)
    result = plan(START_6D, GOAL_6D, BOUNDS_6D, valid, PlannerSettings(seed=0))
    assert result.ok
    assert path_valid(valid, result.path, step=PlannerSettings().resolution)
    assert all(isinstance(v, float) for q in result.path for v in q)


def test_without_simplification_the_path_is_longer_but_valid():
    raw = plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), PlannerSettings(seed=4, simplify=False))
    simple = plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), PlannerSettings(seed=4, simplify=True))
    assert raw.ok and simple.ok
    assert path_valid(slab_6d(2), raw.path, step=PlannerSettings().resolution)
    assert simple.path_length < raw.path_length


def test_a_path_still_a_detour_after_the_cheap_passes_is_simplified_again(monkeypatch):
    """Through the wall's gap the shortest path is about 1.6 (the straight line 1.2); vertex reduction and
    partial shortcuts left 1.7-2.3, and the second pass (simplifyMax, for paths over 1.5 times the straight
    distance) brings every seed's path to within 10 % of the shortest."""
    def lengths():
        return [plan(START_2D, GOAL_2D, BOUNDS_2D, wall_2d, PlannerSettings(seed=s)).path_length for s in range(8)]

    with_second_pass = lengths()
    monkeypatch.setattr("harvest_bt.behaviours.plan.joint_planner.DETOUR_RATIO", math.inf)
    cheap_only = lengths()
    assert all(a <= b + 1e-9 for a, b in zip(with_second_pass, cheap_only))
    assert max(with_second_pass) < 1.8 < max(cheap_only)
    assert sum(with_second_pass) < 0.9 * sum(cheap_only)


# --- failure reasons --------------------------------------------------------------------------------


def test_reason_strings_are_the_ones_the_issue_names():
    assert FailureReason.IK_UNREACHABLE == "IK unreachable"
    assert FailureReason.START_IN_COLLISION == "start in collision"
    assert FailureReason.GOAL_IN_COLLISION == "goal in collision"
    assert FailureReason.GOAL_OUT_OF_BOUNDS == "goal out of bounds"
    assert FailureReason.NO_PATH == "no path within the time limit"
    assert len({r.value for r in FailureReason}) == len(FailureReason)


@pytest.mark.parametrize("start, goals, reason", [
    ([-0.6, 1.5], GOAL_2D, FailureReason.START_OUT_OF_BOUNDS),
    ([0.0, 0.0], GOAL_2D, FailureReason.START_IN_COLLISION),
    (START_2D, [0.0, -0.5], FailureReason.GOAL_IN_COLLISION),
    (START_2D, [[0.0, -0.5], [0.05, 0.2]], FailureReason.GOAL_IN_COLLISION),  # every goal invalid
    (START_2D, [[0.0, 0.0], [0.6, 3.0]], FailureReason.GOAL_IN_COLLISION),  # one in collision, one out
    (START_2D, [0.6, 3.0], FailureReason.GOAL_OUT_OF_BOUNDS),  # 3 - 2 pi = -3.28: no turn fixes it
    (START_2D, [[0.6, 3.0], [-2.5, 0.0]], FailureReason.GOAL_OUT_OF_BOUNDS),
], ids=["start-oob", "start-collides", "goal-collides", "all-goals-collide", "collide-and-oob", "goal-oob",
        "all-goals-oob"])
def test_query_failures_are_reported_before_planning(start, goals, reason):
    job = PlanningJob(start, goals, BOUNDS_2D, wall_2d, PlannerSettings(time_limit=30.0))
    assert job.done and job.state is JobState.FAILED  # no step needed: the constructor pre-checks
    result = job.result()
    assert result.reason is reason and result.slices == 0 and result.path == []
    assert job.step(1.0) is JobState.FAILED and job.result().slices == 0


def test_unreachable_goal_fails_with_no_path_at_the_time_limit():
    assert caged_goal_2d(GOAL_2D)  # the goal itself is free, only enclosed
    job = PlanningJob(START_2D, GOAL_2D, BOUNDS_2D, caged_goal_2d, PlannerSettings(time_limit=0.2))
    while not job.done:
        job.step(0.05)
    result = job.result()
    assert result.reason is FailureReason.NO_PATH and result.path == []
    assert result.slices >= 2 and job.remaining_s < 1e-3  # the whole limit was used


def test_cancel_stops_a_running_job():
    job = PlanningJob(START_2D, GOAL_2D, BOUNDS_2D, caged_goal_2d, PlannerSettings(time_limit=5.0))
    assert job.step(0.01) is JobState.RUNNING
    job.cancel()
    assert job.state is JobState.FAILED and job.result().reason is FailureReason.CANCELLED
    slices = job.result().slices
    assert job.step(1.0) is JobState.FAILED and job.result().slices == slices


def test_an_exception_in_the_validity_check_propagates():
    calls = []

    def broken(q):
        calls.append(q)
        if len(calls) > 3:  # the pre-checks pass, planning raises
            raise ValueError("collision world gone")
        return True

    job = PlanningJob(START_2D, GOAL_2D, BOUNDS_2D, broken, PlannerSettings())
    with pytest.raises(ValueError, match="collision world gone"):
        job.step(1.0)


# --- goals: wrapping and several at once ------------------------------------------------------------


def test_wrap_into_bounds_moves_only_what_a_whole_turn_fixes():
    lower, upper = [-math.pi, -1.0, 0.0], [math.pi, 1.0, 2 * math.pi]
    assert wrap_into_bounds([3.5, 0.5, 1.0], lower, upper) == pytest.approx([3.5 - 2 * math.pi, 0.5, 1.0])
    assert wrap_into_bounds([-4.0, 3.0, -0.5], lower, upper) == pytest.approx(
        [-4.0 + 2 * math.pi, 3.0, -0.5 + 2 * math.pi])  # 3.0: no turn lands in [-1, 1]
    wide_lo, wide_hi = [-2 * math.pi], [2 * math.pi]
    assert wrap_into_bounds([7.0], wide_lo, wide_hi, near=[-6.0]) == pytest.approx([7.0 - 4 * math.pi])
    assert wrap_into_bounds([7.0], wide_lo, wide_hi, near=[1.0]) == pytest.approx([7.0 - 2 * math.pi])


def test_goal_beyond_a_turn_is_wrapped_and_reached():
    bounds = ([-math.pi, -math.pi], [math.pi, math.pi])
    goal = [0.6 + 2 * math.pi, 0.0]
    result = plan(START_2D, goal, bounds, wall_2d, PlannerSettings(seed=0))
    assert result.ok and result.goal == pytest.approx(GOAL_2D) and result.goal_index == 0
    assert result.path[-1] == pytest.approx(GOAL_2D)


def test_several_goals_skip_the_bad_ones_and_report_which_was_reached():
    goals = [[0.0, -0.5], [0.6, 3.0], [0.5, -0.6]]  # in collision, out of bounds, fine
    result = plan(START_2D, goals, BOUNDS_2D, wall_2d, PlannerSettings(seed=3))
    assert result.ok and result.goal_index == 2
    assert result.path[-1] == pytest.approx(goals[2]) and path_valid(wall_2d, result.path, step=RES)


def test_several_goals_reach_the_reachable_one_when_the_first_is_caged():
    goals = [GOAL_2D, [0.6, -0.7]]  # both valid; the first is enclosed by a ring
    result = plan(START_2D, goals, BOUNDS_2D, caged_goal_2d, PlannerSettings(seed=0, time_limit=5.0))
    assert result.ok and result.goal_index == 1
    assert result.path[-1] == pytest.approx(goals[1]) and path_valid(caged_goal_2d, result.path, step=RES)


# --- planner selection ------------------------------------------------------------------------------


def test_the_planner_list_is_what_ompl_2_exposes():
    assert set(PLANNERS) == {"RRT", "RRTConnect", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar",
                             "PRM", "PRMstar", "FMT", "BFMT", "KPIECE1", "BKPIECE1", "LBKPIECE1"}
    assert SLICE_INVARIANT_PLANNERS | ONE_CALL_PLANNERS | NONDETERMINISTIC_PLANNERS <= set(PLANNERS)


@pytest.mark.parametrize("name", PLANNERS)
def test_every_planner_is_selectable_by_name_and_solves_the_wall(name):
    result = plan(START_2D, GOAL_2D, BOUNDS_2D, wall_2d, PlannerSettings(planner=name, seed=0, time_limit=5.0))
    assert result.ok and result.planner == name, result.detail
    assert path_valid(wall_2d, result.path, step=RES)


def test_an_unknown_planner_name_lists_the_available_ones():
    with pytest.raises(UnknownPlannerError) as raised:
        PlannerSettings(planner="LazyPRM")
    message = str(raised.value)
    assert "LazyPRM" in message and all(name in message for name in PLANNERS)
    assert isinstance(raised.value, ValueError)


@pytest.mark.parametrize("field, value", [("time_limit", 0.0), ("resolution", -0.1), ("seed", -1), ("seed", 1.5)])
def test_bad_settings_are_rejected(field, value):
    with pytest.raises(ValueError):
        PlannerSettings(**{field: value})


def test_optimising_needs_an_optimising_planner():
    with pytest.raises(ValueError, match="optimising planner"):
        PlannerSettings(planner="RRTConnect", optimize=True)
    assert PlannerSettings(planner="BITstar", optimize=True).optimize


def test_optimising_planner_stops_at_the_first_solution_unless_asked_to_optimise():
    first = PlanningJob(START_2D, GOAL_2D, BOUNDS_2D, wall_2d, PlannerSettings(planner="RRTstar", time_limit=10.0))
    first.step(10.0)
    assert first.state is JobState.SUCCEEDED and first.remaining_s > 5.0  # not the whole budget
    best = PlanningJob(START_2D, GOAL_2D, BOUNDS_2D, wall_2d,
                       PlannerSettings(planner="RRTstar", time_limit=0.3, optimize=True))
    while not best.done:
        best.step(0.1)
    assert best.state is JobState.SUCCEEDED and best.remaining_s < 1e-3  # it used the budget...
    assert best.result().path_length <= first.result().path_length + 1e-9  # ...to do no worse


# --- time slicing and determinism -------------------------------------------------------------------

SLICED_CASES = [("RRTConnect", 1), ("RRT", 0), ("RRTstar", 4), ("KPIECE1", 4), ("BITstar", 0),
                ("InformedRRTstar", 3), ("SORRTstar", 3)]
"""Planner and seed pairs that take tens of milliseconds on ``slab_6d(3)``: many 1 ms slices."""


@pytest.mark.parametrize("name, seed", SLICED_CASES)
def test_slicing_gives_the_one_shot_path(name, seed):
    assert name in SLICE_INVARIANT_PLANNERS
    valid, settings = slab_6d(3), PlannerSettings(planner=name, seed=seed, time_limit=10.0)
    one_shot = plan(START_6D, GOAL_6D, BOUNDS_6D, valid, settings)
    in_slices = sliced(START_6D, GOAL_6D, BOUNDS_6D, valid, settings, budget_s=0.001)
    assert one_shot.ok and in_slices.ok
    assert in_slices.slices > 1 and one_shot.slices == 1
    assert in_slices.path == one_shot.path


@pytest.mark.parametrize("name", sorted(set(PLANNERS) - NONDETERMINISTIC_PLANNERS))
def test_same_seed_same_path(name):
    settings = PlannerSettings(planner=name, seed=0, time_limit=5.0)  # 0: OMPL would reject it
    runs = [plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), settings) for _ in range(2)]
    assert runs[0].ok and runs[0].path == runs[1].path


def test_different_seeds_explore_differently():
    paths = {tuple(map(tuple, plan(START_2D, GOAL_2D, BOUNDS_2D, wall_2d,
                                   PlannerSettings(seed=seed, simplify=False)).path)) for seed in range(4)}
    assert len(paths) > 1


def test_interleaved_jobs_do_not_disturb_each_other():
    """Two jobs stepped alternately (two leaves planning at once) give their solo paths."""
    settings_a = PlannerSettings(seed=1, time_limit=10.0)
    settings_b = PlannerSettings(seed=5, time_limit=10.0)
    solo_a = plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(3), settings_a)
    solo_b = plan(GOAL_6D, START_6D, BOUNDS_6D, slab_6d(3), settings_b)
    job_a = PlanningJob(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(3), settings_a)
    job_b = PlanningJob(GOAL_6D, START_6D, BOUNDS_6D, slab_6d(3), settings_b)
    while not (job_a.done and job_b.done):
        job_a.step(0.001)
        job_b.step(0.001)
    assert job_a.result().path == solo_a.path and job_b.result().path == solo_b.path
    assert job_a.result().slices > 1 or job_b.result().slices > 1


def test_planning_bounds_hold_a_goal_a_rounding_error_outside_the_window():
    """A window of +-pi about a start of pi/2 ends at -1.57079632679489, a hair above a home joint at -pi/2:
    OMPL would call that goal invalid and wait for a valid one until its time ran out."""
    arm = SimpleNamespace(lower_limits=[-2 * math.pi] * 6, upper_limits=[2 * math.pi] * 6)
    start = [0.0, 0.0, 0.0, 0.0, 1.5707963267949014, 0.0]
    home = [0.0, 0.0, 0.0, 0.0, -math.pi / 2, 0.0]
    lower, upper = planning_bounds(arm, np.array(start), math.pi, [np.array(home)])
    assert lower[4] <= -math.pi / 2 <= upper[4]
    result = plan(start, [home], (lower, upper), lambda q: True, PlannerSettings(time_limit=1.0, seed=1))
    assert result.ok, result.reason
