"""SimArm on the pybullet UR5: timed trajectories, Cartesian lines, tool rotations and failures."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.robots.interfaces.arm import MotionState
from harvest_bt.sim import ur5
from harvest_bt.sim.drivers.arm import SimArm, SimArmParams
from harvest_bt.sim.drivers.trajectory import TimedPath, segment_durations

from tests.sim.conftest import run_until_done

VMAX = ur5.MAX_SPEED


def test_timed_path_never_commands_more_than_the_limits():
    rng = np.random.default_rng(3)
    points = np.cumsum(rng.uniform(-0.8, 0.8, (12, 6)), axis=0)
    path = TimedPath.build(points, segment_durations(points, VMAX), ramp=0.2)
    ts = np.linspace(0.0, path.duration, 4000)
    samples = [path.sample(t) for t in ts]
    velocities = np.array([s[1] for s in samples])
    assert np.all(np.abs(velocities) <= VMAX * (1 + 1e-9))
    longest = np.abs(np.diff(points, axis=0)).max(axis=0) / VMAX
    assert path.nominal >= longest.max()  # no segment is faster than its slowest joint allows
    np.testing.assert_allclose(samples[-1][0], points[-1])
    np.testing.assert_allclose(samples[0][0], points[0])
    progress = [s[2] for s in samples]
    assert progress == sorted(progress) and progress[-1] == pytest.approx(1.0)


def test_trajectory_completes_in_sim_time_within_velocity_limits(world, arm):
    start = arm.joint_positions()
    mid = start + np.array([0.6, -0.2, 0.3, 0.3, 0.5, 1.5])
    goal = start + np.array([1.0, 0.2, -0.4, 0.6, 1.0, -1.5])
    peak = np.zeros(6)
    progress = []

    def watch():
        nonlocal peak
        peak = np.maximum(peak, np.abs(arm.joint_velocities()))
        progress.append(arm.progress())

    motion = arm.follow_trajectory([mid, goal])
    assert arm.status().state is MotionState.MOVING and arm.status().motion_id == motion
    steps = run_until_done(world, arm, each_step=watch)
    assert arm.status().state is MotionState.SUCCEEDED, arm.status().reason
    elapsed = steps * world.dt
    fastest = (np.abs(mid - start) / VMAX).max() + (np.abs(goal - mid) / VMAX).max()
    assert fastest < elapsed < fastest + arm.params.ramp_s + 0.3
    assert np.all(peak <= VMAX * (1 + 1e-6))
    assert np.abs(arm.joint_positions() - goal).max() <= arm.params.settle_tolerance_rad
    assert progress == sorted(progress) and arm.progress() == 1.0


def _line_samples(world, arm, direction, distance, speed, frame):
    start = arm.tool_pose()
    points = []
    arm.move_linear(direction, distance, speed, frame=frame)
    steps = run_until_done(world, arm, each_step=lambda: points.append(arm.tool_pose()[:3, 3]))
    return start, np.array(points), steps


def test_linear_move_is_straight_and_keeps_the_orientation(world, arm):
    start, points, steps = _line_samples(world, arm, (0, 0, 1), 0.12, 0.05, "tool")
    assert arm.status().state is MotionState.SUCCEEDED, arm.status().reason
    axis = start[:3, 2]
    offsets = points - start[:3, 3]
    along = offsets @ axis
    off_line = np.linalg.norm(offsets - np.outer(along, axis), axis=1)
    assert off_line.max() < 0.5e-3
    assert along[-1] == pytest.approx(0.12, abs=1e-3)
    np.testing.assert_allclose(arm.tool_pose()[:3, :3], start[:3, :3], atol=2e-3)
    speeds = np.linalg.norm(np.diff(points, axis=0), axis=1) / world.dt
    assert speeds.max() < 0.05 * 1.1
    assert steps * world.dt == pytest.approx(0.12 / 0.05 + arm.params.ramp_s, abs=0.3)


def test_linear_move_in_world_frame(world, arm):
    start, points, _ = _line_samples(world, arm, (1, 1, 0), 0.1, 0.1, "world")
    assert arm.status().state is MotionState.SUCCEEDED, arm.status().reason
    expected = start[:3, 3] + 0.1 * np.array([1, 1, 0]) / math.sqrt(2)
    np.testing.assert_allclose(points[-1], expected, atol=1e-3)


def test_rotate_tool_turns_about_the_tcp(world, arm):
    start = arm.tool_pose()
    arm.rotate_tool((1, 0, 0), math.radians(30), math.radians(45))
    run_until_done(world, arm)
    assert arm.status().state is MotionState.SUCCEEDED, arm.status().reason
    end = arm.tool_pose()
    assert np.linalg.norm(end[:3, 3] - start[:3, 3]) < 1e-3
    relative = start[:3, :3].T @ end[:3, :3]
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    np.testing.assert_allclose(relative, [[1, 0, 0], [0, c, -s], [0, s, c]], atol=2e-3)


def test_waypoint_beyond_a_joint_limit_fails_at_once(arm):
    arm.follow_trajectory([[7.0, 0, 0, 0, 0, 0]])
    status = arm.status()
    assert status.state is MotionState.FAILED
    assert status.reason == "joint limit: waypoint 0 has shoulder_pan_joint = 7.000 rad, outside [-6.283, 6.283]"


def test_rotation_past_the_wrist_limit_fails_with_joint_limit(arm):
    arm.rotate_tool((0, 0, 1), 3 * 2 * math.pi, 1.0)
    assert arm.status().state is MotionState.FAILED
    assert arm.status().reason.startswith("joint limit: the rotation leaves the joint limits at ")


def test_line_out_of_reach_fails_as_unreachable(arm):
    arm.move_linear((-1, 0, 0), 2.0, 0.1)  # outwards: the UR5 reaches about 0.85 m
    assert arm.status().state is MotionState.FAILED
    assert arm.status().reason.startswith("unreachable: the line leaves the workspace at ")


def test_malformed_commands_fail_with_a_reason(arm):
    arm.follow_trajectory([[0.0, 1.0]])
    assert "6 joints" in arm.status().reason
    arm.move_linear((0, 0, 0), 0.1, 0.1)
    assert "non-zero direction" in arm.status().reason


def test_arm_hitting_an_obstacle_fails_and_halts(world, arm):
    tcp = arm.tool_pose()[:3, 3]  # the tool points down at home
    half = [0.1, 0.1, 0.02]
    box = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=world.client),
                            -1, [tcp[0], tcp[1], tcp[2] - 0.05], physicsClientId=world.client)
    arm.move_linear((0, 0, -1), 0.3, 0.1)
    run_until_done(world, arm)
    status = arm.status()
    assert status.state is MotionState.FAILED
    assert status.reason.startswith(f"collision: arm link 'wrist_3_link' hit body {box} at ")
    world.step(120)
    assert np.abs(arm.joint_velocities()).max() < 0.05


def test_after_a_protective_stop_the_arm_backs_out_the_way_it_came(world, arm):
    tcp = arm.tool_pose()[:3, 3]
    start = arm.joint_positions()
    p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.1, 0.1, 0.02], physicsClientId=world.client),
                      -1, [tcp[0], tcp[1], tcp[2] - 0.05], physicsClientId=world.client)
    arm.move_linear((0, 0, -1), 0.3, 0.1)
    run_until_done(world, arm)
    stopped = arm.tool_pose()[:3, 3]
    assert arm.status().reason.startswith("collision")
    arm.move_linear((0, 0, -1), 0.01, 0.1)                 # pressing on: still stopped at once
    run_until_done(world, arm)
    assert arm.status().reason.startswith("collision")
    arm.retreat(0.2)                                     # 0.2 s of the line at 0.1 m/s: 2 cm up
    run_until_done(world, arm)
    assert arm.status().state is MotionState.SUCCEEDED
    back = arm.tool_pose()[:3, 3]
    assert 0.015 < back[2] - stopped[2] < 0.025 and np.linalg.norm((back - stopped)[:2]) < 0.002
    arm.retreat(10.0)                                    # at most to where the motions began
    run_until_done(world, arm)
    assert np.abs(arm.joint_positions() - start).max() < 0.01
    arm.retreat(1.0)
    assert arm.status().state is MotionState.FAILED and "has not moved" in arm.status().reason


def test_stop_halts_the_motion(world, arm):
    arm.follow_trajectory([arm.joint_positions() + 1.0])
    world.step(60)
    arm.stop()
    status = arm.status()
    assert status.state is MotionState.IDLE and status.reason.startswith("stopped at ")
    held = arm.joint_positions()
    world.step(240)
    assert np.abs(arm.joint_positions() - held).max() < 0.02


def test_mounted_tool_rides_on_the_flange_without_counting_as_collision(world, arm):
    client = world.client
    half = [0.03, 0.03, 0.06]
    tool = p.createMultiBody(0.5, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client),
                             -1, [0, 0, 2], physicsClientId=client)
    arm.mount(tool, ur5.translation((0, 0, 0.05)))  # overlaps the wrist: contacts must not fail motions
    arm.follow_trajectory([arm.joint_positions() + np.array([0.5, 0.2, -0.2, 0.3, 0.4, 0.8])])
    run_until_done(world, arm)
    assert arm.status().state is MotionState.SUCCEEDED, arm.status().reason
    position = p.getBasePositionAndOrientation(tool, physicsClientId=client)[0]
    expected = (arm.flange_pose() @ ur5.translation((0, 0, 0.05)))[:3, 3]
    np.testing.assert_allclose(position, expected, atol=3e-3)


def test_line_across_the_wrist_singularity_fails(world):
    near_singular = np.degrees([0.0, -1.2, 1.5, -0.5, 0.01, 0.0])  # wrist 2 at 0.6 deg: wrists 1 and 3 align
    arm = SimArm(world, ur5.base_transform((0, 0, 0.6), 0), SimArmParams(tool_offset_m=0.15,
                                                                        home_deg=tuple(near_singular)))
    arm.move_linear((0, 1, 0), 0.1, 0.1)
    assert arm.status().state is MotionState.FAILED
    assert arm.status().reason.startswith("singularity: the line needs a ")
