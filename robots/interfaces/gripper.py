"""Capability interface of the strawberry paper's gripper: three fingers on one stepper-driven lead screw.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 3.1 (three identical fingers on one translational
joint moved by a lead screw and one stepper motor) and section 4 (a bipolar stepper driver that
controls position, velocity and acceleration; the controller sends relative positions at 25 Hz).

Conventions every implementation keeps:

* positions are motor steps counted from fully open (0) towards closed (``steps_to_closure``);
* a positive relative command closes the grip, a negative one opens it;
* commands return at once (non-blocking); the motor then moves at most ``max_step_rate`` steps/s
  and the state is polled.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod


class ThreeFingerGripper(ABC):
    """One stepper on a lead screw that moves three fingers together.

    ``max_force_n`` is the crop's damage limit on the grip force (Table II: 10 N for strawberries),
    set from the robot profile; force-regulating leaves never command closing at or above it.
    """

    max_force_n: float = math.inf

    @property
    @abstractmethod
    def steps_to_closure(self) -> int:
        """Steps from fully open to fully closed (the end of travel)."""

    @property
    @abstractmethod
    def max_step_rate(self) -> float:
        """The fastest the motor moves, in steps per second."""

    @abstractmethod
    def move_steps(self, steps: int) -> None:
        """Move ``steps`` relative to the motor's current position (+ closes); replaces any pending move.

        The target is clamped to the travel ``[0, steps_to_closure]``. Returns at once.
        """

    @abstractmethod
    def move_to_steps(self, steps: int) -> None:
        """Move to the absolute position ``steps`` (clamped to the travel) at the driver's travel
        acceleration: a fast pre-close to a fruit's size or an opening. Returns at once."""

    @abstractmethod
    def steps_for_width(self, diameter_m: float) -> int:
        """The position at which the pads just touch a centred sphere of this diameter (the
        mechanism's calibration: lead-screw pitch and finger geometry)."""

    @abstractmethod
    def open_fully(self) -> None:
        """Start moving to step 0 (fully open). Returns at once."""

    @abstractmethod
    def stop(self) -> None:
        """Stop the motor where it is (the target becomes the current position)."""

    @abstractmethod
    def position_steps(self) -> int:
        """The motor's current position in steps (0 = fully open)."""

    @abstractmethod
    def target_steps(self) -> int:
        """The position the motor is moving to."""

    def is_moving(self) -> bool:
        """True while the motor has not reached its target."""
        return self.position_steps() != self.target_steps()
