"""What a detector reports, and the backend interface the ``detect`` leaf plugs detectors into.

A backend turns one camera ``Frame`` into ``Detection``s: label (``ripe`` or ``unripe``), the
fruit's estimated centre in world coordinates and its radius, from the image alone (no ground
truth). Backends are registered by name in ``BACKENDS`` (``"module:Class"``, imported on use), so
a learned detector (torch) can replace colour segmentation without touching the leaf.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from harvest_bt.robots.interfaces.camera import Frame

BACKENDS = {"colour": "harvest_bt.behaviours.detect.colour:ColourDetector"}


@dataclass(frozen=True)
class Detection:
    """One fruit seen in one frame."""

    label: str  # "ripe" or "unripe"
    position: tuple[float, float, float]  # estimated centre, world frame, metres
    radius: float  # metres
    pixel: tuple[float, float]  # (u, v) centroid of the visible blob
    area_px: int

    def as_target(self) -> dict[str, Any]:
        """The blackboard form: plain JSON-able values (targets appear in traces)."""
        return {"label": self.label, "position": [round(c, 5) for c in self.position],
                "radius": round(self.radius, 5), "pixel": [round(c, 1) for c in self.pixel],
                "area_px": self.area_px}


class DetectorBackend(ABC):
    """Turns a frame into detections. Built once per leaf with the leaf's crop settings."""

    @abstractmethod
    def detect(self, frame: Frame) -> list[Detection]:
        """Every fruit visible in the frame, ripe and unripe."""


def load_backend(name: str) -> type[DetectorBackend]:
    module_name, _, class_name = BACKENDS[name].partition(":")
    return getattr(importlib.import_module(module_name), class_name)


def camera_points(frame: Frame, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Back-project pixels to 3-D points in the camera's optical frame (N x 3)."""
    k = frame.intrinsics
    z = frame.depth[rows, cols].astype(np.float64)
    return np.column_stack(((cols - k.cx) * z / k.fx, (rows - k.cy) * z / k.fy, z))


def fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Least-squares sphere through surface points: |p|^2 = 2 c.p + (r^2 - |c|^2), linear in c.

    Works on the visible cap only, so a partly occluded fruit still gets its true centre.
    Returns None when the points cannot determine a sphere (too few, or nearly planar).
    """
    if len(points) < 10:
        return None
    a = np.column_stack((2.0 * points, np.ones(len(points))))
    b = np.einsum("ij,ij->i", points, points)
    solution, _, rank, singular = np.linalg.lstsq(a, b, rcond=None)
    if rank < 4 or singular[-1] < 1e-9 * singular[0]:
        return None
    centre = solution[:3]
    radius_sq = solution[3] + centre @ centre
    return (centre, float(np.sqrt(radius_sq))) if radius_sq > 0 else None
