"""Capability interface of the apple paper's gripper: four fin-ray fingers, each on its own servo.

Paper: seeds/001_ff24a6952862c4c6.txt, section 3.3 (four flexible fin-ray TPU fingers with a moulded
silicone skin; each finger is driven by an independent servo motor through a rack-and-gear set, so
the grasping force of each finger is set by its servo's rotation angle) and section 3.6 (slip on
finger k is answered by raising that finger's force; contact pressure must stay below 0.31 MPa).

Conventions every implementation keeps:

* fingers are numbered 0..3 (the paper's F1..F4); finger k sits at ``finger_angles_deg[k]`` about
  the approach axis, measured from the gripper frame's +x towards +y (right-handed about +z, the
  approach axis);
* a servo angle is in degrees from fully open (0) towards closed (``servo_range_deg[1]``); the rack
  moves ``angle_for_closing_m``'s inverse: closing travel = pinion radius x angle;
* commands return at once (non-blocking); each servo then turns at most ``max_servo_speed_deg_s``
  towards its target and the state is polled;
* once a fin-ray finger touches the fruit, further servo rotation bends the fin-ray and the finger's
  force grows with the angle past contact (the finger's compliance): force is commanded by angle.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

FINGERS = 4
"""Number of independently driven fingers."""


class FourFingerGripper(ABC):
    """Four servo-driven fin-ray fingers commanded per finger.

    ``max_pressure_mpa`` is the crop's damage limit on contact pressure (0.31 MPa for Fuji apple flesh
    and skin, paper section 3.6), set from the robot profile; force-raising leaves never command a
    finger whose measured pressure is at or above it any tighter.
    """

    max_pressure_mpa: float = math.inf
    fingers: int = FINGERS

    @property
    @abstractmethod
    def finger_angles_deg(self) -> tuple[float, float, float, float]:
        """Position of each finger about the approach axis, from the gripper frame's +x (deg)."""

    @property
    @abstractmethod
    def servo_range_deg(self) -> tuple[float, float]:
        """(open, closed) end stops of every servo, degrees."""

    @property
    @abstractmethod
    def max_servo_speed_deg_s(self) -> float:
        """The fastest a servo turns, degrees per second."""

    @abstractmethod
    def set_servo_angles(self, angles_deg: Sequence[float | None]) -> None:
        """Set the target angle of each finger's servo (4 values; None keeps that finger's target).

        Targets are clamped to ``servo_range_deg``. Returns at once.
        """

    @abstractmethod
    def open_fully(self) -> None:
        """Start turning every servo to fully open. Returns at once."""

    @abstractmethod
    def stop(self) -> None:
        """Hold every servo where it is (each target becomes its current angle)."""

    @abstractmethod
    def servo_angles_deg(self) -> np.ndarray:
        """Each servo's current angle (4 values, degrees; 0 = fully open)."""

    @abstractmethod
    def target_angles_deg(self) -> np.ndarray:
        """Each servo's target angle (4 values, degrees)."""

    @abstractmethod
    def angle_for_closing_m(self, closing_m: float) -> float:
        """The servo angle that moves a finger's rack ``closing_m`` metres in from fully open."""

    @abstractmethod
    def angle_for_width(self, diameter_m: float) -> float:
        """The servo angle at which a finger's skin just touches a centred sphere of this diameter
        (the mechanism's calibration: pinion radius and finger geometry). Past it, force grows."""

    # ---- helpers every implementation gets ---------------------------------------------------------
    def set_servo_angle(self, finger: int, angle_deg: float) -> None:
        """Set one finger's servo target, leaving the others' targets as they are."""
        if not 0 <= finger < self.fingers:
            raise IndexError(f"finger {finger} does not exist (0..{self.fingers - 1})")
        angles: list[float | None] = [None] * self.fingers
        angles[finger] = float(angle_deg)
        self.set_servo_angles(angles)

    def set_closing_m(self, closing_m: Sequence[float | None]) -> None:
        """Set each finger's target as a rack closing position in metres (None keeps it)."""
        self.set_servo_angles([None if x is None else self.angle_for_closing_m(float(x)) for x in closing_m])

    def closing_positions_m(self) -> np.ndarray:
        """Each finger's current rack closing travel from fully open (metres; the rack is linear in
        the servo angle)."""
        return self.servo_angles_deg() / self.angle_for_closing_m(1.0)

    def is_moving(self, tolerance_deg: float = 0.5) -> bool:
        """True while any servo is more than ``tolerance_deg`` from its target.

        A servo that stalls (its finger pressed beyond the servo's stall force) stays short of its
        target, so a leaf waiting on this needs a timeout.
        """
        return bool(np.any(np.abs(self.servo_angles_deg() - self.target_angles_deg()) > tolerance_deg))
