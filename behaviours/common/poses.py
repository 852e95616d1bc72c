"""Tool poses around a fruit: how the gripper faces it and where it stands off before approaching.

The tool's z axis is its approach direction (robots/interfaces/arm.py). A grasp pose puts the tool
centre point on the fruit's centre with z along the approach direction; the pre-grasp pose is the
same orientation backed off by ``standoff`` metres along -z.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def horizontal_from(base: Sequence[float], target: Sequence[float]) -> np.ndarray:
    """The horizontal unit vector from the robot's base towards the target (the default approach)."""
    direction = np.asarray(target, dtype=float) - np.asarray(base, dtype=float)
    direction[2] = 0.0
    norm = np.linalg.norm(direction)
    return direction / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0])


def facing(target: Sequence[float], approach: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """The 4x4 tool pose at ``target`` with z along ``approach`` and x as close to ``up`` as it can be.

    Keeping the tool's x axis up makes the gripper's finger layout the same for every fruit, so the
    tactile readings of one grasp mean the same as another's.
    """
    z = np.asarray(approach, dtype=float)
    z = z / np.linalg.norm(z)
    x = np.asarray(up, dtype=float) - np.dot(up, z) * z
    if np.linalg.norm(x) < 1e-6:  # approaching straight up or down: any x perpendicular to z
        x = np.cross(z, [0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, np.cross(z, x), z, target
    return pose


def backed_off(pose: np.ndarray, distance: float) -> np.ndarray:
    """The same orientation, ``distance`` metres back along the tool's -z."""
    out = pose.copy()
    out[:3, 3] = pose[:3, 3] - distance * pose[:3, 2]
    return out
