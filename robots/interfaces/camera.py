"""Capability interface of an RGB-D camera, fixed in the world or carried by the arm.

A ``Frame`` holds what a real RGB-D camera delivers: colour, metric depth, pinhole intrinsics and
the camera's pose at the moment of capture. The optical frame follows OpenCV: x to the right of the
image, y down, z forward along the optical axis; ``depth[v, u]`` is the z coordinate (metres) of
the surface seen at pixel column ``u``, row ``v``, whose centre is at (u, v) in pixel coordinates.

Ground-truth segmentation is deliberately not part of ``Camera``: only simulated cameras have it
(``SegmentationTruth``), and only tests and benchmarks may use it to score perception.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels (square pixels, no distortion in simulation)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def matrix(self) -> np.ndarray:
        """The 3x3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Frame:
    """One capture: ``rgb`` HxWx3 uint8, ``depth`` HxW float metres, ``pose`` camera-to-world 4x4."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: Intrinsics
    pose: np.ndarray
    stamp: float

    def pixel_to_world(self, u: float, v: float, depth: float | None = None) -> np.ndarray:
        """World point seen at pixel (u, v), at ``depth`` or at the measured depth of that pixel."""
        k = self.intrinsics
        z = float(self.depth[int(round(v)), int(round(u))]) if depth is None else float(depth)
        point = np.array([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z, 1.0])
        return (self.pose @ point)[:3]

    def world_to_pixel(self, point: np.ndarray) -> tuple[float, float, float]:
        """Pixel (u, v) and depth z of a world point (z <= 0: behind the camera)."""
        k = self.intrinsics
        rot, origin = self.pose[:3, :3], self.pose[:3, 3]
        x, y, z = rot.T @ (np.asarray(point, dtype=float) - origin)
        return k.fx * x / z + k.cx, k.fy * y / z + k.cy, float(z)


class Camera(ABC):
    """An RGB-D camera; ``capture`` returns the current image (a sensor read, not a motion)."""

    @abstractmethod
    def capture(self) -> Frame:
        """Take an image now."""


class SegmentationTruth(ABC):
    """Simulated cameras only: the true object under each pixel, for scoring perception in tests."""

    @abstractmethod
    def truth_segmentation(self) -> np.ndarray:
        """HxW int array of body ids (-1 for background) for the latest ``capture()``."""
