"""The pepper paper's parallel gripper: commanded widths, the 17.3 N peduncle grasp, centring."""

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.sim.drivers.parallel_jaw import SimParallelJaw
from harvest_bt.sim.world import SimWorld

from test_pepper_rig import contact_force, rig


@pytest.mark.parametrize("width_mm", [4.0, 15.0, 28.0])
def test_jaws_reach_the_commanded_width(width_mm):
    world = SimWorld(seed=0)
    orn = p.getQuaternionFromEuler([-math.pi / 2, 0.3, 0.0])      # closing axis tilted: gravity along it
    gripper = SimParallelJaw(world, offset=((0.0, 0.0, 0.5), orn))
    gripper.move(width_mm / 1000.0, 17.3)
    world.step(2)
    assert gripper.is_moving()
    world.step(360)
    assert gripper.width() == pytest.approx(width_mm / 1000.0, abs=3e-4)
    assert not gripper.is_moving() and not gripper.holding()
    assert gripper.target_width() == pytest.approx(width_mm / 1000.0)
    q, _ = gripper.model.joint_state()
    assert abs(q[0] - q[1]) < 5e-4                                  # the rack keeps the jaws symmetric
    world.close()


def test_closing_speed_and_clamps():
    world = SimWorld(seed=0)
    gripper = SimParallelJaw(world, offset=((0.0, 0.0, 0.5), (0, 0, 0, 1)))
    gripper.move(0.0, 17.3)
    world.step(int(0.35 * 240))
    assert gripper.width() == pytest.approx(0.032 - 0.35 * 0.045, abs=1.5e-3)   # 45 mm/s of width
    gripper.move(0.5, 500.0)
    assert gripper.target_width() == pytest.approx(gripper.max_width_m)
    assert gripper.model.servo.force_limit == pytest.approx(gripper.force_range_n[1])
    world.close()


@pytest.mark.parametrize("stem_mm", [6.0, 9.5])
def test_grasps_the_peduncle_at_the_commanded_force(stem_mm):
    r = rig(seed=4, stem_mm=stem_mm)
    r.approach()
    r.grasp(17.3)
    body = r.fruit.truth.body
    for jaw in (0, 1):
        assert contact_force(r.world, r.gripper.body, jaw, body) == pytest.approx(17.3, abs=0.5)
    assert r.gripper.force() == pytest.approx(17.3, abs=0.2)
    assert r.gripper.holding() and not r.gripper.is_moving()
    assert r.gripper.width() == pytest.approx(stem_mm / 1000.0, abs=6e-4)      # minus the pads' give
    assert r.fruit.truth.attached
    r.world.close()


def test_an_off_centre_peduncle_is_pushed_onto_the_centre_line():
    r = rig(seed=5)
    r.approach(lateral_m=0.007)
    r.grasp()
    top, calyx = r.plant.peduncle_ends(r.fruit)
    tcp = r.gripper.model.tcp()
    axis = (calyx - top) / np.linalg.norm(calyx - top)
    offset = (tcp - top) - ((tcp - top) @ axis) * axis                # from the peduncle's axis to the TCP
    assert abs(offset @ r.rotation[:, 0]) < 1.5e-3
    assert r.plant.node_displacement(r.fruit) > 0.002                 # the plant gave way
    f_a = contact_force(r.world, r.gripper.body, 0, r.fruit.truth.body)
    f_b = contact_force(r.world, r.gripper.body, 1, r.fruit.truth.body)
    assert (f_a + f_b) / 2 == pytest.approx(17.3, abs=0.5)           # the squeeze is the motor's force
    r.world.close()


def test_open_and_stop():
    r = rig(seed=6)
    r.approach()
    r.grasp()
    r.gripper.open_fully()
    r.run(1.0)
    assert r.gripper.width() == pytest.approx(r.gripper.max_width_m, abs=3e-4)
    assert contact_force(r.world, r.gripper.body, 0, r.fruit.truth.body) == 0.0
    r.gripper.move(0.0, 17.3)
    r.run(0.2)
    r.gripper.stop()
    held = r.gripper.width()
    r.run(0.5)
    assert r.gripper.width() == pytest.approx(held, abs=3e-4) and not r.gripper.is_moving()
    r.world.close()


def test_an_open_idle_gripper_is_parked_and_its_jaws_stay_open_while_it_is_swung():
    """Open and idle, the jaws are held by pybullet's motors instead of the servo law (a cheaper step);
    a command hands them back to the law."""
    world = SimWorld(seed=0)
    orn = p.getQuaternionFromEuler([-math.pi / 2, 0.3, 0.0])      # closing axis tilted: gravity along it
    gripper = SimParallelJaw(world, offset=((0.0, 0.0, 0.5), orn))
    world.step(60)
    assert gripper.model.parked
    for i in range(240):                                          # swung 10 cm to and fro at 1 Hz
        world.step()
        x = 0.1 * math.sin(2.0 * math.pi * i / 240)
        gripper.model.set_world_pose((x, 0.0, 0.5), orn)
        assert gripper.width() == pytest.approx(gripper.max_width_m, abs=5e-4)
    assert gripper.model.parked and not gripper.is_moving() and not gripper.holding()
    assert abs(gripper.force()) < 2.0                             # the hold carries only the jaws' inertia
    gripper.move(0.0, 17.3)
    assert not gripper.model.parked
    world.step(int(0.35 * 240))
    assert gripper.width() == pytest.approx(0.032 - 0.35 * 0.045, abs=1.5e-3)   # at the servo's speed
    world.close()
