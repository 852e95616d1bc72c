"""The planning collision copy: agreement with a brute-force check, ignored bodies, sync and mirrors."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from harvest_bt.sim import props, ur5
from harvest_bt.sim.collision import CollisionWorld
from harvest_bt.sim.drivers.arm import SimArm, SimArmParams
from harvest_bt.sim.scenario import load_scenario
from harvest_bt.sim.scene import build_scene


@pytest.fixture(scope="module")
def setup():
    scene = build_scene(load_scenario("strawberry_standard"), seed=5)
    arm = SimArm(scene.world, scene.robot_base, SimArmParams(tool_offset_m=0.15), supports=scene.supports)
    checker = CollisionWorld.for_arm(arm, ur5.ToolEnvelope(0.04, 0.12), supports=scene.supports)
    yield scene, arm, checker
    scene.world.close()


def brute_force_valid(checker: CollisionWorld, supports: tuple[int, ...], q: np.ndarray) -> bool:
    """Every arm link against every mirror and every non-adjacent arm link, one getClosestPoints each.

    getClosestPoints ignores collision filters, so the base-on-support pairs are skipped by hand.
    """
    client, arm = checker.client, checker.arm.body
    for j, value in enumerate(q):
        p.resetJointState(arm, j, value, physicsClientId=client)
    links = range(-1, 6)
    for source in {m.source for m in checker._mirrors}:
        for body in checker.mirrors_of(source):
            for link in links:
                if link == -1 and source in supports:
                    continue
                if any(c[8] < 0 for c in p.getClosestPoints(arm, body, 0.0, linkIndexA=link, physicsClientId=client)):
                    return False
    for a in links:
        for b in links:
            if b - a > 1 and any(c[8] < 0 for c in p.getClosestPoints(arm, arm, 0.0, linkIndexA=a, linkIndexB=b,
                                                                     physicsClientId=client)):
                return False
    return True


def near_plant_configurations(arm: SimArm, fruits: list[np.ndarray], rng: np.random.Generator, n: int) -> list:
    """IK solutions for tool poses around the fruits, jittered: the contact-rich part of the space."""
    out = []
    while len(out) < n:
        centre = fruits[rng.integers(len(fruits))] + rng.normal(0.0, 0.05, 3)
        pose = np.eye(4)
        z = rng.normal(0.0, 1.0, 3)
        z /= np.linalg.norm(z)
        x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, np.cross(z, x), z, centre
        for q in arm.ik(pose, seed=arm.home)[:2]:
            out.append(q + rng.normal(0.0, 0.02, 6))
    return out


def test_is_valid_agrees_with_brute_force(setup):
    scene, arm, checker = setup
    rng = np.random.default_rng(2)
    fruits = [f.extra["rest_position"] for f in scene.world.fruits]
    samples = list(rng.uniform(-math.pi, math.pi, (250, 6))) + near_plant_configurations(arm, fruits, rng, 250)
    fast = np.array([checker.is_valid(q) for q in samples])
    slow = np.array([brute_force_valid(checker, scene.supports, q) for q in samples])
    assert 0.1 < fast.mean() < 0.9  # both kinds of answer occur
    np.testing.assert_array_equal(fast, slow)


def test_home_is_valid_and_a_folded_elbow_is_not(setup):
    _, arm, checker = setup
    assert checker.is_valid(arm.home)
    folded = np.array([0.0, -1.0, math.radians(175), 0.0, 0.0, 0.0])
    hits = checker.hits(folded)
    assert not checker.is_valid(folded)
    assert hits and hits[0].body == -1 and hits[0].arm_link in ur5.LINK_NAMES


def _touching_only(checker: CollisionWorld, arm: SimArm) -> tuple[np.ndarray, int]:
    """A configuration whose tool envelope reaches into one fruit from below and touches nothing else."""
    for fruit in arm.world.fruits:
        centre = np.asarray(p.getBasePositionAndOrientation(fruit.body, physicsClientId=arm.world.client)[0])
        pose = np.eye(4)
        pose[:3, 3] = centre + [0.0, 0.0, 0.02]  # TCP 2 cm above the centre: the envelope's end is inside
        for q in arm.ik(pose, seed=arm.home):
            if {hit.body for hit in checker.hits(q)} == {fruit.body}:
                return q, fruit.body
    pytest.fail("no IK solution touches only a fruit")


def test_ignored_bodies_do_not_count(setup):
    _, arm, checker = setup
    q, fruit = _touching_only(checker, arm)
    other = next(f.body for f in arm.world.fruits if f.body != fruit)
    assert not checker.is_valid(q)
    assert checker.is_valid(q, ignore_bodies=(fruit,))
    assert not checker.is_valid(q, ignore_bodies=(other,))


def test_bodies_near_finds_the_fruit_at_a_point(setup):
    scene, _, checker = setup
    fruit = scene.world.fruits[1]
    centre = p.getBasePositionAndOrientation(fruit.body, physicsClientId=scene.world.client)[0]
    assert fruit.body in checker.bodies_near(centre, 0.002)
    assert checker.bodies_near((0.0, 2.0, 2.0), 0.05) == []


def test_sync_follows_moved_bodies_and_refresh_adds_new_ones():
    scene = build_scene(load_scenario("strawberry_standard"), seed=5)
    try:
        world = scene.world
        arm = SimArm(world, scene.robot_base, SimArmParams(tool_offset_m=0.15), supports=scene.supports)
        checker = CollisionWorld.for_arm(arm, ur5.ToolEnvelope(0.04, 0.12), supports=scene.supports)
        q, fruit = _touching_only(checker, arm)
        orientation = p.getBasePositionAndOrientation(fruit, physicsClientId=world.client)[1]
        p.resetBasePositionAndOrientation(fruit, [2.0, 2.0, 0.5], orientation, physicsClientId=world.client)
        assert not checker.is_valid(q)  # the copy has not been told yet
        checker.sync()
        assert checker.is_valid(q)
        tcp = arm.fk(arm.home)[:3, 3]
        box = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.05] * 3,
                                                          physicsClientId=world.client),
                                -1, tcp.tolist(), physicsClientId=world.client)
        checker.sync()  # a new body: rebuilds the mirrors
        assert [hit.body for hit in checker.hits(arm.home)] == [box] * len(checker.hits(arm.home))
        assert not checker.is_valid(arm.home)
    finally:
        scene.world.close()


def test_mirrors_have_the_sources_bounding_boxes(world):
    client = world.client
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.1, 0.2, 0.05], collisionFramePosition=[0.05, 0, 0],
                                 physicsClientId=client)
    cylinder = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.02, height=0.4, physicsClientId=client)
    capsule = p.createCollisionShape(p.GEOM_CAPSULE, radius=0.03, height=0.2, physicsClientId=client)
    mesh = p.createCollisionShape(p.GEOM_MESH, fileName="cube.obj", meshScale=[0.1, 0.05, 0.2],
                                  physicsClientId=client)
    plant = p.createMultiBody(
        0.0, box, -1, [0.5, 0.3, 0.4], p.getQuaternionFromEuler([0.2, 0.1, 0.7]),
        baseInertialFramePosition=[0.02, 0.01, 0.0],
        linkMasses=[0.0, 0.0, 0.0], linkCollisionShapeIndices=[cylinder, capsule, mesh],
        linkVisualShapeIndices=[-1, -1, -1], linkPositions=[[0, 0, 0.3], [0.2, 0, 0], [0, 0.3, 0]],
        linkOrientations=[[0, 0, 0, 1], p.getQuaternionFromEuler([1.0, 0, 0]), [0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, 0.1], [0, 0.05, 0], [0.01, 0, 0]],
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3, linkParentIndices=[0, 1, 0],
        linkJointTypes=[p.JOINT_FIXED] * 3, linkJointAxis=[[0, 0, 1]] * 3, physicsClientId=client)
    crate = props.add_crate(client, (-0.4, 0.2, 0.0), (0.3, 0.2, 0.1))  # a compound of five boxes
    checker = CollisionWorld(world, ur5.base_transform((3.0, 3.0, 0.0), 0.0))
    links = {(m.source, m.link) for m in checker._mirrors if m.source in (plant, crate.body)}
    assert len(links) == 5
    for source, link in links:
        expected = np.array(p.getAABB(source, link, physicsClientId=client))
        boxes = [np.array(p.getAABB(m.body, -1, physicsClientId=checker.client))
                 for m in checker._mirrors if (m.source, m.link) == (source, link)]
        union = np.array([np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)])
        np.testing.assert_allclose(union, expected, atol=1e-6)


def _beside_each_fruit(world, gap: float, out: float, tool_offset: float):
    """Per fruit, a tool pose along +y whose axis passes ``gap`` beside the fruit's surface (+x side),
    the fruit ``out`` along the axis from the flange."""
    for fruit in world.fruits:
        centre = np.asarray(p.getBasePositionAndOrientation(fruit.body, physicsClientId=world.client)[0])
        low, high = p.getAABB(fruit.body, physicsClientId=world.client)
        pose = np.eye(4)
        pose[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]          # tool z along world +y
        pose[:3, 3] = centre + [(high[0] - low[0]) / 2 + gap, tool_offset - out, 0.0]
        yield fruit, pose


def test_the_approach_envelope_is_checked_only_when_asked_and_leaves_the_arm_as_it_was():
    scene = build_scene(load_scenario("strawberry_standard"), seed=5)
    try:
        arm = SimArm(scene.world, scene.robot_base, SimArmParams(tool_offset_m=0.15), supports=scene.supports)
        checker = CollisionWorld.for_arm(arm, ur5.ToolEnvelope(0.04, 0.12), supports=scene.supports,
                                         approach_envelope=ur5.ToolEnvelope(0.02, 0.12))
        beside = [q for fruit, pose in _beside_each_fruit(scene.world, 0.03, out=0.10, tool_offset=0.15)
                  for q in arm.ik(pose, seed=arm.home) if {hit.body for hit in checker.hits(q)} == {fruit.body}]
        assert beside, "no IK solution with only a fruit beside the envelope"
        q = beside[0]
        assert not checker.is_valid(q)                    # the 40 mm envelope reaches the fruit
        assert checker.is_valid(q, approach=True)         # the 20 mm one passes it
        assert not checker.is_valid(q)                    # and the arm's own copy is back in place
        assert checker.is_valid(arm.home) and checker.is_valid(arm.home, approach=True)
        # a path checked at once, the approach copy put in place once: the same answers
        folded = arm.home.copy()
        folded[2] = math.pi                               # the elbow folded onto itself
        assert checker.path_is_valid([arm.home, q], approach=True)
        assert not checker.path_is_valid([arm.home, q])
        assert not checker.path_is_valid([arm.home, folded, q], approach=True)
        assert not checker.is_valid(q) and checker.is_valid(q, approach=True)     # both copies back
    finally:
        scene.world.close()
