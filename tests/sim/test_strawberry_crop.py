"""The strawberry plant: Table I detachment, Table II damage, offsets seen by the PPS, determinism."""

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.behaviours.regulate.pps_forces import offset_moments, uneven_differences
from harvest_bt.sim.calibrate_strawberry_gripper import (approach, grasp_scene, pre_position, regulate,
                                                           step_response)
from harvest_bt.robot import Robot, load_profile
from harvest_bt.sim.crops import strawberry
from harvest_bt.sim.world import SimWorld


def _one_fruit(stem_mm, seed=3):
    world = SimWorld(seed=seed)
    plant = strawberry.build(world, {"fruits": {"count": 1, "ripe_fraction": 1.0},
                                     "disturbances": {"stem_diameter_mm": [stem_mm, stem_mm]}})
    world.step(240)
    return world, plant, plant.fruits[0]


def _scripted(world, fruit):
    """A script is about to load the fruit: keep it awake (a dormant fruit sleeps, and a sleeping body
    ignores forces and moved constraints: SimWorld)."""
    world.keep_awake(fruit.truth.body)


def _hand(world, fruit):
    """A rigid hand (the lab operator's) welded to the fruit."""
    _scripted(world, fruit)
    pos, orn = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)
    hand = p.createConstraint(fruit.truth.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                              childFrameOrientation=orn, physicsClientId=world.client)
    return hand, np.array(pos), orn


def _move(world, hand, pos, orn):
    p.changeConstraint(hand, pos.tolist(), jointChildFrameOrientation=orn, maxForce=500, physicsClientId=world.client)
    world.step()


def _pull_down(world, fruit, hand, pos, orn, speed=0.01):
    for k in range(1, 2400):
        _move(world, hand, pos - [0, 0, speed * k / 240.0], orn)
        if not fruit.truth.attached:
            break
    return [e for e in world.drain_events() if e["event"] == "detach"]


def test_technique_a_pure_tension_table1():
    world, plant, fruit = _one_fruit(2.17)
    hand, pos, orn = _hand(world, fruit)
    (detach,) = _pull_down(world, fruit, hand, pos, orn)
    assert detach["force_n"] == pytest.approx(13.94, abs=0.7)
    assert detach["bend_deg"] < 5.0
    assert not fruit.truth.damaged


def test_technique_a_thick_stem_tears_the_sepal():
    world, plant, fruit = _one_fruit(2.69)
    hand, pos, orn = _hand(world, fruit)
    (detach,) = _pull_down(world, fruit, hand, pos, orn)
    assert detach["force_n"] == pytest.approx(22.0, abs=1.5)
    assert fruit.truth.damaged and fruit.truth.extra["damage_cause"] == "sepal"


@pytest.mark.parametrize("stem_mm", [1.53, 2.19])
def test_technique_b_bend_then_pull_table1(stem_mm):
    """Bend the stem at the calyx (rotate the fruit 90 deg about point a), then retract."""
    world, plant, fruit = _one_fruit(stem_mm)
    hand, pos, orn = _hand(world, fruit)
    a = pos + [0, 0, fruit.radius]
    for k in range(1, 241):
        turn = p.getQuaternionFromEuler([math.radians(90) * k / 240, 0, 0])
        rot = np.array(p.getMatrixFromQuaternion(turn)).reshape(3, 3)
        _move(world, hand, a + rot @ (pos - a), p.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], orn)[1])
    assert fruit.truth.attached
    (detach,) = _pull_down(world, fruit, hand, a + rot @ (pos - a), p.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], orn)[1])
    assert detach["force_n"] == pytest.approx(3.17, abs=0.5)
    assert detach["bend_deg"] > 70.0


def _fruit_position(world, fruit):
    return np.array(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0])


@pytest.mark.parametrize("load_n", [2.0, 6.0])
def test_the_stem_stretches_by_load_over_its_stiffness(load_n):
    """A steady pull below the detachment threshold: the fruit hangs about ``load / k`` lower (no centimetres of
    solver sag). It bobs on the stem about that depth (+-1.5 mm at 2 N), so the depth is the mean over the second second."""
    world, plant, fruit = _one_fruit(2.17)
    rest = _fruit_position(world, fruit)
    _scripted(world, fruit)
    drops = []
    for step in range(480):
        p.applyExternalForce(fruit.truth.body, -1, [0, 0, -load_n], _fruit_position(world, fruit).tolist(), p.WORLD_FRAME,
                             physicsClientId=world.client)
        world.step()
        if step >= 240:
            drops.append(rest[2] - _fruit_position(world, fruit)[2])
    assert np.mean(drops) == pytest.approx(load_n / plant.params.stem_stiffness_n_m, rel=0.25)
    assert fruit.truth.attached


def test_a_dormant_fruit_is_held_still_sleeps_and_wakes_when_pulled():
    """No effector near: the fruit is held where it rests and put to sleep at once (not after bullet's 2 s
    at rest), so a scripted pull does nothing until the script wakes it; then the pull wakes the fruit
    and its stem's spring takes it."""
    world, plant, fruit = _one_fruit(2.17)                # 1 s after building
    rest = _fruit_position(world, fruit)
    for _ in range(24):
        p.applyExternalForce(fruit.truth.body, -1, [0, 0, -1.0], rest.tolist(), p.WORLD_FRAME, physicsClientId=world.client)
        world.step()
    assert not fruit.awake and fruit.hold is not None    # asleep: the force was ignored
    assert np.linalg.norm(_fruit_position(world, fruit) - rest) < 1e-6
    world.keep_awake(fruit.truth.body)
    woke, drops = None, []
    for step in range(480):
        p.applyExternalForce(fruit.truth.body, -1, [0, 0, -1.0], _fruit_position(world, fruit).tolist(), p.WORLD_FRAME,
                             physicsClientId=world.client)
        world.step()
        if woke is None and fruit.awake:
            woke = step
        drops.append(rest[2] - _fruit_position(world, fruit)[2])
    assert woke is not None and woke <= 1 and fruit.hold is None  # bullet solves the woken body from the next step
    assert fruit.awake and np.mean(drops[240:]) == pytest.approx(1.0 / plant.params.stem_stiffness_n_m, rel=0.3)


def _pass_over(world, fruit, clearance_m):
    """A 1 cm ball, held and awake, passes over the dormant fruit ``clearance_m`` above its top (below
    zero: through it); the step at which the fruit woke, or None."""
    cid = world.client
    pos = _fruit_position(world, fruit)
    ball = p.createMultiBody(0.05, p.createCollisionShape(p.GEOM_SPHERE, radius=0.01, physicsClientId=cid), -1,
                             (pos + [0.2, 0, 0]).tolist(), physicsClientId=cid)
    hold = p.createConstraint(ball, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], (pos + [0.2, 0, 0]).tolist(),
                              physicsClientId=cid)
    world.keep_awake(ball)
    for step in range(480):
        target = pos + [0.2 - 0.4 * step / 480, 0.0, fruit.radius + 0.01 + clearance_m]
        p.changeConstraint(hold, target.tolist(), maxForce=50, physicsClientId=cid)
        world.step()
        if fruit.awake:
            return step
    return None


def test_a_body_that_comes_near_a_sleeping_fruit_wakes_it_before_it_touches():
    """Bullet wakes the fruit's island once the ball's bounding box overlaps it, and its hold reads no
    load in that step: the fruit wakes then, before anything touches it (a path 10 mm lower, 5 mm into
    the fruit's top, touches it from step 222 on)."""
    world, plant, fruit = _one_fruit(2.17)
    woke = _pass_over(world, fruit, 0.005)
    assert woke is not None and woke < 200


def test_a_lifted_fruit_rises_straight_up_as_its_stem_bows():
    """Pushed up, the stem shortens freely (a slender stem buckles) instead of swinging the fruit sideways."""
    world, plant, fruit = _one_fruit(2.17)
    rest = _fruit_position(world, fruit)
    _scripted(world, fruit)
    for _ in range(120):
        p.applyExternalForce(fruit.truth.body, -1, [0, 0, 2 * fruit.mass * 9.81], _fruit_position(world, fruit).tolist(), p.WORLD_FRAME,
                             physicsClientId=world.client)
        world.step()
        if _fruit_position(world, fruit)[2] - rest[2] > 0.005:
            break
    moved = _fruit_position(world, fruit) - rest
    assert moved[2] > 0.005 and np.linalg.norm(moved[:2]) < 0.0002, moved


def test_threshold_model_limits():
    assert strawberry.detach_threshold(0.0, 2.17) == pytest.approx(13.94)
    assert strawberry.detach_threshold(math.pi / 2, 2.69) == pytest.approx(3.17)
    assert strawberry.detach_threshold(math.pi / 2, 1.53) == pytest.approx(3.17)


@pytest.mark.parametrize("f_ref, damaged", [(8.0, False), (12.0, True)])
def test_grip_damage_above_10n_only(f_ref, damaged):
    scene = grasp_scene(seed=1)
    pre_position(scene)
    regulate(scene, f_ref, 8.0)
    events = [e for e in scene.world.drain_events() if e["event"] == "damage"]
    assert scene.fruit.truth.damaged is damaged
    assert bool(events) is damaged
    if damaged:
        assert events[0]["cause"] == "grip" and 10.0 < events[0]["force_n"] < 11.0


def test_fuzzy_step_response_matches_fig10():
    metrics, scene, log = step_response(seed=1, diameter_mm=30.0, duration_s=8.0)
    assert 1.5 <= metrics["rise_s"] <= 2.1
    assert 4.0 <= metrics["overshoot_pct"] <= 10.0
    assert metrics["max_feq_n"] < 7.0
    assert metrics["secure_s"] < 5.0
    assert not scene.fruit.truth.damaged


def _criteria(disturbances, seed=2):
    scene = grasp_scene(seed=seed, disturbances=disturbances, standoff_m=0.08)
    approach(scene, 0.08)
    pre_position(scene)
    log = regulate(scene, 6.0, 4.0)
    moments = np.array([np.abs(offset_moments(f.data)).max() for f in log.frames])
    uneven = np.array([uneven_differences(f.data).max() for f in log.frames])
    return moments, uneven


def test_correct_grasp_fires_no_criterion():
    moments, uneven = _criteria({})
    assert moments.max() < 3.0 and uneven.max() < 3.0


@pytest.mark.parametrize("offset_mm", [10.0, -8.0])
def test_approach_offset_shows_in_the_signed_moment(offset_mm):
    moments, _ = _criteria({"approach_offset_mm": [offset_mm, offset_mm]})
    assert moments.max() > 3.0


def test_lateral_offset_shows_as_uneven_distribution():
    _, uneven = _criteria({"lateral_offset_mm": [10.0, 10.0]}, seed=1)
    assert uneven.max() > 3.0


def test_dropped_fruit_outside_the_crate_is_lost():
    world, plant, fruit = _one_fruit(1.8)
    hand, pos, orn = _hand(world, fruit)
    _pull_down(world, fruit, hand, pos, orn, speed=0.05)
    p.removeConstraint(hand, physicsClientId=world.client)
    world.step(480)
    assert fruit.truth.lost and [e["event"] for e in world.drain_events()] == ["lost"]


def test_fruit_released_over_the_crate_is_deposited():
    world, plant, fruit = _one_fruit(1.8)
    hand, pos, orn = _hand(world, fruit)
    _pull_down(world, fruit, hand, pos, orn, speed=0.05)
    cx, cy = plant.layout.crate_position
    _move(world, hand, np.array([cx, cy, 0.2]), orn)
    world.step(240)
    p.removeConstraint(hand, physicsClientId=world.client)
    world.step(480)
    assert fruit.truth.deposited and not fruit.truth.lost


def test_a_fruit_released_as_the_mission_ends_lands_before_the_result_counts_it():
    """The backend's ``settle``: after the tree, the world steps until the released fruit is in the crate
    (its ``deposit`` is a settle event), and the cycle time is still per mission time."""
    robot = Robot(load_profile("robots/sim_strawberry.yaml"), "strawberry_standard", seed=0)
    try:
        world, plant = robot.backend.scene.world, robot.backend.scene.crop
        fruit = next(f for f in plant.fruits if f.truth.ripe)
        hand, pos, orn = _hand(world, fruit)
        _pull_down(world, fruit, hand, pos, orn, speed=0.05)
        cx, cy = plant.layout.crate_position
        _move(world, hand, np.array([cx, cy, 0.2]), orn)
        world.step(240)
        p.removeConstraint(hand, physicsClientId=world.client)          # let go: the mission ends now
        world.drain_events()
        end = world.time
        assert not fruit.truth.deposited and robot.metrics()["deposited"] == 0
        events = robot.settle()
        assert [(e["node"], e["event"], e["fruit"]) for e in events] == [("world", "deposit", fruit.truth.fruit_id)]
        assert events[0]["t"] > end
        metrics = robot.metrics()
        assert metrics["deposited"] == metrics["harvested"] == 1 and world.time < end + 2.0
        assert metrics["cycle_time_s"] == pytest.approx(end, abs=1e-3)
    finally:
        robot.close()


def test_build_counts_ripeness_and_colours():
    world = SimWorld(seed=7)
    plant = strawberry.build(world, {"fruits": {"count": 10, "ripe_fraction": 0.3}})
    assert len(world.fruits) == 10 and sum(f.ripe for f in world.fruits) == 3
    for f in plant.fruits:
        rgba = p.getVisualShapeData(f.truth.body, physicsClientId=world.client)[0][7]
        assert tuple(rgba) == pytest.approx(strawberry.RIPE_RGBA if f.truth.ripe else strawberry.UNRIPE_RGBA)
        assert 25.0 <= f.truth.extra["diameter_mm"] <= 35.0 and 15.0 <= f.truth.extra["mass_g"] <= 25.0
    with pytest.raises(ValueError, match="unknown strawberry layout keys"):
        strawberry.Layout.from_mapping({"rows": 2})


def _episode_hash(seed):
    scene = grasp_scene(seed=seed, disturbances={"lateral_offset_mm": [0, 8], "peduncle_tilt_deg": [0, 20]},
                        standoff_m=0.08)
    approach(scene, 0.08)
    pre_position(scene)
    log = regulate(scene, 6.0, 2.0)
    return scene.world.state_hash(), log.f_eq


def test_same_seed_same_episode():
    (h1, f1), (h2, f2), (h3, _) = _episode_hash(11), _episode_hash(11), _episode_hash(12)
    assert h1 == h2 and f1 == f2
    assert h1 != h3
