"""The sim backend and the arm and camera drivers, built the way a robot profile builds them."""

from __future__ import annotations

import numpy as np
import pytest

from harvest_bt.robots.interfaces.arm import Arm, MotionState
from harvest_bt.robots.interfaces.camera import Camera
from harvest_bt.sim import ur5
from harvest_bt.sim.backend import PybulletBackend, PybulletParams
from harvest_bt.sim.drivers.arm import SimArmParams, SimUR5Driver
from harvest_bt.sim.drivers.camera import SimCameraParams, SimFarCameraDriver, SimHandCameraDriver

from harvest_bt.drivers import DriverEntry
from harvest_bt.errors import ConfigError, Location
from harvest_bt.robot import DriverConfig, Profile, Robot


def config(capability: str, name: str, cls: type, params) -> DriverConfig:
    target = f"{cls.__module__}:{cls.__name__}"
    return DriverConfig(capability, DriverEntry(name, capability, target), cls, params, Location("test"))


def profile(**arm_params) -> Profile:
    return Profile(
        "sim_test", "test.yaml", tick_hz=25.0,
        simulation=config("simulation", "sim.pybullet", PybulletBackend, PybulletParams()),
        drivers={
            "arm": config("arm", "sim.ur5", SimUR5Driver, SimArmParams(**arm_params)),
            "far_camera": config("far_camera", "sim.far_camera", SimFarCameraDriver, SimCameraParams()),
            "hand_camera": config("hand_camera", "sim.hand_camera", SimHandCameraDriver, SimCameraParams()),
        })


def test_a_profile_builds_the_scene_arm_and_cameras():
    robot = Robot(profile(tool_offset_m=0.15, envelope_length_m=0.1), "strawberry_standard", seed=2,
                  scenario_overrides={"robot_base.yaw_deg": "30"})
    try:
        scene = robot.backend.scene
        arm, far, hand = robot.drivers["arm"], robot.drivers["far_camera"], robot.drivers["hand_camera"]
        assert isinstance(arm, Arm) and isinstance(far, Camera) and isinstance(hand, Camera)
        np.testing.assert_allclose(arm.base, ur5.base_transform((0.0, 0.0, 0.7), 30.0))
        assert far.capture().rgb.shape == (240, 320, 3)
        np.testing.assert_allclose(hand.capture().pose[:3, 3], (arm.flange_pose() @ ur5.translation(
            scene.scenario.cameras.hand.offset))[:3, 3])
        checker = arm.collision_world()
        assert checker.is_valid(arm.home) and checker is arm.collision_world()
        arm.follow_trajectory([arm.home + 0.2])
        robot.advance_to(2.0)
        assert arm.status().state is MotionState.SUCCEEDED
        assert scene.world.time == pytest.approx(2.0)
        metrics = robot.metrics()
        assert metrics["fruits"] == 6 and metrics["ripe"] == 4 and metrics["detached"] == 0
    finally:
        robot.close()


def test_a_simulated_robot_needs_a_scenario():
    with pytest.raises(ConfigError, match="a simulated robot needs a scenario"):
        Robot(profile(), None)
