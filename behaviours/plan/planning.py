"""What every planning leaf shares: its parameters, the planning space, and a deterministic budget.

Planning runs across ticks: each tick a leaf spends at most ``checks_per_tick`` validity checks
(about 30 microseconds each against the sim's collision copy), so a tick never blocks for long and
the number of ticks a plan takes is the same on every machine: the same seed gives the same trace.
The time limit is measured on the runtime's clock, like every other duration in a tree.

The planning space is a window of +-``window_rad`` around the arm's present joints, widened to
hold the goals, inside the joint limits: the UR5's +-2 pi joints make the full space so large that
paths wander through whole turns of a joint.

A start in collision (the arm leans on a fruit it pushed) is fixed as MoveIt's start-state fixing
does: the plan starts from a free state nearby, and ``planned_path`` goes there first.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.plan.joint_planner import (FailureReason, JobState, PlannerSettings, PlanningJob,
                                                      planner_class, within_bounds, wrap_into_bounds)
from harvest_bt.leaf import Leaf

WALL_BACKSTOP = 10.0
"""The planner's wall-clock limit, in multiples of ``time_limit_s``: a solve that never reaches its
check budget (OMPL waiting for a valid goal, say) ends there instead of blocking the tick."""


@dataclass(frozen=True)
class PlanningParams:
    """Planner settings a planning leaf exposes (all optional)."""

    planner: str = "RRTConnect"
    """Any OMPL geometric planner by name (RRTConnect, RRT, KPIECE1, BITstar, ...)."""
    time_limit_s: float = 2.0
    """Give up after this long on the runtime's clock."""
    resolution_rad: float = 0.05
    """Largest joint-space step between two checked states, and the waypoint spacing."""
    simplify: bool = True
    """Shorten and smooth the path found."""
    checks_per_tick: int = 1500
    """Validity checks per tick: the tick's planning budget."""
    window_rad: float = math.pi
    """Plan within +- this of the present joint positions."""
    seed: int | None = None
    """OMPL's seed; None: derived from the run's seed and the number of plans so far."""
    start_fix_rad: float = 0.15
    """When the arm's present joints are invalid in the planning copy (it touches a fruit it pushed,
    say), plan from a valid state within this distance (rad, joint space) and go there first in a
    straight line, as MoveIt's start-state fixing does; 0: fail with 'start in collision'."""
    start_fix_tries: int = 300
    """Random states tried for that, at growing distances up to ``start_fix_rad``."""

    def __post_init__(self) -> None:
        planner_class(self.planner)  # an unknown name is a located error at load time
        if self.time_limit_s <= 0 or self.resolution_rad <= 0 or self.checks_per_tick < 1 or self.window_rad <= 0:
            raise ValueError("time_limit_s, resolution_rad, checks_per_tick and window_rad must be positive")
        if self.start_fix_rad < 0 or self.start_fix_tries < 0:
            raise ValueError("start_fix_rad and start_fix_tries must not be negative")


def planning_bounds(arm: Any, start: np.ndarray, window: float,
                    goals: list[np.ndarray] = ()) -> tuple[list[float], list[float]]:
    """+-``window`` around ``start`` inside the joint limits, widened to hold any goal that no whole
    turn of its joints brings into the window (home after a long path, say)."""
    lower = np.maximum(arm.lower_limits, start - window)
    upper = np.minimum(arm.upper_limits, start + window)
    for goal in goals:
        wrapped = np.array(wrap_into_bounds(goal, lower, upper, near=start))
        if not within_bounds(wrapped, lower, upper):
            wrapped = np.asarray(goal, dtype=float)
        # hold the goal exactly: a goal a rounding error outside OMPL's bounds is an 'Invalid goal'
        # for the planner, which then waits for a valid one until its time runs out
        lower, upper = np.minimum(lower, wrapped), np.maximum(upper, wrapped)
    return lower.tolist(), upper.tolist()


def free_state_near(start: np.ndarray, valid: Callable[[np.ndarray], bool], radius: float, tries: int, seed: int,
                    lower: np.ndarray, upper: np.ndarray) -> np.ndarray | None:
    """A valid state near ``start``: random directions at distances growing to ``radius``, first found."""
    rng = np.random.default_rng(seed)
    for k in range(1, tries + 1):
        direction = rng.normal(size=start.shape)
        q = np.clip(start + direction / np.linalg.norm(direction) * radius * k / tries, lower, upper)
        if valid(q):
            return q
    return None


class PlanningLeaf(Leaf):
    """Base of leaves that plan a joint path: ``start_plan`` once, then ``poll_plan`` every tick."""

    requires = ("arm",)

    def bind(self, ctx: Any) -> None:
        self.arm = ctx.driver("arm")
        self._plans = 0

    def start_plan(self, goals: list[np.ndarray], params: PlanningParams, ignore: tuple[int, ...] = ()) -> None:
        checker = self.arm.collision_world()
        # A joint servoed to its limit can settle a hair beyond it: plan from the limit itself.
        start = np.clip(self.arm.joint_positions(), self.arm.lower_limits, self.arm.upper_limits)
        seed = params.seed if params.seed is not None else self.ctx.seed * 1000 + self._plans
        self._plans += 1
        # The limit that counts is time_limit_s on the runtime's clock (poll_plan); the planner's own
        # wall-clock limit is only a backstop for a solve that stops making validity checks.
        settings = PlannerSettings(planner=params.planner, time_limit=WALL_BACKSTOP * params.time_limit_s,
                                   resolution=params.resolution_rad, simplify=params.simplify, seed=seed)
        self._params = params
        self._plan_started = self.now
        self._timed_out = False
        valid = functools.partial(checker.is_valid, ignore_bodies=ignore)
        self.lead_in: list[list[float]] = []
        if params.start_fix_rad > 0 and not valid(start):
            free = free_state_near(start, valid, params.start_fix_rad, params.start_fix_tries, seed,
                                   self.arm.lower_limits, self.arm.upper_limits)
            if free is not None:
                self.lead_in = [start.tolist()]
                self.emit("start_fixed", moved_rad=round(float(np.linalg.norm(free - start)), 4))
                start = free
        self.job = PlanningJob(start.tolist(), [g.tolist() for g in goals],
                               planning_bounds(self.arm, start, params.window_rad, goals), valid, settings)

    def planned_path(self) -> list[list[float]]:
        """The path found, from where the arm is (through the fixed start, if there was one)."""
        return self.lead_in + self.job.result().path

    def poll_plan(self) -> JobState:
        """Spend this tick's budget; fail the job with 'no path within the time limit' when it ran out."""
        state = self.job.step_checks(self._params.checks_per_tick)
        if state is JobState.RUNNING and self.now - self._plan_started >= self._params.time_limit_s - 1e-9:
            self.job.cancel()
            self._timed_out = True
            return JobState.FAILED
        return state

    def plan_failure_reason(self) -> str:
        if self._timed_out:
            return FailureReason.NO_PATH.value
        reason = self.job.result().reason
        return reason.value if reason is not None else "planning failed"

    def emit_plan(self, purpose: str) -> None:
        result = self.job.result()
        fields: dict[str, Any] = {"purpose": purpose, "planner": result.planner, "seed": result.seed,
                                  "checks": result.checks, "ticks_s": round(self.now - self._plan_started, 4)}
        if result.ok:
            fields.update(waypoints=len(result.path), length_rad=round(result.path_length, 4))
        else:
            fields.update(reason=self.plan_failure_reason(), detail=result.detail)
        self.emit("plan", **fields)

    def cancel_plan(self) -> None:
        job = getattr(self, "job", None)
        if job is not None:
            job.cancel()

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.cancel_plan()
