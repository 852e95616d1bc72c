"""The shared lifecycle of leaves that command one arm motion and poll it until it ends.

``initialise`` sends the command (``start_motion``, a subclass's one job); ``update`` polls the arm's
status every tick: RUNNING while it moves, SUCCESS when it arrived, FAILURE with the arm's reason
(collision, joint limit, unreachable) when it could not follow. A halt stops the arm. Progress is
traced as ``motion`` events at the start, at each quarter and at the end, so a trace shows where a
motion was without a record per tick.
"""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.robots.interfaces.arm import MotionState


MOVING = "moving"
DONE = "done"


def motion_outcome(arm: Any, motion_id: int) -> str:
    """``MOVING``, ``DONE``, or why motion ``motion_id`` did not complete (replaced, stopped, failed)."""
    status = arm.status()
    if status.motion_id != motion_id:
        return f"motion {motion_id} was replaced by another command"
    if status.state is MotionState.MOVING:
        return MOVING
    if status.state is MotionState.SUCCEEDED:
        return DONE
    return status.reason or status.state.value


class ArmMotion(Leaf):
    """Base of the motion leaves; subclasses implement ``start_motion() -> motion id``."""

    requires = ("arm",)

    def bind(self, ctx: Any) -> None:
        self.arm = ctx.driver("arm")

    def start_motion(self) -> int | None:
        """Send the command and return its motion id (None: nothing to do, the leaf succeeds)."""
        raise NotImplementedError

    def initialise(self) -> None:
        self._quarters = 0
        self._started = self.now
        self._error: str | None = None
        try:
            self._motion = self.start_motion()
        except ValueError as exc:  # a command the arm refuses outright (no data, bad target)
            self._motion, self._error = None, str(exc)
        if self._motion is not None:
            self.emit("motion", action="start", kind=self.leaf_name)

    def update(self) -> Status:
        if self._error is not None:
            return self.failed(self._error)
        if self._motion is None:
            return Status.SUCCESS
        outcome = motion_outcome(self.arm, self._motion)
        if outcome == MOVING:
            self._trace_progress(self.arm.progress())
            return Status.RUNNING
        if outcome == DONE:
            self.emit("motion", action="done", kind=self.leaf_name, duration_s=round(self.now - self._started, 4))
            return Status.SUCCESS
        self.emit("motion", action="failed", kind=self.leaf_name, reason=outcome)
        return self.failed(f"the arm could not follow: {outcome}")

    def _trace_progress(self, progress: float) -> None:
        quarters = min(3, int(progress * 4))
        if quarters > self._quarters:
            self._quarters = quarters
            self.emit("motion", action="progress", kind=self.leaf_name, progress=quarters / 4)

    def terminate(self, new_status: Status) -> None:
        # Halted mid-motion: stop the arm where it is. (Called again with INVALID after a normal
        # end; then the arm is no longer moving our motion and nothing happens.)
        motion = getattr(self, "_motion", None)
        if new_status == Status.INVALID and motion is not None:
            status = self.arm.status()
            if status.state is MotionState.MOVING and status.motion_id == motion:
                self.arm.stop()
