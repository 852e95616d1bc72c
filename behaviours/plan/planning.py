"""What every planning leaf shares: its parameters, the planning space, and a deterministic budget.

Planning runs across ticks: each tick a leaf spends at most ``checks_per_tick`` validity checks
(about 30 microseconds each against the sim's collision copy), so a tick never blocks for long and
the number of ticks a plan takes is the same on every machine: the same seed gives the same trace.
The time limit is measured on the runtime's clock, like every other duration in a tree.

The planning space is a window of +-``window_rad`` around the arm's present joints, widened to
hold the goals, inside the joint limits: the UR5's +-2 pi joints make the full space so large that
paths wander through whole turns of a joint.
"""

from __future__ import annotations

import math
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

    def __post_init__(self) -> None:
        planner_class(self.planner)  # an unknown name is a located error at load time
        if self.time_limit_s <= 0 or self.resolution_rad <= 0 or self.checks_per_tick < 1 or self.window_rad <= 0:
            raise ValueError("time_limit_s, resolution_rad, checks_per_tick and window_rad must be positive")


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
        self.job = PlanningJob(start.tolist(), [g.tolist() for g in goals],
                               planning_bounds(self.arm, start, params.window_rad, goals),
                               lambda q: checker.is_valid(q, ignore), settings)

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
