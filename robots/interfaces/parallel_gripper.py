"""Capability interface of the sweet-pepper paper's gripper: a servo-electric two-finger parallel gripper.

Paper: seeds/002_39f0fad5e9b63951.txt, section III.A and Fig. 2: a servo-electric two-finger parallel
clamping module grasps the pepper's peduncle with a grasping force F_e of about 17.3 N while the swing
cutter cuts it; when the harvest fails the gripper opens and the arm returns to its start.

Conventions every implementation keeps:

* the width is the distance between the two jaw pads in metres (0 = the pads touch);
* a command gives a target width and the force the servo may push with (newtons, the force each
  jaw presses with, i.e. the squeeze on a held object); the jaws move symmetrically (rack and pinion)
  towards the target at the servo's speed and stop early, holding that force, if an object blocks
  them; a target of 0 closes until the jaws stall on the object (or on each other) at that force;
* commands return at once (non-blocking); width, force and motion are polled.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod


class ParallelGripper(ABC):
    """Two jaws on one servo, commanded by width and force.

    ``grasp_force_n`` is the force a peduncle grasp uses (the paper's F_e, 17.3 N), set from the robot
    profile; grasping leaves command it rather than a number of their own.
    """

    grasp_force_n: float = 17.3
    max_force_n: float = math.inf

    @property
    @abstractmethod
    def max_width_m(self) -> float:
        """The widest opening (the stroke), metres."""

    @property
    @abstractmethod
    def force_range_n(self) -> tuple[float, float]:
        """The smallest and largest force the servo accepts, newtons."""

    @abstractmethod
    def move(self, width_m: float, force_n: float) -> None:
        """Start moving the jaws to ``width_m`` (clamped to [0, max_width_m]) pushing with at most
        ``force_n`` (clamped to ``force_range_n``); replaces any running command. Returns at once."""

    def grasp(self, force_n: float | None = None) -> None:
        """Close until the jaws stall on the object, holding ``force_n`` (default ``grasp_force_n``)."""
        self.move(0.0, self.grasp_force_n if force_n is None else force_n)

    @abstractmethod
    def open_fully(self) -> None:
        """Start opening to ``max_width_m``. Returns at once."""

    @abstractmethod
    def stop(self) -> None:
        """Stop the jaws where they are (the target becomes the present width); a held object stays held."""

    @abstractmethod
    def width(self) -> float:
        """The measured width between the pads now, metres."""

    @abstractmethod
    def target_width(self) -> float:
        """The width the jaws are moving to, metres."""

    @abstractmethod
    def force(self) -> float:
        """The force the servo pushes each jaw with now (from its motor current), newtons."""

    @abstractmethod
    def is_moving(self) -> bool:
        """True while the jaws are travelling (not arrived, not stalled)."""

    @abstractmethod
    def holding(self) -> bool:
        """True when the jaws stalled on an object short of the target and squeeze it at the force."""
