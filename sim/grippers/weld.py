"""Fixing a tool's base to a mount link (the arm's flange) or to the world, as every gripper model does."""

from __future__ import annotations

import pybullet as p

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]

WELD_MAX_FORCE_N = 2000.0
"""Strong enough to carry the tool through the arm's accelerations without visible give."""


def weld(client: int, body: int, mount: tuple[int, int] | None, offset: Pose) -> int:
    """A fixed constraint holding ``body``'s base at ``offset`` in the mount link's frame, or at the
    world pose ``offset`` when ``mount`` is None; returns the constraint id."""
    position, orientation = offset
    if mount is None:
        c = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                               childFrameOrientation=orientation, physicsClientId=client)
    else:
        parent, link = mount
        c = p.createConstraint(parent, link, body, -1, p.JOINT_FIXED, [0, 0, 0], position, [0, 0, 0],
                               parentFrameOrientation=orientation, physicsClientId=client)
    p.changeConstraint(c, maxForce=WELD_MAX_FORCE_N, physicsClientId=client)
    return c
