"""Capability interface of a 6-axis arm: kinematics, joint state and non-blocking motions.

Leaves talk to this interface only; ``harvest_bt.sim.drivers.arm.SimArm`` implements it on the
pybullet UR5, and a real driver (for example on ur-rtde) can implement it the same way.

Conventions every implementation keeps:

* angles in radians, lengths in metres, times in seconds, poses as 4x4 homogeneous matrices in
  the world frame;
* the tool frame is the tool centre point (TCP): its z axis is the approach direction, out of the
  flange;
* motion commands return at once with a motion id; the motion then runs on the robot's own clock
  (simulated time in simulation) and its ``status()`` and ``progress()`` are polled each tick;
* a new command replaces the running one; ``stop()`` halts the arm where it is.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Literal, Protocol

import numpy as np

Frame = Literal["world", "tool"]


class MotionState(StrEnum):
    """Where the latest motion command is."""

    IDLE = "idle"
    MOVING = "moving"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


@dataclass(frozen=True)
class MotionStatus:
    """The state of motion ``motion_id`` and, once it failed or was stopped, why."""

    state: MotionState
    reason: str = ""
    motion_id: int = 0

    @property
    def done(self) -> bool:
        return self.state in (MotionState.SUCCEEDED, MotionState.FAILED)


class Arm(ABC):
    """A position-controlled arm with forward/inverse kinematics and non-blocking motions."""

    @property
    @abstractmethod
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, base to wrist."""

    @property
    @abstractmethod
    def lower_limits(self) -> np.ndarray:
        """Lowest joint positions (rad)."""

    @property
    @abstractmethod
    def upper_limits(self) -> np.ndarray:
        """Highest joint positions (rad)."""

    @property
    @abstractmethod
    def home(self) -> np.ndarray:
        """The named home configuration (rad): clear of the plant, where missions start and end."""

    @property
    @abstractmethod
    def base(self) -> np.ndarray:
        """World pose (4x4) of the arm's base frame."""

    @property
    @abstractmethod
    def velocity_limits(self) -> np.ndarray:
        """Fastest joint speeds (rad/s); every motion is timed to stay within them."""

    @abstractmethod
    def joint_positions(self) -> np.ndarray:
        """The measured joint positions now (rad)."""

    @abstractmethod
    def fk(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        """World pose (4x4) of the TCP for joint positions ``q``."""

    @abstractmethod
    def ik(self, pose: np.ndarray, seed: Sequence[float] | np.ndarray | None = None) -> list[np.ndarray]:
        """Joint solutions inside the limits that put the TCP at ``pose``, nearest ``seed`` first.

        ``seed`` defaults to the current joint positions. An empty list means unreachable.
        """

    @abstractmethod
    def follow_trajectory(self, waypoints: Sequence[Sequence[float]] | np.ndarray) -> int:
        """Move through joint waypoints from the current position, timed within the velocity limits.

        Returns the motion id. Fails at once (status FAILED) if a waypoint is outside the limits.
        """

    @abstractmethod
    def move_linear(self, direction: Sequence[float] | np.ndarray, distance: float, speed: float,
                    frame: Frame = "world") -> int:
        """Move the TCP ``distance`` metres along ``direction`` in a straight line, orientation kept.

        ``direction`` is taken in the world frame or in the tool frame (``frame="tool"``, e.g.
        ``(0, 0, 1)`` to approach and ``(0, 0, -1)`` to retract). ``speed`` is in m/s; joints that
        would exceed their velocity limits slow the whole line down. Returns the motion id.
        """

    @abstractmethod
    def rotate_tool(self, axis: Sequence[float] | np.ndarray, angle: float, speed: float) -> int:
        """Rotate the tool by ``angle`` rad about ``axis`` (tool frame) through the TCP at ``speed`` rad/s."""

    @abstractmethod
    def retreat(self, seconds: float) -> int:
        """Go back the way the arm came: along the joint path of its last ``seconds`` of motion, in
        reverse, at most to where that motion began. Meant for after a protective stop: what the
        arm is touching when the retreat starts does not stop it until it has left it. Returns the
        motion id; fails at once if the arm has not moved."""

    @abstractmethod
    def status(self) -> MotionStatus:
        """The state of the latest motion command."""

    @abstractmethod
    def progress(self) -> float:
        """Fraction of the latest motion done, in [0, 1]."""

    @abstractmethod
    def stop(self) -> None:
        """Halt now and hold the current position; a running motion ends IDLE with reason 'stopped'."""

    def tool_pose(self) -> np.ndarray:
        """World pose of the TCP now."""
        return self.fk(self.joint_positions())

    def collision_world(self) -> CollisionChecker:
        """The arm's model of its surroundings for planning, synced to the world now.

        A simulated arm mirrors its world; a real arm needs a planning scene (a plant model from
        perception) behind this method. Without one, planning leaves fail with this error.
        """
        raise NotImplementedError(f"{type(self).__name__} has no collision model for planning")


class CollisionChecker(Protocol):
    """What a planner needs of the arm's surroundings (``harvest_bt.sim.collision.CollisionWorld``)."""

    def is_valid(self, q: Sequence[float] | np.ndarray, ignore_bodies: Sequence[int] = (),
                 approach: bool = False) -> bool:
        """True if the arm at ``q`` touches nothing but ``ignore_bodies``; ``approach``: with the tool as
        it is at the fruit (the final approach with the pads pre-closed, or the pads closed on the
        fruit, which ``ignore_bodies`` leaves out), where the model has that shape."""

    def bodies_near(self, point: Sequence[float] | np.ndarray, radius: float) -> list[int]:
        """Obstacles within ``radius`` of ``point`` (to leave out a target fruit and its stem)."""

