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

Before it rotates, the leaf follows the rotation through the arm's inverse kinematics in the planning
copy of the world (``either_way``): when the forearm would swing into a neighbouring fruit and the
opposite rotation is free, it bends the stem the other way (the calyx bends either way), or about
``other_axes`` (yaw: sideways); when none is, it bends as far as the freest allows (at least
``min_angle_deg``) or fails without moving. The ``detach_motion`` start event gives the axis and
angle used.

The leaf never reads the simulator: whether the stem broke is the world's ``detach`` event, not
the leaf's business; the leaf checks only that the PPS still feels the fruit (F_eq, eq. 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from py_trees.common import Status
from scipy.spatial.transform import Rotation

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
    either_way: bool = True
    """Rotate the other way when the planning copy shows the given rotation would hit something (a
    neighbouring fruit under the swinging forearm): the stem bends at the calyx either way."""
    other_axes: tuple[Literal["pitch", "roll", "yaw"], ...] = ()
    """Further axes to try when neither way about ``axis`` is free: for a strawberry yaw (tool x) also
    bends the stem, sideways instead of over the sepal; none for a twist, where only roll detaches."""
    min_angle_deg: float = 30.0
    """When neither full rotation is free, rotate as far as the freer way allows if that is at least
    this much (a smaller bend leaves the stem close to pure tension); else fail without moving."""
    check_step_deg: float = 5.0
    """Rotation step at which that check solves the arm's configuration."""
    held_radius_m: float = 0.03
    """Bodies this close to the grasp centre (the held fruit and its stem) do not count in the check."""

    def __post_init__(self) -> None:
        if self.speed_deg_s <= 0 or self.retract_speed_m_s <= 0 or self.retract_m < 0 or self.lost_frames < 1:
            raise ValueError("speeds must be positive, retract_m not negative and lost_frames at least 1")
        if self.check_step_deg <= 0 or self.held_radius_m < 0:
            raise ValueError("check_step_deg must be positive and held_radius_m not negative")


@register_leaf("twist_detach")
class TwistDetach(Leaf):
    """Rotates the wrist (technique B) and retracts, watching the grip on the PPS.

    Events: ``detach_motion`` {technique, axis, angle_deg, retract_m, phase: start} when it begins and
    {phase: done, F_eq} or {phase: failed, reason} when it ends.

    Returns:
        RUNNING while the arm rotates or retracts.
        SUCCESS when the retraction completed with the fruit still in the grip (F_eq >= ``hold_n``).
        FAILURE with a reason: the grip was lost (F_eq below ``hold_n`` for ``lost_frames`` frames,
            or at the end of the motion), the arm could not rotate or retract, or no rotation of at
            least ``min_angle_deg`` is free either way (then without moving).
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
        rotate = prm.technique == "B" and prm.angle_deg != 0.0
        rotation = self._free_rotation() if rotate else (prm.axis, 0.0)
        self._blocked = rotation is None
        axis, angle = rotation if rotation is not None else (prm.axis, None)
        self.emit("detach_motion", technique=prm.technique, axis=axis, angle_deg=angle,
                  retract_m=prm.retract_m, phase="start")
        if self._blocked:
            self.phase = "rotate"
        elif rotate:
            self.phase = "rotate"
            self._motion = self.arm.rotate_tool(AXES[axis], math.radians(angle), math.radians(prm.speed_deg_s))
        else:
            self._retract()

    def update(self) -> Status:
        if self._blocked:
            return self._failed(f"no free wrist rotation of at least {self.params.min_angle_deg:g} deg either way")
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
    def _free_rotation(self) -> tuple[str, float] | None:
        """The rotation to make, (axis, deg): ``angle_deg`` about ``axis`` if it is free in the planning
        copy, else the first free one of its opposite (``either_way``) and the ``other_axes``, else as
        far as the freest of them goes, less one check step; None when that is under ``min_angle_deg``
        (the leaf then fails rather than hit a neighbour)."""
        prm = self.params
        signs = (1.0, -1.0) if prm.either_way else (1.0,)
        reach = {}
        for axis in (prm.axis, *prm.other_axes):
            for sign in signs:
                reach[axis, sign] = self._free_extent(axis, sign * prm.angle_deg)
                if reach[axis, sign] >= abs(prm.angle_deg):
                    return axis, sign * prm.angle_deg
        (axis, sign), extent = max(reach.items(), key=lambda item: item[1])
        partial = extent - prm.check_step_deg
        return (axis, sign * math.copysign(partial, prm.angle_deg)) if partial >= prm.min_angle_deg else None

    def _free_extent(self, axis_name: str, angle_deg: float) -> float:
        """How far (deg) the rotation by ``angle_deg`` about ``axis_name`` goes clear of everything but
        the held fruit with the retraction after it clear too, following the arm's configuration
        through its inverse kinematics step by step (the arm itself included: a wrist folded onto the
        forearm would leave the next plan nowhere to start)."""
        prm, arm = self.params, self.arm
        checker = arm.collision_world()
        q = arm.joint_positions()
        start = arm.tool_pose()
        held = tuple(checker.bodies_near(start[:3, 3], prm.held_radius_m))
        steps = max(1, math.ceil(abs(angle_deg) / prm.check_step_deg))
        axis = np.asarray(AXES[axis_name])
        best = 0.0
        for k in range(1, steps + 1):
            pose = start.copy()
            pose[:3, :3] = start[:3, :3] @ Rotation.from_rotvec(axis * math.radians(angle_deg) * k / steps).as_matrix()
            q = self._follow(q, pose, checker, held)
            if q is None:
                break
            if self._retract_clear(q, pose, checker, held):
                best = abs(angle_deg) * k / steps
        return best

    def _follow(self, q: np.ndarray, pose: np.ndarray, checker: Any, held: tuple) -> np.ndarray | None:
        """The IK solution of ``pose`` nearest ``q`` if it is close (no flip) and clear, else None (checked
        with the tool's shape at the fruit: the pads closed on it, the held fruit left out)."""
        nearest = min(self.arm.ik(pose, seed=q), key=lambda sol: float(np.max(np.abs(sol - q))), default=None)
        if nearest is None or np.max(np.abs(nearest - q)) > 0.5 or not checker.is_valid(nearest, held, approach=True):
            return None
        return nearest

    def _retract_clear(self, q: np.ndarray, pose: np.ndarray, checker: Any, held: tuple) -> bool:
        """Is the retraction from ``pose`` (after a rotation) clear, checked at 1 cm steps?"""
        prm = self.params
        if prm.retract_frame == "tool":
            direction = -pose[:3, 2]
        else:
            direction = -self._start_axis if prm.retract_frame == "start" else np.array([0.0, 0.0, -1.0])
        steps = max(1, math.ceil(prm.retract_m / 0.01))
        for k in range(1, steps + 1):
            target = pose.copy()
            target[:3, 3] = pose[:3, 3] + direction * prm.retract_m * k / steps
            q = self._follow(q, target, checker, held)
            if q is None:
                return False
        return True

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
