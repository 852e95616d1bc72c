"""Static props of a harvesting scene: the floor, a crate to deposit into and the arm's pedestal.

All props are static bodies (mass 0) with matching collision and visual shapes, so cameras see
what the physics and the collision copy use.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

FLOOR_RGBA = (0.55, 0.52, 0.45, 1.0)
CRATE_RGBA = (0.20, 0.35, 0.75, 1.0)
PEDESTAL_RGBA = (0.35, 0.35, 0.38, 1.0)


@dataclass(frozen=True)
class Crate:
    """An open box: ``position`` is the centre of its floor's underside, ``size`` its outer (x, y, z)."""

    body: int
    position: tuple[float, float, float]
    size: tuple[float, float, float]
    wall: float

    def contains(self, point: np.ndarray | tuple[float, float, float]) -> bool:
        """True if ``point`` lies inside the crate's inner volume (between its walls, below the rim)."""
        x, y, z = (float(v) for v in point)
        cx, cy, cz = self.position
        sx, sy, sz = self.size
        inner_x, inner_y = sx / 2.0 - self.wall, sy / 2.0 - self.wall
        return abs(x - cx) <= inner_x and abs(y - cy) <= inner_y and cz + self.wall <= z <= cz + sz

    @property
    def drop_point(self) -> np.ndarray:
        """A point above the crate's centre, at its rim: where to release a fruit."""
        cx, cy, cz = self.position
        return np.array([cx, cy, cz + self.size[2]])


def _boxes(client: int, halves: list[list[float]], centres: list[list[float]], rgba: tuple, base: list[float]) -> int:
    """One static body made of boxes (centres relative to ``base``), visual and collision alike."""
    collision = p.createCollisionShapeArray([p.GEOM_BOX] * len(halves), halfExtents=halves,
                                            collisionFramePositions=centres, physicsClientId=client)
    visual = p.createVisualShapeArray([p.GEOM_BOX] * len(halves), halfExtents=halves,
                                      visualFramePositions=centres, rgbaColors=[list(rgba)] * len(halves),
                                      physicsClientId=client)
    return p.createMultiBody(0.0, collision, visual, base, physicsClientId=client)


def add_floor(client: int, size: float = 10.0) -> int:
    """A collision plane at z = 0 with a thin visual slab (the tiny renderer draws boxes, not planes)."""
    collision = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[size / 2, size / 2, 0.001],
                                 visualFramePosition=[0, 0, -0.001], rgbaColor=list(FLOOR_RGBA),
                                 physicsClientId=client)
    return p.createMultiBody(0.0, collision, visual, [0, 0, 0], physicsClientId=client)


def add_crate(client: int, position: tuple[float, float, float], size: tuple[float, float, float],
              wall: float = 0.01) -> Crate:
    """An open crate: a floor slab and four walls of thickness ``wall``."""
    sx, sy, sz = size
    hw = wall / 2.0
    halves = [
        [sx / 2, sy / 2, hw],
        [hw, sy / 2, sz / 2], [hw, sy / 2, sz / 2],
        [sx / 2 - wall, hw, sz / 2], [sx / 2 - wall, hw, sz / 2],
    ]
    centres = [
        [0, 0, hw],
        [sx / 2 - hw, 0, sz / 2], [-(sx / 2 - hw), 0, sz / 2],
        [0, sy / 2 - hw, sz / 2], [0, -(sy / 2 - hw), sz / 2],
    ]
    body = _boxes(client, halves, centres, CRATE_RGBA, list(position))
    return Crate(body, tuple(position), tuple(size), wall)


def add_pedestal(client: int, top: tuple[float, float, float], radius: float = 0.075) -> int | None:
    """A column from the floor up to ``top`` (where the arm's base stands); None at floor level.

    Round and as wide as the UR5's base (149 mm): the upper arm's housing passes 81 mm from the base
    axis when it points down past the column to the ground, which a wider mount would block.
    """
    height = float(top[2])
    if height <= 1e-6:
        return None
    collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=height, rgbaColor=PEDESTAL_RGBA,
                                 physicsClientId=client)
    return p.createMultiBody(0.0, collision, visual, [top[0], top[1], height / 2.0], physicsClientId=client)