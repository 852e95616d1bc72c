"""Capability interface of the sweet-pepper gripper's tactile strip: 3 resistive thin-film force sensors.

Paper: seeds/002_39f0fad5e9b63951.txt, section III.A and Fig. 5: "The array tactile sensor module
consists of three resistive thin-film force sensors ... installed at the end of the gripper", with two
functions: sensing the precise position of the peduncle and judging whether the harvest failed. One
sensor triggered (Fig. 5(a)): the peduncle is in place. Three triggered (Fig. 5(b)): the grasp failed
(e.g. the grip slid to the end of the gripper): open the gripper, stop the knife, return the arm to
its start and identify again.

Layout: the three sensors lie in a row on one jaw's pad along the jaw (along the approach axis), at
its end; index 0 is nearest the jaw tip, index 2 the deepest. A peduncle clamped across the jaws
presses the one sensor it lies on; the jaws pressing on each other (nothing between them, the
peduncle slipped out) or a wide object press all three.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

JAW_SENSOR_COUNT = 3


@dataclass(frozen=True)
class JawReading:
    """One time-stamped reading of the three sensors.

    Attributes:
        stamp: sampling time, seconds of the robot's clock (simulated time in simulation).
        forces: the three forces in newtons (index 0 at the jaw tip); read-only.
        threshold_n: the force at or above which a sensor counts as triggered.
        seq: reading counter from 0.
    """

    stamp: float
    forces: np.ndarray
    threshold_n: float
    seq: int = 0

    def __post_init__(self) -> None:
        if self.forces.shape != (JAW_SENSOR_COUNT,):
            raise ValueError(f"a jaw reading has {JAW_SENSOR_COUNT} forces, got shape {self.forces.shape}")
        self.forces.setflags(write=False)

    @property
    def triggered(self) -> tuple[bool, ...]:
        """Per sensor: is its force at or above the threshold."""
        return tuple(bool(f >= self.threshold_n) for f in self.forces)

    @property
    def count(self) -> int:
        """How many sensors are triggered."""
        return sum(self.triggered)

    @property
    def in_place(self) -> bool:
        """Exactly one sensor triggered: the peduncle is clamped on it (Fig. 5(a))."""
        return self.count == 1

    @property
    def failed(self) -> bool:
        """All three triggered: the grasp failed, e.g. the grip slid to the end (Fig. 5(b))."""
        return self.count == JAW_SENSOR_COUNT

    @property
    def position(self) -> int | None:
        """Index of the one triggered sensor when ``in_place``, else None."""
        return self.triggered.index(True) if self.in_place else None


class JawSensors(ABC):
    """The three thin-film sensors, read together once per period."""

    @property
    @abstractmethod
    def rate_hz(self) -> float:
        """Readings per second."""

    @property
    @abstractmethod
    def threshold_n(self) -> float:
        """The trigger threshold, newtons."""

    @abstractmethod
    def latest(self) -> JawReading | None:
        """The newest reading, or None before the first one. Never blocks."""
