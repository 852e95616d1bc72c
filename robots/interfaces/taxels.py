"""Capability interface of the apple paper's tactile skin: 384 piezoresistive taxels in 24 x 16 frames.

Paper: seeds/001_ff24a6952862c4c6.txt, section 3.4 (24 RX-M0404S arrays of 4 x 4 taxels, 14 x 14 mm
each, six per finger along its longitudinal centre line under the silicone skin; any force between
0.2 N and 20 N changes a taxel's resistance, read through a voltage divider), section 4.3 (one frame
is a 24 x 16 matrix every 60 ms; readings 1000-4096 are normalised to 0-1) and section 3.6 (contact
pressure in MPa, kept below 0.31 MPa).

Layout of ``TaxelFrame.raw`` (shape (24, 16), integers):

* column ``4 k + j`` is finger k (0..3, the paper's F1..F4, see ``FourFingerGripper.finger_angles_deg``),
  taxel column j (0..3) across the finger, j increasing counter-clockwise about the approach axis
  (right-handed about +z);
* row ``4 a + i`` is array a (0..5) along the finger, **array 0 at the fingertip** and array 5 at the
  palm end, taxel row i (0..3) within the array, i increasing towards the palm.

So ``raw[4*a + i, 4*k + j]`` is finger k, array a, taxel (i, j); ``finger_block(k)`` is the finger's
(24, 4) strip and ``array_block(k, a)`` one 4 x 4 array. ``flat()`` is the paper's 384-vector (the
matrix read row by row).

Readings: 1000 is the unloaded baseline (below 0.2 N the film is open and the divider reads its
floor) and 4096 is full scale (20 N and above). ``TaxelCalibration`` maps force to reading through the
divider's response ``h(F) = F / (F + F_half)`` (the taxel's conductance grows with force) and back.
``pressure_mpa`` holds each finger's contact pressure: the largest taxel force of the finger over one
taxel's area (3.5 x 3.5 mm), in MPa: the paper's measure (force over a sensing area, section 3.6).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

FINGERS = 4
ARRAYS_PER_FINGER = 6
ARRAY_SIZE = 4
"""Each array is ARRAY_SIZE x ARRAY_SIZE taxels."""
TAXEL_SHAPE: tuple[int, int] = (ARRAYS_PER_FINGER * ARRAY_SIZE, FINGERS * ARRAY_SIZE)
"""(rows, columns) of a frame: 24 x 16."""
RAW_MIN = 1000
RAW_MAX = 4096
ARRAY_WIDTH_M = 0.014
"""An RX-M0404S array is 14 x 14 mm."""
TAXEL_PITCH_M = ARRAY_WIDTH_M / ARRAY_SIZE
TAXEL_AREA_M2 = TAXEL_PITCH_M ** 2
"""The sensing area one taxel averages over (12.25 mm^2)."""
FRAME_PERIOD_S = 0.060
"""One frame every 60 ms on the paper's hardware."""


@dataclass(frozen=True)
class TaxelCalibration:
    """Force-to-reading response of one taxel (its voltage divider and 12-bit conversion).

    ``raw(F) = RAW_MIN + (RAW_MAX - RAW_MIN) * (h(F) - h(F_min)) / (h(F_max) - h(F_min))`` for
    ``F_min <= F <= F_max``, with ``h(F) = F / (F + f_half_n)``; RAW_MIN below ``F_min`` (no response)
    and RAW_MAX above ``F_max`` (saturated). ``f_half_n`` is the force at which the taxel's resistance
    equals the divider's fixed resistor.
    """

    f_min_n: float = 0.2
    f_max_n: float = 20.0
    f_half_n: float = 5.0

    def _h(self, force: np.ndarray | float) -> np.ndarray:
        force = np.asarray(force, dtype=float)
        return force / (force + self.f_half_n)

    def raw_of(self, force_n: np.ndarray | float) -> np.ndarray:
        """Readings (float, not yet rounded) for forces in newtons."""
        force = np.asarray(force_n, dtype=float)
        lo, hi = self._h(self.f_min_n), self._h(self.f_max_n)
        share = (self._h(np.clip(force, self.f_min_n, self.f_max_n)) - lo) / (hi - lo)
        return np.where(force < self.f_min_n, float(RAW_MIN), RAW_MIN + (RAW_MAX - RAW_MIN) * share)

    def force_of(self, raw: np.ndarray | float) -> np.ndarray:
        """Forces in newtons for readings; the baseline (RAW_MIN) reads 0 N."""
        reading = np.clip(np.asarray(raw, dtype=float), RAW_MIN, RAW_MAX)
        lo, hi = self._h(self.f_min_n), self._h(self.f_max_n)
        h = lo + (reading - RAW_MIN) / (RAW_MAX - RAW_MIN) * (hi - lo)
        force = self.f_half_n * h / (1.0 - h)
        return np.where(reading <= RAW_MIN, 0.0, force)


DEFAULT_CALIBRATION = TaxelCalibration()


def finger_columns(finger: int) -> slice:
    """The columns of finger ``finger`` in a frame."""
    return slice(ARRAY_SIZE * finger, ARRAY_SIZE * (finger + 1))


def normalise(raw: np.ndarray) -> np.ndarray:
    """Readings 1000-4096 mapped to 0-1 (the paper's input scaling, section 4.3)."""
    return (np.asarray(raw, dtype=float) - RAW_MIN) / (RAW_MAX - RAW_MIN)


@dataclass(frozen=True)
class TaxelFrame:
    """One time-stamped 24 x 16 frame.

    Attributes:
        stamp: time the frame was sampled, seconds of the robot's clock (simulated time in sim).
        raw: integer readings in [RAW_MIN, RAW_MAX], shape ``TAXEL_SHAPE``; read-only.
        pressure_mpa: contact pressure of each finger (4 values, MPa), for safety checks.
        seq: frame counter from 0.
    """

    stamp: float
    raw: np.ndarray
    pressure_mpa: np.ndarray
    seq: int = 0

    def __post_init__(self) -> None:
        if self.raw.shape != TAXEL_SHAPE:
            raise ValueError(f"a taxel frame has shape {TAXEL_SHAPE}, got {self.raw.shape}")
        if self.pressure_mpa.shape != (FINGERS,):
            raise ValueError(f"pressure_mpa holds {FINGERS} values, got shape {self.pressure_mpa.shape}")
        self.raw.setflags(write=False)
        self.pressure_mpa.setflags(write=False)

    def normalised(self) -> np.ndarray:
        """The frame scaled to 0-1."""
        return normalise(self.raw)

    def flat(self) -> np.ndarray:
        """The 384 normalised readings, row by row (the LSTM's input vector)."""
        return self.normalised().reshape(-1)

    def finger_block(self, finger: int) -> np.ndarray:
        """Finger ``finger``'s (24, 4) raw strip, fingertip first."""
        return self.raw[:, finger_columns(finger)]

    def array_block(self, finger: int, array: int) -> np.ndarray:
        """One 4 x 4 array of a finger (array 0 at the fingertip)."""
        return self.finger_block(finger)[ARRAY_SIZE * array:ARRAY_SIZE * (array + 1)]

    def forces_n(self, calibration: TaxelCalibration = DEFAULT_CALIBRATION) -> np.ndarray:
        """Per-taxel forces in newtons decoded through ``calibration``, shape ``TAXEL_SHAPE``."""
        return calibration.force_of(self.raw)

    def finger_forces_n(self, calibration: TaxelCalibration = DEFAULT_CALIBRATION) -> np.ndarray:
        """Each finger's total decoded force (4 values, N)."""
        forces = self.forces_n(calibration)
        return np.array([forces[:, finger_columns(k)].sum() for k in range(FINGERS)])


class TaxelSensor(ABC):
    """The 384 taxels of the four fingers, read together once per period."""

    @property
    @abstractmethod
    def rate_hz(self) -> float:
        """Frames per second (1 / 60 ms on the paper's hardware)."""

    @property
    def calibration(self) -> TaxelCalibration:
        """The force-to-reading response of the taxels."""
        return DEFAULT_CALIBRATION

    @abstractmethod
    def latest(self) -> TaxelFrame | None:
        """The newest complete frame, or None before the first one. Never blocks."""

    def finger_pressure_mpa(self) -> np.ndarray:
        """Each finger's contact pressure from the newest frame (MPa; zeros before the first)."""
        frame = self.latest()
        return np.zeros(FINGERS) if frame is None else np.array(frame.pressure_mpa)
