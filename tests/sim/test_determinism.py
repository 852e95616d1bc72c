"""Same seed, same world: the state hash after the arm has moved repeats bit for bit."""

from __future__ import annotations

import numpy as np

from harvest_bt.robots.interfaces.arm import MotionState
from harvest_bt.sim.drivers.arm import SimArm, SimArmParams
from harvest_bt.sim.drivers.camera import Optics, fixed_camera
from harvest_bt.sim.scenario import load_scenario
from harvest_bt.sim.scene import build_scene

from tests.sim.conftest import run_until_done


def episode(seed: int) -> tuple[str, list[MotionState], bytes]:
    """Build the standard strawberry scene, move the arm three ways, return the hash, outcomes, an image."""
    scene = build_scene(load_scenario("strawberry_standard"), seed=seed)
    world = scene.world
    try:
        arm = SimArm(world, scene.robot_base, SimArmParams(tool_offset_m=0.15), supports=scene.supports)
        outcomes = []
        world.step(48)
        arm.follow_trajectory([arm.home + np.array([-0.9, 0.3, -0.4, 0.2, 0.0, 0.5])])
        run_until_done(world, arm)
        outcomes.append(arm.status().state)
        arm.move_linear((0, 0, 1), 0.05, 0.05, frame="tool")
        run_until_done(world, arm)
        outcomes.append(arm.status().state)
        arm.rotate_tool((0, 0, 1), 0.5, 1.0)
        run_until_done(world, arm)
        outcomes.append(arm.status().state)
        far = scene.scenario.cameras.far
        image = fixed_camera(world, far.position, far.target, Optics(64, 48, far.fov_deg)).capture().rgb.tobytes()
        return world.state_hash(), outcomes, image
    finally:
        world.close()


def test_same_seed_gives_the_same_state_hash():
    first, again = episode(7), episode(7)
    assert first[1] == [MotionState.SUCCEEDED] * 3
    assert first == again


def test_another_seed_gives_another_world():
    assert episode(7)[0] != episode(8)[0]
