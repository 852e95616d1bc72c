"""Mounting a simulated gripper on the arm's flange: what every gripper driver does the same way.

A gripper driver is built after the arm (``robot.drivers["arm"]``); its model is welded to the
flange, the arm's tool offset must put the TCP on the gripper's grasp centre, the arm ignores the
gripper's contacts (they are not arm collisions), the two never collide with each other (the weld
only filters the flange link, and a palm overlapping the last wrist link would fight the weld), and
the crop watches the gripper (the plant yields as it arrives, grip forces are checked).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import pybullet as p

from harvest_bt.errors import ConfigError, Location, Problem


def mounting_arm(robot: Any, driver: str) -> Any:
    """The arm a gripper driver mounts on; a located error if the profile lists none before it."""
    arm = robot.drivers.get("arm")
    if arm is None:
        raise ConfigError(Problem(Location(robot.profile.file), f"the gripper '{driver}' mounts on the arm: "
                                  "list 'arm' before 'gripper' in the profile"))
    return arm


def model_fields(params: Any, model_params: type) -> dict[str, Any]:
    """The fields of a driver's profile parameters that belong to the gripper model."""
    return {f.name: getattr(params, f.name) for f in fields(model_params)}


def attach(robot: Any, arm: Any, body: int, tcp_local: tuple[float, float, float],
           watch_extras: dict[str, Any] | None = None) -> None:
    """Check the TCP, let the arm ignore the gripper, and have the crop watch it."""
    tcp = tcp_local[2]
    if abs(arm.params.tool_offset_m - tcp) > 1e-6:
        raise ConfigError(Problem(robot.profile.drivers["arm"].loc, f"the arm's tool_offset_m is "
                                  f"{arm.params.tool_offset_m} m but the gripper's grasp centre is {tcp:.6g} m "
                                  f"from the flange: set tool_offset_m: {tcp:.6g}"))
    arm.allow_contact(body)
    ignore_arm_collisions(arm, body)
    crop = robot.backend.scene.crop
    if hasattr(crop, "watch"):
        crop.watch(body, tcp_local=tcp_local, **(watch_extras or {}))


def ignore_arm_collisions(arm: Any, body: int) -> None:
    """No collisions between a flange-mounted tool and any arm link."""
    client = arm.world.client
    for link in range(-1, p.getNumJoints(arm.body, physicsClientId=client)):
        for own in range(-1, p.getNumJoints(body, physicsClientId=client)):
            p.setCollisionFilterPair(arm.body, body, link, own, 0, physicsClientId=client)
