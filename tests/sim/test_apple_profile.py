"""The sim_apple profile builds through Robot: arm, four-finger gripper on the flange, taxels, cameras."""

from pathlib import Path

import numpy as np
import pytest

from harvest_bt.robot import Robot, load_profile
from harvest_bt.errors import ConfigError
from harvest_bt.robots.interfaces.arm import Arm
from harvest_bt.robots.interfaces.four_finger import FourFingerGripper
from harvest_bt.robots.interfaces.taxels import TaxelSensor

PROFILE = Path(__file__).resolve().parents[2] / "robots" / "sim_apple.yaml"


@pytest.fixture
def robot():
    r = Robot(load_profile(PROFILE), "apple_standard", seed=4)
    yield r
    r.close()


def test_the_profile_builds_the_apple_robot(robot):
    arm, gripper, tactile = robot.drivers["arm"], robot.drivers["gripper"], robot.drivers["tactile"]
    assert isinstance(arm, Arm) and isinstance(gripper, FourFingerGripper) and isinstance(tactile, TaxelSensor)
    assert gripper.max_pressure_mpa == 0.31
    np.testing.assert_allclose(arm.fk(arm.joint_positions())[:3, 3], gripper.model.tcp(), atol=2e-3)
    assert robot.backend.scene.crop.watched[0].body == gripper.body
    assert len(robot.backend.scene.crop.watched[0].fingers) == 4
    assert robot.drivers["far_camera"].capture().rgb.shape == (240, 320, 3)
    metrics = robot.metrics()
    assert metrics["fruits"] == 4 and metrics["ripe"] == 3 and metrics["detached"] == 0
    assert robot.drivers["workcell"].crate().size == (0.40, 0.30, 0.15)


def test_fingers_move_per_finger_without_blocking(robot):
    gripper, tactile = robot.drivers["gripper"], robot.drivers["tactile"]
    gripper.set_servo_angle(2, 90.0)
    assert gripper.is_moving()
    robot.advance_to(0.15)
    angles = gripper.servo_angles_deg()
    assert 0.0 < angles[2] < 90.0 and np.all(angles[[0, 1, 3]] < 0.5)    # 300 deg/s: not there yet
    robot.advance_to(0.6)
    assert not gripper.is_moving() and gripper.servo_angles_deg()[2] == pytest.approx(90.0, abs=0.5)
    assert gripper.closing_positions_m()[2] == pytest.approx(gripper.model.params.pinion_radius_m * np.pi / 2, rel=0.01)
    gripper.set_closing_m([None, 0.01, None, None])
    gripper.stop()
    assert not gripper.is_moving()
    gripper.safe_stop()
    robot.advance_to(1.2)
    assert np.all(gripper.servo_angles_deg() < 0.5)
    frame = tactile.latest()
    assert frame is not None and frame.seq == pytest.approx(1.2 / 0.06, abs=1)
    assert np.all(tactile.finger_pressure_mpa() == 0.0)


def test_a_tool_offset_off_the_grasp_centre_is_an_error(tmp_path):
    text = PROFILE.read_text().replace("tool_offset_m: 0.0545", "tool_offset_m: 0.1")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="set tool_offset_m: 0.0545"):
        Robot(load_profile(path), "apple_standard")
