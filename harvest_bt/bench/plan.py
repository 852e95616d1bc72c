"""Approach planning: the ``plan_approach`` leaf on seeded queries per crop world, against bare OMPL.

Each query is a fresh seeded scene of the crop's standard scenario with the arm at home and one
ripe fruit (its true centre and size) as the target. The leaf is ticked, without the simulation advancing,
until it finishes; its time is the wall time of those ticks: IK, the approach-line checks, the
collision-copy sync, the time-sliced planning, simplification and bookkeeping. The same query is
then solved by a bare loop in the same process: one IK call for the pre-grasp pose (its goals) and
the bare OMPL + pybullet solve (``behaviours/plan/bare.py``) of the leaf's start, goals and bounds
with the same planner, seed and settings; ``overhead`` is the ratio of the medians.

The collision copy of the world is built once per episode, by its first use (about 40 ms): it is
built before the timing starts.

A target is *reachable* when its pre-grasp pose has an IK solution from which the straight final
approach is free; the success rate counts reachable targets only (unreachable ones are reported).
"""

from __future__ import annotations

import time

import numpy as np
import py_trees
import harvest_bt.sim  # noqa: F401  (imports pybullet without its banner)
import pybullet as p
from py_trees.common import Status

from harvest_bt.behaviours.common.poses import backed_off, facing, horizontal_from
from harvest_bt.behaviours.plan.bare import bare_plan
from harvest_bt.behaviours.plan.joint_planner import FailureReason
from harvest_bt.behaviours.plan.plan_approach import PlanApproach, PlanApproachParams
from harvest_bt.bench.worlds import available
from harvest_bt.context import RunContext, SimClock
from harvest_bt.leaf import Binding

UNREACHABLE = {FailureReason.IK_UNREACHABLE.value, FailureReason.GOAL_IN_COLLISION.value,
               FailureReason.GOAL_OUT_OF_BOUNDS.value}


def _query(robot, target: np.ndarray, radius: float, standoff_m: float, seed: int) -> dict:
    py_trees.blackboard.Blackboard.clear()
    ctx = RunContext(clock=SimClock(0.04), robot=robot, seed=seed)
    leaf = PlanApproach("plan_approach", params=PlanApproachParams(standoff_m=standoff_m),
                        bindings={"target": Binding(key="target"), "trajectory": Binding(key="path")})
    py_trees.blackboard.Blackboard.set("/target", {"position": target.tolist(), "radius": radius})
    leaf.setup(ctx=ctx)
    robot.drivers["arm"].collision_world()  # built once per episode, on its first use: not a plan's cost
    start = time.perf_counter()
    ticks = 0
    while leaf.status in (Status.INVALID, Status.RUNNING):
        for _ in leaf.tick():
            pass
        ticks += 1
        ctx.clock.wait_for_tick(ticks)
    leaf_s = time.perf_counter() - start
    if leaf.status is Status.FAILURE:
        return {"ok": False, "reason": leaf.feedback_message}
    result = leaf.job.result()
    query = leaf.job.query
    arm = robot.drivers["arm"]
    checker = arm.collision_world()
    ik_start = time.perf_counter()
    arm.ik(_pre_grasp(arm, target, leaf.params.standoff_m))  # a bare loop needs its goals too
    ik_s = time.perf_counter() - ik_start
    bare = bare_plan(query.start, query.goals, (query.lower, query.upper), checker.is_valid, leaf.job.settings)
    return {"ok": True, "leaf_ms": leaf_s * 1e3, "bare_ms": (ik_s + bare.total_time_s) * 1e3, "ticks": ticks,
            "length": result.path_length, "bare_solved": bare.solved}


def _pre_grasp(arm, target: np.ndarray, standoff_m: float) -> np.ndarray:
    return backed_off(facing(target, horizontal_from(arm.base[:3, 3], target)), standoff_m)


def _radius(world, body: int) -> float:
    """The fruit's radius: half the largest extent of its collision shape's bounding box."""
    lower, upper = p.getAABB(body, physicsClientId=world.client)
    return float(max(np.subtract(upper, lower))) / 2


def run(quick: bool = False) -> dict:
    scenes = 3 if quick else 50
    crops = {}
    for world_spec in available():
        rows = []
        for seed in range(scenes):
            robot = world_spec.robot(seed)
            try:
                world = robot.backend.scene.world
                for fruit in (f for f in world.fruits if f.ripe):
                    centre = np.array(p.getBasePositionAndOrientation(fruit.body, physicsClientId=world.client)[0])
                    rows.append(_query(robot, centre, _radius(world, fruit.body), world_spec.standoff_m, seed))
            finally:
                robot.close()
        crops[world_spec.crop] = _summary(rows)
    return {"crops": crops}


def _summary(rows: list[dict]) -> dict:
    unreachable = [r for r in rows if not r["ok"] and r["reason"] in UNREACHABLE]
    reachable = [r for r in rows if r not in unreachable]
    solved = [r for r in reachable if r["ok"]]
    leaf = np.array([r["leaf_ms"] for r in solved])
    bare = np.array([r["bare_ms"] for r in solved])
    return {
        "queries": len(rows), "unreachable": len(unreachable),
        "success_rate": round(len(solved) / len(reachable), 4) if reachable else None,
        "median_ms": round(float(np.median(leaf)), 2) if solved else None,
        "p95_ms": round(float(np.percentile(leaf, 95)), 2) if solved else None,
        "bare_median_ms": round(float(np.median(bare)), 2) if solved else None,
        "overhead": round(float(np.median(leaf) / np.median(bare)), 3) if solved else None,
        "path_length_rad_median": round(float(np.median([r["length"] for r in solved])), 3) if solved else None,
        "ticks_median": float(np.median([r["ticks"] for r in solved])) if solved else None,
        "failures": sorted({r["reason"] for r in reachable if not r["ok"]}),
    }
