"""Leaves that plan a joint path and then follow it, in one leaf: ``home``, and ``deposit``'s carry.

Phases, one after the other across ticks: plan (``PlanningLeaf``: a check budget per tick, a time
limit on the runtime's clock), then follow the path (the arm's motion, polled). The halt of either
phase cancels the plan or stops the arm.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.motion.arm_motion import DONE, MOVING, motion_outcome
from harvest_bt.behaviours.plan.joint_planner import JobState
from harvest_bt.behaviours.plan.planning import PlanningLeaf, PlanningParams
from harvest_bt.robots.interfaces.arm import MotionState


class PlannedMove(PlanningLeaf):
    """Plan to one of ``goals`` (joint configurations), then follow the path; ``tick_move`` drives it."""

    def begin_move(self, goals: list[np.ndarray], params: PlanningParams, purpose: str,
                   ignore: tuple[int, ...] = ()) -> None:
        self._purpose = purpose
        self._motion: int | None = None
        self.start_plan(goals, params, ignore)

    def tick_move(self) -> Status:
        """RUNNING while planning or moving, SUCCESS on arrival, FAILURE with the reason otherwise."""
        if self._motion is None:
            state = self.poll_plan()
            if state is JobState.RUNNING:
                return Status.RUNNING
            self.emit_plan(self._purpose)
            if state is JobState.FAILED:
                return self.failed(f"{self._purpose}: {self.plan_failure_reason()}")
            self._motion = self.arm.follow_trajectory(self.planned_path())
            return Status.RUNNING
        outcome = motion_outcome(self.arm, self._motion)
        if outcome == DONE:
            return Status.SUCCESS
        if outcome == MOVING:
            return Status.RUNNING
        return self.failed(f"{self._purpose}: the arm could not follow: {outcome}")

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        motion = getattr(self, "_motion", None)
        if new_status == Status.INVALID and motion is not None:
            status = self.arm.status()
            if status.state is MotionState.MOVING and status.motion_id == motion:
                self.arm.stop()
