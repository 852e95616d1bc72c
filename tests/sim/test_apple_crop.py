"""The apple branch: pull and twist detachment, bruises at 0.31 MPa, the interfering leaf's slip (eq. 5),
lost and deposited fruit, colours, determinism."""

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.sim.crops import apple
from harvest_bt.sim.drivers.four_finger import SimFourFingerGripper
from harvest_bt.sim.world import SimWorld

APPROACH_ORN = p.getQuaternionFromEuler([-math.pi / 2.0, 0.0, 0.0])
"""Gripper frame with +z (approach) along world +y, towards the branch (the horizontal grasp, Fig. 1c)."""


def _scenario(stem_mm=2.5, leaf=0.0, diameter_mm=76.0, mass_g=220.0):
    return {"fruits": {"count": 1, "ripe_fraction": 1.0},
            "layout": {"fruit_diameter_mm": [diameter_mm, diameter_mm], "fruit_mass_g": [mass_g, mass_g]},
            "disturbances": {"stem_diameter_mm": [stem_mm, stem_mm], "leaf_interference": leaf}}


def _one_fruit(seed=3, stem_mm=2.5, leaf=0.0):
    world = SimWorld(seed=seed)
    branch = apple.build(world, _scenario(stem_mm, leaf))
    world.step(240)
    return world, branch, branch.fruits[0]


def _hand(world, fruit):
    """A rigid hand (a lab operator's) welded to the fruit at its centre."""
    pos, orn = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)
    hand = p.createConstraint(fruit.truth.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                              childFrameOrientation=orn, physicsClientId=world.client)
    return hand, np.array(pos), orn


class Grasp:
    """One fruit on the branch and the gripper fixed in the world, approaching horizontally along +y."""

    def __init__(self, seed=5, leaf=0.0, stem_mm=2.0):
        self.world, self.branch, self.fruit = _one_fruit(seed, stem_mm, leaf)
        self.gripper = SimFourFingerGripper(self.world, offset=((0, 0, 0), APPROACH_ORN))
        self.rot = np.array(p.getMatrixFromQuaternion(APPROACH_ORN)).reshape(3, 3)
        self.rest = self.fruit.truth.extra["rest_position"]
        start = self.rest - [0.0, 0.08, 0.0]
        p.resetBasePositionAndOrientation(self.gripper.body, self._palm(start, self.rot), APPROACH_ORN,
                                          physicsClientId=self.world.client)
        self.gripper.model.set_world_pose(self._palm(start, self.rot), APPROACH_ORN)
        self.branch.watch(self.gripper.body, tcp_local=self.gripper.tcp_local, fingers=self.gripper.model.finger_links,
                          skin=self.gripper.model.params.skin)
        steps = int(0.08 / 0.05 * 240)
        for k in range(1, steps + 1):
            self.gripper.model.set_world_pose(self._palm(start + [0.0, 0.08 * k / steps, 0.0], self.rot), APPROACH_ORN)
            self.world.step()
        self.world.step(60)

    def _palm(self, tcp, rot):
        return (np.asarray(tcp) - rot[:, 2] * self.gripper.tcp_local[2]).tolist()

    def close(self, degrees_past_contact):
        contact = self.gripper.angle_for_width(2.0 * self.fruit.radius)
        self.gripper.set_servo_angles([contact + degrees_past_contact] * 4)
        self.world.step(240)

    def fruit_turn_deg(self, q0):
        q = p.getBasePositionAndOrientation(self.fruit.truth.body, physicsClientId=self.world.client)[1]
        _, rel = p.multiplyTransforms([0, 0, 0], p.invertTransform([0, 0, 0], q0)[1], [0, 0, 0], q)
        return 2.0 * math.degrees(math.acos(min(1.0, abs(rel[3]))))

    def twist(self, angle_deg=120.0, speed_deg_s=90.0):
        """Rotate the gripper about its approach axis through the grasp centre; returns the fruit's turn (deg)."""
        q0 = p.getBasePositionAndOrientation(self.fruit.truth.body, physicsClientId=self.world.client)[1]
        steps = int(abs(angle_deg) / speed_deg_s * 240)
        for k in range(1, steps + 1):
            spin = p.getQuaternionFromAxisAngle([0, 0, 1], math.radians(angle_deg) * k / steps)
            orn = p.multiplyTransforms([0, 0, 0], APPROACH_ORN, [0, 0, 0], spin)[1]
            rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
            self.gripper.model.set_world_pose(self._palm(self.rest, rot), orn)
            self.world.step()
            if not self.fruit.truth.attached:
                break
        return self.fruit_turn_deg(q0)


# ---- detachment -----------------------------------------------------------------------------------
@pytest.mark.parametrize("stem_mm", [1.8, 2.6])
def test_pull_detaches_at_the_stem_strength(stem_mm):
    """A force pulling the fruit straight down, ramped at 20 N/s, breaks the junction at F_pull = k d^2."""
    world, branch, fruit = _one_fruit(stem_mm=stem_mm)
    body = fruit.truth.body
    for k in range(1, 2400):
        pos = p.getBasePositionAndOrientation(body, physicsClientId=world.client)[0]
        p.applyExternalForce(body, -1, [0, 0, -20.0 * k / 240], pos, p.WORLD_FRAME, physicsClientId=world.client)
        world.step()
        if not fruit.truth.attached:
            break
    (detach,) = [e for e in world.drain_events() if e["event"] == "detach"]
    assert detach["cause"] == "pull"
    assert detach["force_n"] == pytest.approx(apple.pull_strength(stem_mm), rel=0.03)
    assert 18.0 < detach["force_n"] < 57.6


def test_strengths_follow_the_paper():
    assert apple.pull_strength(3.2) == pytest.approx(57.6)
    assert apple.twist_strength(2.5) == pytest.approx(apple.pull_strength(2.5) * 0.0025 / (4 * math.sqrt(3)))
    assert apple.detach_index(apple.pull_strength(2.0), 0.0, 2.0) == pytest.approx(1.0)
    assert apple.detach_index(0.0, apple.twist_strength(2.0), 2.0) == pytest.approx(1.0)


def test_twist_about_the_stem_detaches_at_the_torsion_strength():
    """Turning the fruit about its own stem at 60 deg/s winds the torsion spring up to T_twist."""
    world, branch, fruit = _one_fruit(stem_mm=2.5)
    hand, pos, orn = _hand(world, fruit)
    for k in range(1, 2400):
        turn = p.getQuaternionFromEuler([0, 0, math.radians(60.0) * k / 240])
        p.changeConstraint(hand, pos.tolist(), jointChildFrameOrientation=turn, maxForce=500,
                           physicsClientId=world.client)
        world.step()
        if not fruit.truth.attached:
            break
    (detach,) = [e for e in world.drain_events() if e["event"] == "detach"]
    strength = apple.twist_strength(2.5)
    assert detach["cause"] == "twist"
    assert detach["torque_nm"] == pytest.approx(strength, rel=0.05)
    turned = 60.0 * k / 240
    assert turned == pytest.approx(math.degrees(strength / fruit.torsion_k), abs=3.0)


# ---- the interfering leaf --------------------------------------------------------------------------
def _seed_with_leaf_on(finger):
    for seed in range(100):
        world = SimWorld(seed=seed)
        apple.build(world, _scenario(stem_mm=2.0, leaf=1.0))
        drawn = world.fruits[0].extra["leaf_finger"]
        world.close()
        if drawn == finger:
            return seed
    raise AssertionError("no seed puts the leaf on that finger")


LEAF_SEED = _seed_with_leaf_on(1)


def test_a_twist_with_all_fingers_on_the_fruit_detaches_it():
    grasp = Grasp(seed=LEAF_SEED, leaf=0.0)
    grasp.close(30.0)
    grasp.twist(120.0)
    events = [e["event"] for e in grasp.world.drain_events()]
    assert not grasp.fruit.truth.attached and "detach" in events
    assert not grasp.fruit.truth.damaged


def test_the_same_twist_with_a_leaf_under_one_finger_slips():
    """Eq. 5: the leaf's finger carries mu_0 / r of its friction; the fruit slips in the grip and stays on."""
    grasp = Grasp(seed=LEAF_SEED, leaf=1.0)
    leaf = grasp.fruit.leaf
    assert leaf is not None and leaf.finger == 1 and 4.3 <= leaf.friction_ratio <= 7.5
    grasp.close(30.0)
    contacts = p.getContactPoints(bodyA=leaf.body, bodyB=grasp.fruit.truth.body, physicsClientId=grasp.world.client)
    assert sum(cp[9] for cp in contacts) > 5.0            # the finger presses the fruit through the leaf
    leaf_friction = p.getDynamicsInfo(leaf.body, -1, physicsClientId=grasp.world.client)[1]
    fruit_friction = p.getDynamicsInfo(grasp.fruit.truth.body, -1, physicsClientId=grasp.world.client)[1]
    skin_friction = grasp.gripper.model.params.skin_friction
    assert skin_friction * fruit_friction / (leaf_friction * fruit_friction) == pytest.approx(leaf.friction_ratio)
    turned = grasp.twist(120.0)
    assert grasp.fruit.truth.attached
    assert turned < 60.0                                   # the gripper turned 120 deg, the fruit lagged behind
    assert "detach" not in [e["event"] for e in grasp.world.drain_events()]


def test_a_leaf_as_grippy_as_the_skin_does_not_stop_the_detachment(monkeypatch):
    """Control: the same leaf (same thickness, same finger) with silicone's friction: the twist detaches,
    so the slip above comes from the leaf's friction, not from its presence."""
    build = apple.build

    def grippy_leaf(world, scenario):
        branch = build(world, scenario)
        branch.fruits[0].leaf.friction_ratio = 1.0
        return branch

    monkeypatch.setattr(apple, "build", grippy_leaf)
    grasp = Grasp(seed=LEAF_SEED, leaf=1.0)
    grasp.close(30.0)
    grasp.twist(120.0)
    assert not grasp.fruit.truth.attached


# ---- bruises ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("target_mpa, bruised", [(0.28, False), (0.34, True)])
def test_bruise_above_031_mpa_only(target_mpa, bruised):
    grasp = Grasp(seed=2, stem_mm=3.2)
    skin, radius = grasp.gripper.model.params.skin, grasp.fruit.radius
    force = skin.force_for(target_mpa * 1e6 / skin.foundation_pa_per_m, radius)
    grasp.close(force / grasp.gripper.newtons_per_degree)
    grasp.world.step(120)
    peak = max(pr for pr, _ in grasp.branch.contact_pressures(grasp.fruit))
    assert peak == pytest.approx(target_mpa, rel=0.08)
    events = [e for e in grasp.world.drain_events() if e["event"] == "damage"]
    assert grasp.fruit.truth.damaged is bruised and bool(events) is bruised
    if bruised:
        assert events[0]["cause"] == "bruise" and events[0]["pressure_mpa"] > 0.31


# ---- lost, deposited, built ---------------------------------------------------------------------------
def _pulled_off(world, fruit):
    hand, pos, orn = _hand(world, fruit)
    for k in range(1, 2400):
        p.changeConstraint(hand, (pos - [0, 0, 0.05 * k / 240]).tolist(), jointChildFrameOrientation=orn,
                           maxForce=500, physicsClientId=world.client)
        world.step()
        if not fruit.truth.attached:
            break
    return hand, orn


def test_dropped_fruit_outside_the_crate_is_lost():
    world, branch, fruit = _one_fruit(stem_mm=1.8)
    hand, _ = _pulled_off(world, fruit)
    p.removeConstraint(hand, physicsClientId=world.client)
    world.step(720)
    assert fruit.truth.lost and [e["event"] for e in world.drain_events()] == ["detach", "lost"]


def test_fruit_released_over_the_crate_is_deposited():
    world, branch, fruit = _one_fruit(stem_mm=1.8)
    hand, orn = _pulled_off(world, fruit)
    cx, cy = branch.layout.crate_position
    p.changeConstraint(hand, [cx, cy, 0.25], jointChildFrameOrientation=orn, maxForce=500, physicsClientId=world.client)
    world.step(480)
    p.removeConstraint(hand, physicsClientId=world.client)
    world.step(720)
    assert fruit.truth.deposited and not fruit.truth.lost


def test_build_counts_ripeness_sizes_and_colours():
    world = SimWorld(seed=7)
    branch = apple.build(world, {"fruits": {"count": 8, "ripe_fraction": 0.75}, "disturbances": {"leaf_interference": 0.5}})
    assert len(world.fruits) == 8 and sum(f.ripe for f in world.fruits) == 6
    for f in branch.fruits:
        rgba = p.getVisualShapeData(f.truth.body, physicsClientId=world.client)[0][7]
        assert tuple(rgba) == pytest.approx(apple.RIPE_RGBA if f.truth.ripe else apple.UNRIPE_RGBA)
        assert 72.0 <= f.truth.extra["diameter_mm"] <= 85.0 and 179.0 <= f.truth.extra["mass_g"] <= 267.0
        assert (f.leaf is not None) == f.truth.extra["leaf"]
    assert 0 < sum(f.leaf is not None for f in branch.fruits) < 8
    with pytest.raises(ValueError, match="unknown apple layout keys"):
        apple.Layout.from_mapping({"rows": 2})


def test_colours_are_apart_for_a_colour_camera():
    """Ripe red, unripe green and leaves differ in hue or value by a wide margin (HSV)."""
    import colorsys
    ripe, unripe, leaf = (colorsys.rgb_to_hsv(*c[:3]) for c in (apple.RIPE_RGBA, apple.UNRIPE_RGBA, apple.LEAF_RGBA))
    assert ripe[0] > 0.95 or ripe[0] < 0.03                 # red
    assert abs(unripe[0] - leaf[0]) > 0.08 and unripe[2] - leaf[2] > 0.3


def _episode(seed):
    grasp = Grasp(seed=seed, leaf=1.0)
    grasp.close(30.0)
    grasp.twist(60.0)
    return grasp.world.state_hash(), [e for e in grasp.world.drain_events()]


def test_same_seed_same_state_hash():
    (h1, e1), (h2, e2), (h3, _) = _episode(LEAF_SEED), _episode(LEAF_SEED), _episode(LEAF_SEED + 1)
    assert h1 == h2 and e1 == e2
    assert h1 != h3
