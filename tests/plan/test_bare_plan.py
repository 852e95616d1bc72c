"""The bare OMPL loop the benchmark divides by, and what a whole process leaves behind at exit."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import textwrap
from pathlib import Path

from harvest_bt.behaviours.plan.bare import bare_plan
from harvest_bt.behaviours.plan.joint_planner import PlannerSettings, plan
from plan_worlds import (
    BOUNDS_2D,
    BOUNDS_6D,
    GOAL_2D,
    GOAL_6D,
    START_2D,
    START_6D,
    caged_goal_2d,
    slab_6d,
    wall_2d,
)

HERE = Path(__file__).resolve().parent


def test_bare_loop_finds_the_same_path_as_the_job():
    """Same planner, settings and seed: both search identically, so the overhead ratio is like for like."""
    for name in ("RRTConnect", "KPIECE1", "BITstar"):
        settings = PlannerSettings(planner=name, seed=2, time_limit=5.0)
        bare = bare_plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), settings)
        job = plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), settings)
        assert bare.solved and job.ok
        assert bare.path == job.path, name
        assert 0.0 < bare.solve_time_s <= bare.total_time_s


def test_bare_loop_takes_several_goals_like_the_job():
    goals = [[0.5, -0.6], [0.6, 0.3]]
    settings = PlannerSettings(seed=4)
    bare = bare_plan(START_2D, goals, BOUNDS_2D, wall_2d, settings)
    assert bare.solved and bare.path == plan(START_2D, goals, BOUNDS_2D, wall_2d, settings).path


def test_bare_loop_reports_unsolvable_queries():
    assert not bare_plan([0.0, 0.0], GOAL_2D, BOUNDS_2D, wall_2d).solved  # start in the wall
    assert not bare_plan(START_2D, [0.6, 3.0], BOUNDS_2D, wall_2d).solved  # goal out of bounds
    caged = bare_plan(START_2D, GOAL_2D, BOUNDS_2D, caged_goal_2d, PlannerSettings(time_limit=0.1))
    assert not caged.solved and caged.path == []


CHILD = textwrap.dedent("""
    import hashlib, json, sys
    sys.path.insert(0, {here!r})
    from harvest_bt.behaviours.plan.joint_planner import PlannerSettings, PlanningJob, plan
    from plan_worlds import BOUNDS_6D, GOAL_6D, START_6D, slab_6d
    result = plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), PlannerSettings(seed=9))
    running = PlanningJob(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(6), PlannerSettings(seed=1, time_limit=60.0))
    running.step(0.01)  # left running at exit, holding its SimpleSetup
    print(json.dumps({{"state": running.state, "path": hashlib.sha256(repr(result.path).encode()).hexdigest()}}))
""")


def test_a_process_gets_the_same_path_and_exits_without_nanobind_leaks():
    child = subprocess.run([sys.executable, "-c", CHILD.format(here=str(HERE))], capture_output=True, text=True,
                           timeout=60)
    assert child.returncode == 0, child.stderr
    assert "leaked" not in child.stderr, child.stderr
    out = json.loads(child.stdout)
    assert out["state"] == "running"
    here = plan(START_6D, GOAL_6D, BOUNDS_6D, slab_6d(2), PlannerSettings(seed=9))
    assert out["path"] == hashlib.sha256(repr(here.path).encode()).hexdigest()
