"""Capability interface of the strawberry paper's pressure-profile sensors (PPS).

Paper: seeds/000_55cf54c4477cfe0b.txt, sections 3.1-3.3 and 4: one capacitive PPS array of 6 rows
(along the finger) by 4 columns (across it) on each of the three fingers, read at 25 Hz (the rate is
bounded by the capacitive sensing). Readings ``F_ij^k`` are compression forces in newtons.

Layout of ``TactileFrame.data`` (shape (3, 6, 4)): ``data[k-1, i-1, j-1] = F_ij^k``. Finger 1 is the
finger at 0 deg around the tool (approach) axis, fingers 2 and 3 those at 135 and 225 deg. Row 1 is at
the fingertip end of the array and row 6 at the palm end; virtual axis l lies between rows 3 and 4.
Columns count counter-clockwise about the approach axis seen from behind the gripper.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

PPS_SHAPE: tuple[int, int, int] = (3, 6, 4)
"""(fingers, rows, columns) of a strawberry PPS frame."""


@dataclass(frozen=True)
class TactileFrame:
    """One time-stamped PPS frame.

    Attributes:
        stamp: time the frame was sampled, in seconds of the robot's clock (simulated time in sim).
        data: forces in newtons, shape ``PPS_SHAPE``; read-only.
        seq: frame counter from 0, so a reader can tell a new frame from one it has seen.
    """

    stamp: float
    data: np.ndarray
    seq: int = 0

    def __post_init__(self) -> None:
        if self.data.shape != PPS_SHAPE:
            raise ValueError(f"a PPS frame has shape {PPS_SHAPE}, got {self.data.shape}")
        self.data.setflags(write=False)


class PressureProfileSensor(ABC):
    """Three PPS arrays read together, one frame per period."""

    @property
    @abstractmethod
    def rate_hz(self) -> float:
        """Frames per second (25 Hz on the paper's hardware)."""

    @abstractmethod
    def latest(self) -> TactileFrame | None:
        """The newest complete frame, or None before the first one. Never blocks."""
