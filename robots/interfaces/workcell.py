"""Capability interface of the work cell: the fixed places a mission uses, such as the crate.

These are installation facts (where the crate stands), known to the robot as a real cell is
surveyed once, not things the robot perceives; the fruit are never described here.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Bin:
    """An open container: ``position`` is the centre of its floor, ``size`` its outer x, y, z (m)."""

    position: tuple[float, float, float]
    size: tuple[float, float, float]

    @property
    def drop_point(self) -> np.ndarray:
        """Above the centre of the opening, at rim height."""
        x, y, z = self.position
        return np.array([x, y, z + self.size[2]])

    def contains(self, point: np.ndarray) -> bool:
        """True if ``point`` is inside the container's footprint, below its rim."""
        x, y, z = (float(v) for v in point)
        cx, cy, cz = self.position
        sx, sy, sz = self.size
        return abs(x - cx) <= sx / 2 and abs(y - cy) <= sy / 2 and cz <= z <= cz + sz


class Workcell(ABC):
    """Where things are in the cell."""

    @abstractmethod
    def crate(self) -> Bin:
        """The container harvested fruit go into."""
