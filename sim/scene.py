"""Build an episode's world from a scenario: floor, pedestal, crate and the crop, in a fixed order.

The arm, gripper and cameras are drivers and are added afterwards by the robot profile; they find
what they need here (``Scene.robot_base``, ``Scene.supports``, ``Scene.scenario.cameras``). Building
draws from ``world.rng`` only inside the crop module, after the props, so a seed fixes the scene.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from harvest_bt.sim import props, ur5
from harvest_bt.sim.scenario import CROP_PACKAGE, RobotBase, Scenario
from harvest_bt.sim.world import SimWorld


@dataclass
class Scene:
    """The built world of one episode.

    Attributes:
        world: the physics and collision clients, clock, rng and fruit ground truth.
        scenario: what it was built from.
        floor: the floor body.
        pedestal: the column under the arm's base (None if the base is at floor level).
        crate: the crate fruit is deposited in: the scenario's, or the one the crop module builds.
        crop: whatever the crop module's ``build`` returned (its plant model).
        robot_base: 4x4 world pose of the arm's base frame.
    """

    world: SimWorld
    scenario: Scenario
    floor: int
    pedestal: int | None
    crate: props.Crate | None
    crop: Any
    robot_base: np.ndarray

    @property
    def supports(self) -> tuple[int, ...]:
        """Bodies the arm's base stands on: contacts of the base with them are not collisions."""
        return (self.floor,) if self.pedestal is None else (self.floor, self.pedestal)


def robot_base_pose(base: RobotBase) -> np.ndarray:
    """World pose of the arm's base frame from the scenario's ``robot_base``."""
    return ur5.base_transform(base.position, base.yaw_deg)


def build_scene(scenario: Scenario, seed: int = 0, physics_hz: float = 240.0, gui: bool = False) -> Scene:
    """A new world with the scenario's props and crop (the drivers come next)."""
    world = SimWorld(physics_hz=physics_hz, seed=seed, gui=gui)
    try:
        floor = props.add_floor(world.client)
        pedestal = props.add_pedestal(world.client, scenario.robot_base.position)
        crate = None
        if scenario.crate is not None:
            crate = props.add_crate(world.client, scenario.crate.position, scenario.crate.size)
        crop = importlib.import_module(f"{CROP_PACKAGE}.{scenario.crop}").build(world, scenario)
        crate = crate or getattr(crop, "crate", None)  # a crop may bring its own crate
    except BaseException:
        world.close()
        raise
    return Scene(world, scenario, floor, pedestal, crate, crop, robot_base_pose(scenario.robot_base))
