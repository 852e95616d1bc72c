"""What every crop module does the same way: read its scenario fields, draw its disturbances.

``dataclass_from_mapping`` (``harvest_bt.typecheck``) builds their ``Layout`` from a scenario mapping.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from harvest_bt.sim.world import SimWorld

def field_of(obj: Any, key: str, default: Any = None) -> Any:
    """``obj[key]`` of a mapping or ``obj.key`` of an object (a parsed scenario or a plain dict)."""
    if obj is None:
        return default
    if isinstance(obj, Mapping):
        return obj.get(key, default)
    return getattr(obj, key, default)


def draw(world: SimWorld, rng_range: tuple[float, float]) -> float:
    """One value uniform in ``[lo, hi]`` from the world's seeded generator (``lo`` if the range is empty)."""
    lo, hi = rng_range
    return float(world.rng.uniform(lo, hi)) if hi > lo else float(lo)


def disturbance_ranges(disturbances: Any, defaults: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """The crop's ``[lo, hi]`` disturbance ranges: its defaults, overridden by the scenario's knobs."""
    ranges = dict(defaults)
    for key in defaults:
        value = field_of(disturbances, key)
        if value is not None:
            ranges[key] = (float(value[0]), float(value[1])) if isinstance(value, (list, tuple)) else (float(value),) * 2
    return ranges


def grasp_centre(pos: Sequence[float], matrix: Sequence[float], tcp_local: Any) -> tuple[float, float, float]:
    """A watched link's grasp centre in the world, from its position, pybullet's row-major rotation
    9-tuple and the centre in the link frame, in plain floats (a per-step test: numpy's per-call
    overhead costs more than the sums; they are the arrays' sums up to the last bit of rounding)."""
    lx, ly, lz = tcp_local.tolist()
    m = matrix
    return (pos[0] + (m[0] * lx + m[1] * ly + m[2] * lz), pos[1] + (m[3] * lx + m[4] * ly + m[5] * lz),
            pos[2] + (m[6] * lx + m[7] * ly + m[8] * lz))


def points_near(points: Sequence[tuple[float, float, float]], centres: Sequence[tuple[float, float, float]],
                radius: float) -> list[bool]:
    """Per point: is any of ``centres`` within ``radius`` of it? Plain floats, as ``grasp_centre``;
    only a point exactly on the sphere could come out differently from the array test."""
    near = [False] * len(points)
    r2 = radius ** 2
    for tx, ty, tz in centres:
        for i, (rx, ry, rz) in enumerate(points):
            dx, dy, dz = rx - tx, ry - ty, rz - tz
            if dx * dx + dy * dy + dz * dz < r2:
                near[i] = True
    return near


class NearTest:
    """``points_near`` for fixed ``points`` and ``radius``, skipping the centres far from them all.

    A centre more than ``radius`` + ``margin_m`` beyond the sphere that bounds the points is within
    ``radius`` of none of them, and the margin is far above the rounding of the plain-float sums, so
    leaving it out changes no answer (a NaN centre, never near, is left out too)."""

    def __init__(self, points: Sequence[tuple[float, float, float]], radius: float, margin_m: float = 1e-6) -> None:
        self.points, self.radius = list(points), radius
        n = max(1, len(self.points))
        self._centre = tuple(sum(q[k] for q in self.points) / n for k in range(3))
        self._reach = max((distance(q, self._centre) for q in self.points), default=0.0) + radius + margin_m
        self._reach2 = self._reach * self._reach

    def beyond(self, position: Sequence[float], lever: float) -> bool:
        """Is every centre within ``lever`` of ``position`` (a grasp centre ``lever`` from its link frame's
        origin) far from all the points, so that the centre need not be computed?"""
        dx, dy, dz = position[0] - self._centre[0], position[1] - self._centre[1], position[2] - self._centre[2]
        return dx * dx + dy * dy + dz * dz > (self._reach + lever) ** 2

    def __call__(self, centres: Sequence[tuple[float, float, float]]) -> list[bool]:
        cx, cy, cz = self._centre
        close = []
        for t in centres:
            dx, dy, dz = t[0] - cx, t[1] - cy, t[2] - cz
            if dx * dx + dy * dy + dz * dz <= self._reach2:
                close.append(t)
        return points_near(self.points, close, self.radius) if close else [False] * len(self.points)


NEAR_TIE_M = 1e-9
"""How near a limit a plain-float distance must lie for ``tie_safe`` to ask for the numpy one: plain
sums and numpy's (BLAS, with fused multiply-adds) differ by a few units in the last place, about 1e-16 m
for the lengths here."""


def distance(a: Sequence[float], b: Sequence[float] = (0.0, 0.0, 0.0)) -> float:
    """|a - b| of two 3-vectors (|a| without ``b``), in plain floats."""
    dx, dy, dz = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def tie_safe(plain: float, limits: Sequence[float], exact: Callable[[], float]) -> float:
    """A distance that compares with each of ``limits`` as ``exact()`` does: ``plain`` (the distance in
    plain floats) unless it lies within ``NEAR_TIE_M`` of one of them, else ``exact()`` (the numpy figure
    the model has always compared). Only for comparing with those limits: its last bits may be plain's."""
    for limit in limits:
        if abs(plain - limit) <= NEAR_TIE_M:
            return float(exact())
    return plain


def at_rest(lin: Sequence[float], ang: Sequence[float]) -> bool:
    """A body's linear and angular speed (pybullet's base velocity) are below 5 mm/s and 0.05 rad/s."""
    return (tie_safe(distance(lin), (0.005,), lambda: np.linalg.norm(lin)) < 0.005
            and tie_safe(distance(ang), (0.05,), lambda: np.linalg.norm(ang)) < 0.05)


class EffectorsNow:
    """The watched effectors in one physics step: their grasp centres in plain floats, and their numpy
    frames, built on first use by ``build_frames()`` (each a crop's own tuple, whose item ``tcp_item``
    is the grasp centre), so a step where no check needs them never builds them."""

    def __init__(self, centres: list[tuple[float, float, float]], build_frames: Callable[[], list],
                 tcp_item: int) -> None:
        self.centres, self._build, self._tcp_item = centres, build_frames, tcp_item
        self._frames: list | None = None

    @property
    def frames(self) -> list:
        if self._frames is None:
            self._frames = self._build()
        return self._frames

    def within(self, index: int, point: Sequence[float], limit: float) -> bool:
        """``np.linalg.norm(tcp - point) < limit`` for effector ``index``, as the arrays decide it: in
        plain floats unless the distance lies a hair from the limit (``tie_safe``)."""
        return tie_safe(distance(self.centres[index], point), (limit,),
                        lambda: np.linalg.norm(self.frames[index][self._tcp_item] - np.asarray(point))) < limit

    def any_within(self, point: Sequence[float], limit: float) -> bool:
        return any(self.within(i, point, limit) for i in range(len(self.centres)))
