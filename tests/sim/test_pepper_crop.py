"""The sweet-pepper world: build, colours, the recovery chute and basket, scenario, profile, determinism."""

import colorsys

import numpy as np
import pybullet as p
import pytest

from harvest_bt.robot import Robot, load_profile
from harvest_bt.robots.interfaces.cutter import Cutter
from harvest_bt.robots.interfaces.jaw_sensors import JawSensors
from harvest_bt.robots.interfaces.parallel_gripper import ParallelGripper
from harvest_bt.sim.crops import sweet_pepper
from harvest_bt.sim.scenario import load_scenario
from harvest_bt.sim.world import SimWorld

from test_pepper_rig import rig

PROFILE = "robots/sim_pepper.yaml"
PUSH_N = 0.1


def test_build_counts_sizes_poses_and_colours():
    world = SimWorld(seed=7)
    plant = sweet_pepper.build(world, {"fruits": {"count": 6, "ripe_fraction": 0.5},
                                       "disturbances": {"peduncle_tilt_deg": [10, 30], "stem_diameter_mm": [6, 10]}})
    assert len(world.fruits) == 6 and sum(f.ripe for f in world.fruits) == 3
    for f in plant.fruits:
        e = f.truth.extra
        rgba = p.getVisualShapeData(f.truth.body, physicsClientId=world.client)[0][7]
        assert tuple(rgba) == pytest.approx(sweet_pepper.RIPE_RGBA if f.truth.ripe else sweet_pepper.UNRIPE_RGBA)
        assert 70 <= e["diameter_mm"] <= 90 and 150 <= e["mass_g"] <= 250
        assert 6 <= e["stem_diameter_mm"] <= 10 and 10 <= e["peduncle_tilt_deg"] <= 30
        tilt = np.degrees(np.arccos(e["peduncle_axis"][2]))
        assert tilt == pytest.approx(e["peduncle_tilt_deg"], abs=1e-6)
    world.step(240)
    for f in plant.fruits:                                          # dormant, untouched, at rest
        pos = p.getBasePositionAndOrientation(f.truth.body, physicsClientId=world.client)[0]
        assert np.linalg.norm(np.array(pos) - f.rest_position) < 1e-4 and not f.awake
        assert not p.getContactPoints(bodyA=f.truth.body, physicsClientId=world.client)
    with pytest.raises(ValueError, match="unknown sweet_pepper layout keys"):
        sweet_pepper.Layout.from_mapping({"rows": 2})
    world.close()


def test_a_fruit_that_goes_dormant_off_its_rest_pose_is_held_there_and_stays_asleep():
    """A steady push holds the awake fruit a fraction of a millimetre off its rest pose until it goes
    dormant: it is held where it rests, and stays dormant. (Held at its rest pose instead, it was
    snapped there, and the snap's load on the hold woke it at once; with its springs applied for the
    step after, the hold read no load then and woke it.)"""
    world = SimWorld(seed=7)
    plant = sweet_pepper.build(world, {"fruits": {"count": 1, "ripe_fraction": 1.0}})
    fruit = plant.fruits[0]
    world.step(24)
    world.keep_awake(fruit.truth.body)                              # a script knocks it, then leans on it
    for step in range(2400):
        pos = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0]
        force = 3.0 if step < 24 else PUSH_N
        p.applyExternalForce(fruit.truth.body, -1, [force, 0, 0], pos, p.WORLD_FRAME, physicsClientId=world.client)
        world.step()
        if step >= 24 and not fruit.awake:
            break
    held = np.array(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0])
    assert not fruit.awake and 1e-4 < np.linalg.norm(held - fruit.rest_position) < 1e-3
    for _ in range(240 * 3):                                        # its hold's first reading included
        world.step()
        assert not fruit.awake
    still = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0]
    assert np.linalg.norm(still - held) < 1e-6
    world.close()


def test_a_fruit_woken_at_a_sweep_and_at_rest_at_once_goes_dormant_and_stays_asleep():
    """Knocked for one step, the held fruit wakes at the sweep that reads its hold, is at rest at once,
    and goes dormant the step before a later sweep reads the new hold: that reading is its weight
    (with its springs applied for that step, it read nothing and the fruit woke again, every 0.2 s)."""
    world = SimWorld(seed=7)
    plant = sweet_pepper.build(world, {"fruits": {"count": 1, "ripe_fraction": 1.0}})
    fruit, sweep = plant.fruits[0], plant.params.sweep_steps
    world.step(sweep)
    world.keep_awake(fruit.truth.body)                              # a script knocks it in step 2 sweeps
    world.step(sweep - 1)
    pos = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0]
    p.applyExternalForce(fruit.truth.body, -1, [0, 0, -2.0], pos, p.WORLD_FRAME, physicsClientId=world.client)
    world.step()
    assert fruit.awake
    world.step(2 * sweep)
    assert not fruit.awake                                          # dormant after 2 sweeps at rest
    for _ in range(240 * 2):
        world.step()
        assert not fruit.awake
    world.close()


def test_colours_separate_unripe_fruit_from_the_plant_by_saturation():
    hsv = {name: colorsys.rgb_to_hsv(*rgba[:3]) for name, rgba in (
        ("ripe", sweet_pepper.RIPE_RGBA), ("unripe", sweet_pepper.UNRIPE_RGBA), ("leaf", sweet_pepper.LEAF_RGBA),
        ("stem", sweet_pepper.STEM_RGBA), ("peduncle", sweet_pepper.PEDUNCLE_RGBA))}
    plant = [hsv[k] for k in ("leaf", "stem", "peduncle")]
    assert hsv["unripe"][1] > 0.8 > 0.65 > max(s for _, s, _ in plant)
    assert hsv["unripe"][2] > max(v for _, _, v in plant)
    assert hsv["ripe"][0] < 0.02 and hsv["ripe"][1] > 0.9


def _released_over(r, point):
    """Cut the fruit, carry it in the jaws to ``point`` and let go; returns the world's events after."""
    r.approach()
    r.grasp()
    r.cut_through()
    assert not r.fruit.truth.attached
    r.cutter.retract()
    start = r.gripper.model.tcp()
    lift = start - 0.12 * r.rotation[:, 2] + np.array([0, 0, 0.05])
    r.glide(start, lift, 0.8)
    r.glide(lift, point, 3.0)
    r.run(1.0)                                                    # let the fruit stop swinging
    r.world.drain_events()
    r.gripper.open_fully()
    r.run(3.0)
    return r.world.drain_events()


def test_a_fruit_released_into_the_chute_slides_into_the_basket():
    r = rig(seed=31)
    events = _released_over(r, r.plant.chute.release_point)
    assert [e["event"] for e in events] == ["deposit"]
    assert r.fruit.truth.deposited and not r.fruit.truth.lost
    pos = p.getBasePositionAndOrientation(r.fruit.truth.body, physicsClientId=r.world.client)[0]
    assert r.plant.crate.contains(pos)
    r.world.close()


def test_a_fruit_dropped_beside_the_chute_is_lost():
    r = rig(seed=31)
    events = _released_over(r, r.plant.chute.release_point + np.array([0.35, 0.0, 0.0]))
    assert [e["event"] for e in events] == ["lost"] and r.fruit.truth.lost
    r.world.close()


def test_the_standard_scenario_loads_and_overrides():
    scenario = load_scenario("sweet_pepper_standard", {"disturbances.stem_diameter_mm": "[7, 7]"})
    assert scenario.crop == "sweet_pepper" and isinstance(scenario.layout, sweet_pepper.Layout)
    assert scenario.disturbances.stem_diameter_mm == (7.0, 7.0)


def _robot(seed=1):
    return Robot(load_profile(PROFILE), "sweet_pepper_standard", seed=seed)


def _harvest(robot):
    """Arm-driven: pre-grasp by joint motion, approach along the tool axis, grasp, cut, carry to the chute."""
    from test_pepper_rig import grasp_frame
    arm, gripper, cutter = robot.drivers["arm"], robot.drivers["gripper"], robot.drivers["cutter"]
    scene = robot.backend.scene
    fruit = next(f for f in scene.crop.fruits if f.truth.ripe)
    pose = np.eye(4)
    pose[:3, :3] = grasp_frame(fruit.truth.extra["peduncle_axis"])
    pose[:3, 3] = fruit.truth.extra["picking_point"]
    pre = pose.copy()
    pre[:3, 3] -= 0.1 * pose[:3, 2]
    t = [scene.world.time]

    def wait(seconds):
        t[0] += seconds
        robot.advance_to(t[0])

    world = arm.collision_world()
    start = arm.joint_positions()
    clear = [q for q in arm.ik(pre) if all(world.is_valid(start + (q - start) * k / 20) for k in range(21))]
    arm.follow_trajectory([clear[0]])
    wait(4.0)
    assert arm.status().state == "succeeded", arm.status()
    arm.move_linear((0, 0, 1), 0.1, 0.05, frame="tool")
    wait(3.0)
    assert arm.status().state == "succeeded", arm.status()
    gripper.grasp()
    wait(1.0)
    reading = robot.drivers["jaw_sensors"].latest()
    cutter.extend()
    wait(1.6)
    cutter.cut()
    wait(0.6)
    return fruit, reading


def test_the_profile_builds_and_the_ur5_harvests_a_pepper():
    robot = _robot()
    try:
        drivers = robot.drivers
        assert isinstance(drivers["gripper"], ParallelGripper) and isinstance(drivers["cutter"], Cutter)
        assert isinstance(drivers["jaw_sensors"], JawSensors)
        crate = drivers["workcell"].crate()
        assert crate.size == (0.40, 0.30, 0.20)
        arm = drivers["arm"]
        assert arm.collision_world().is_valid(arm.home)
        fruit, reading = _harvest(robot)
        assert reading.in_place, reading
        assert not fruit.truth.attached and not fruit.truth.damaged
        metrics = robot.metrics()
        assert metrics["detached"] == 1 and metrics["fruits"] == 6
    finally:
        robot.close()


def test_same_seed_same_state_hash():
    hashes = []
    for seed in (5, 5, 6):
        robot = _robot(seed)
        try:
            _harvest(robot)
            hashes.append(robot.backend.scene.world.state_hash())
        finally:
            robot.close()
    assert hashes[0] == hashes[1] != hashes[2]
