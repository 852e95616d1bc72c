"""``twist_detach``: detach the fruit by technique B (bend the stem with a wrist rotation, then
retract) or technique A (straight pull), checking on the PPS that the fruit stays in the grip.

Reference: seeds/000_55cf54c4477cfe0b.txt, section 2.2 and Table I (technique A, pure tension:
mean 13.94 N; technique B, bend the stem towards the sepal then retract: mean 3.17 N), section 3.2
(action 3: "rotate the wrist of the robot at the correct angle and retract") and Fig. 8.

Reading: the tool rotates by ``angle_deg`` about one of its own axes through the TCP (the grasp
centre, so the fruit turns about its centre and the stem bends at the calyx): ``pitch`` is tool y
(with the tool's x up, as ``facing`` poses give, a positive pitch turns the approach axis up and
the fruit's top towards the robot, bending the stem over the sepal), ``roll`` is tool z (the
approach axis: a twist, for apples), ``yaw`` is tool x. Then it retracts ``retract_m`` along the
tool's -z as it is after the rotation (``retract_frame: tool``; after a 90 deg pitch that is a
pull straight down, away from the stem's hanging point, the Table I technique B motion), along
the approach axis as it was before (``start``), or straight down (``down``). Technique A skips the
rotation; its Table I meaning, pure tension along the stem, is ``retract_frame: down`` for a hanging
fruit (retracting horizontally, ``tool``, swings the stem and bends it 25-35 deg in the sim).

The leaf never reads the simulator: whether the stem broke is the world's ``detach`` event, not
the leaf's business; the leaf checks only that the PPS still feels the fruit (F_eq, eq. 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from py_trees.common import Status

from harvest_bt.behaviours.motion.arm_motion import DONE, MOVING, motion_outcome
from harvest_bt.behaviours.grasp.tactile import FrameReader
from harvest_bt.behaviours.regulate.pps_forces import equivalent_force
from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf

AXES = {"yaw": (1.0, 0.0, 0.0), "pitch": (0.0, 1.0, 0.0), "roll": (0.0, 0.0, 1.0)}
"""Tool-frame rotation axes (tool z is the approach axis)."""


@dataclass(frozen=True)
class TwistDetachParams:
    technique: Literal["A", "B"] = "B"
    """B: rotate, then retract (Table I: about 3.2 N); A: retract only (pure tension, about 14 N)."""
    axis: Literal["pitch", "roll", "yaw"] = "pitch"
    """Tool axis of the rotation: pitch (tool y) for strawberries, roll (tool z) for a twist."""
    angle_deg: float = 90.0
    """Rotation angle (signed, right-handed about the axis)."""
    speed_deg_s: float = 90.0
    """Rotation speed."""
    retract_m: float = 0.06
    """Retraction distance (m)."""
    retract_speed_m_s: float = 0.05
    """Retraction speed (m/s)."""
    retract_frame: Literal["tool", "start", "down"] = "tool"
    """Retract along the tool's -z after the rotation (tool), as it was before it (start), or straight
    down (down: away from the hanging point of a fruit on a stem, the pure pull of technique A)."""
    hold_n: float = 1.0
    """F_eq (N) below which the fruit has left the grip."""
    lost_frames: int = 3
    """Consecutive frames below ``hold_n`` that count as a lost grip (one noisy frame does not)."""

    def __post_init__(self) -> None:
        if self.speed_deg_s <= 0 or self.retract_speed_m_s <= 0 or self.retract_m < 0 or self.lost_frames < 1:
            raise ValueError("speeds must be positive, retract_m not negative and lost_frames at least 1")


@register_leaf("twist_detach")
class TwistDetach(Leaf):
    """Rotates the wrist (technique B) and retracts, watching the grip on the PPS.

    Events: ``detach_motion`` {technique, axis, angle_deg, retract_m, phase: start} when it begins and
    {phase: done, F_eq} or {phase: failed, reason} when it ends.

    Returns:
        RUNNING while the arm rotates or retracts.
        SUCCESS when the retraction completed with the fruit still in the grip (F_eq >= ``hold_n``).
        FAILURE with a reason: the grip was lost (F_eq below ``hold_n`` for ``lost_frames`` frames,
            or at the end of the motion), or the arm could not rotate or retract.
        A halt stops the arm.
    """

    Params = TwistDetachParams
    requires = ("arm", "tactile")

    def bind(self, ctx: Any) -> None:
        self.arm = ctx.driver("arm")
        self.frames = FrameReader(ctx.driver("tactile"))
        self._motion: int | None = None

    def initialise(self) -> None:
        prm = self.params
        self.frames.reset()
        self._low = 0
        self.f_eq: float | None = None
        self._start_axis = self.arm.tool_pose()[:3, 2].copy()
        self.emit("detach_motion", technique=prm.technique, axis=prm.axis, angle_deg=prm.angle_deg,
                  retract_m=prm.retract_m, phase="start")
        if prm.technique == "B" and prm.angle_deg != 0.0:
            self.phase = "rotate"
            self._motion = self.arm.rotate_tool(AXES[prm.axis], math.radians(prm.angle_deg),
                                                math.radians(prm.speed_deg_s))
        else:
            self._retract()

    def update(self) -> Status:
        lost = self._grip_lost()
        if lost:
            return self._failed(lost)
        outcome = motion_outcome(self.arm, self._motion)
        if outcome == MOVING:
            return Status.RUNNING
        if outcome != DONE:
            return self._failed(f"the arm could not {self.phase}: {outcome}")
        if self.phase == "rotate":
            self._retract()
            return Status.RUNNING
        self._motion = None
        if self.f_eq is None or self.f_eq < self.params.hold_n:
            return self._failed("the fruit is not in the grip at the end of the retraction")
        self.emit("detach_motion", technique=self.params.technique, phase="done", F_eq=round(self.f_eq, 4))
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self._motion is not None:
            self.arm.stop()
        self._motion = None

    # -- small steps ---------------------------------------------------------------------------
    def _retract(self) -> None:
        self.phase = "retract"
        prm = self.params
        if prm.retract_frame == "tool":
            self._motion = self.arm.move_linear((0.0, 0.0, -1.0), prm.retract_m, prm.retract_speed_m_s, frame="tool")
        else:
            direction = -self._start_axis if prm.retract_frame == "start" else (0.0, 0.0, -1.0)
            self._motion = self.arm.move_linear(direction, prm.retract_m, prm.retract_speed_m_s)

    def _grip_lost(self) -> str:
        """A reason once F_eq stayed below ``hold_n`` for ``lost_frames`` consecutive frames."""
        frame = self.frames.fresh()
        if frame is None:
            return ""
        self.f_eq = equivalent_force(frame.data)
        self._low = self._low + 1 if self.f_eq < self.params.hold_n else 0
        if self._low >= self.params.lost_frames:
            return f"grip lost during the {self.phase}: F_eq {self.f_eq:.2f} N < {self.params.hold_n} N"
        return ""

    def _failed(self, reason: str) -> Status:
        if self._motion is not None:
            self.arm.stop()
            self._motion = None
        self.emit("detach_motion", technique=self.params.technique, phase="failed", reason=reason)
        return self.failed(reason)
