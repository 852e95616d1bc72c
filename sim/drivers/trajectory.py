"""Time-parameterise a joint path so that no joint exceeds its velocity limit.

A path is a polyline of joint waypoints. Each segment gets the shortest duration at which every
joint stays within its limit (and, for Cartesian moves, the TCP within its requested speed); this
is the *nominal* timeline s. The path is then run through a trapezoidal time warp: the rate ds/dt
rises linearly from 0 to 1 over ``ramp`` seconds, holds at 1 and falls back to 0, so the arm
starts and stops at rest and never moves faster than the nominal timing allows (rate <= 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def segment_durations(
    waypoints: np.ndarray, velocity_limits: np.ndarray, min_durations: np.ndarray | None = None
) -> np.ndarray:
    """Per segment, the shortest time keeping every joint within its limit (and >= min_durations)."""
    steps = np.abs(np.diff(waypoints, axis=0))
    durations = (steps / velocity_limits).max(axis=1)
    if min_durations is not None:
        durations = np.maximum(durations, min_durations)
    return durations


@dataclass(frozen=True)
class TimedPath:
    """A joint polyline with nominal knot times and a trapezoidal time warp."""

    knots: np.ndarray  # (K,) nominal times, knots[0] = 0
    waypoints: np.ndarray  # (K, n)
    ramp: float

    @classmethod
    def build(cls, waypoints: np.ndarray, durations: np.ndarray, ramp: float) -> TimedPath:
        """Drop zero-length segments and accumulate the nominal knot times."""
        keep = np.concatenate(([True], durations > 1e-12))
        knots = np.concatenate(([0.0], np.cumsum(durations)))[keep]
        return cls(knots, waypoints[keep], max(ramp, 1e-6))

    @property
    def nominal(self) -> float:
        return float(self.knots[-1])

    @property
    def duration(self) -> float:
        """Real time from start to rest."""
        if self.nominal >= self.ramp:
            return self.nominal + self.ramp
        return 2.0 * math.sqrt(self.nominal * self.ramp)

    def warp(self, t: float) -> tuple[float, float]:
        """Nominal time s and rate ds/dt at real time t after the start."""
        total, s_end, accel = self.duration, self.nominal, 1.0 / self.ramp
        if t >= total:
            return s_end, 0.0
        if t <= 0.0:
            return 0.0, 0.0
        peak_t = min(self.ramp, total / 2.0)
        if t < peak_t:
            return 0.5 * accel * t * t, accel * t
        if t > total - peak_t:
            left = total - t
            return s_end - 0.5 * accel * left * left, accel * left
        return 0.5 * self.ramp + (t - self.ramp), 1.0

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Joint positions, joint velocities and progress in [0, 1] at real time t."""
        s, rate = self.warp(t)
        if len(self.knots) < 2:
            return self.waypoints[-1], np.zeros(self.waypoints.shape[1]), 1.0
        k = min(int(np.searchsorted(self.knots, s, side="right")) - 1, len(self.knots) - 2)
        span = self.knots[k + 1] - self.knots[k]
        frac = (s - self.knots[k]) / span
        delta = self.waypoints[k + 1] - self.waypoints[k]
        progress = s / self.nominal if self.nominal > 0 else 1.0
        return self.waypoints[k] + frac * delta, delta / span * rate, progress
