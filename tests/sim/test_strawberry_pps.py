"""PPS frames: force accounting, shape, rate, stamps and seeded noise."""

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.behaviours.regulate.pps_forces import finger_totals
from harvest_bt.sim.calibrate_strawberry_gripper import grasp_scene, pre_position, regulate
from harvest_bt.sim.drivers.pps import SimPPS
from harvest_bt.sim.drivers.three_finger import SimThreeFingerGripper
from harvest_bt.sim.world import SimWorld


@pytest.mark.parametrize("push_n", [1.0, 3.0, 6.0])
def test_frame_sums_to_the_applied_force(push_n):
    """A free sphere pushed onto finger 1's pad by a known force, without gravity."""
    world = SimWorld(seed=3)
    p.setGravity(0, 0, 0, physicsClientId=world.client)
    gripper = SimThreeFingerGripper(world, offset=((0, 0, 0.5), (0, 0, 0, 1)))
    pps = SimPPS(world, gripper)
    tcp = np.array([0, 0, 0.5 + gripper.tcp_local[2]])
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.015, physicsClientId=world.client)
    ball = p.createMultiBody(0.02, shape, -1, tcp.tolist(), physicsClientId=world.client)
    p.changeDynamics(ball, -1, linearDamping=5.0, angularDamping=5.0, physicsClientId=world.client)
    for _ in range(720):
        p.applyExternalForce(ball, -1, [push_n, 0, 0], p.getBasePositionAndOrientation(ball, physicsClientId=world.client)[0],
                             p.WORLD_FRAME, physicsClientId=world.client)
        world.step()
    clean = finger_totals(pps.model.clean_frame())
    assert clean[0] == pytest.approx(push_n, rel=0.05)
    assert clean[1] == 0.0 and clean[2] == 0.0
    noisy = finger_totals(pps.latest().data)
    assert noisy == pytest.approx(clean, abs=0.2)        # 24 taxels x 0.01 N noise: sigma 0.05 N per finger
    world.close()


def test_rate_shape_and_stamps():
    scene = grasp_scene(seed=2)
    frames = []
    for _ in range(240):
        scene.world.step()
        frame = scene.pps.latest()
        if frame is not None and (not frames or frame.seq != frames[-1].seq):
            frames.append(frame)
    assert scene.pps.rate_hz == 25.0
    assert all(f.data.shape == (3, 6, 4) for f in frames)
    assert [f.seq for f in frames] == list(range(frames[0].seq, frames[0].seq + len(frames)))
    stamps = np.array([f.stamp for f in frames])
    assert len(frames) in (24, 25, 26)
    assert np.diff(stamps).mean() == pytest.approx(0.04, abs=0.002)
    assert np.diff(stamps).min() >= 9 / 240 - 1e-9 and np.diff(stamps).max() <= 10 / 240 + 1e-9
    with pytest.raises(ValueError):
        frames[-1].data[0, 0, 0] = 1.0


def _noisy_frames(seed):
    scene = grasp_scene(seed=seed)
    scene.world.step(60)
    return np.stack([scene.pps.model.sample().data for _ in range(3)])


def test_noise_is_seeded():
    a, b, c = _noisy_frames(5), _noisy_frames(5), _noisy_frames(6)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert 0.005 < a.std() < 0.02          # no contact: the readings are the noise alone


def test_row_one_is_the_fingertip():
    """A fruit pushed towards the fingertips loads rows 1-3: negative signed moments."""
    scene = grasp_scene(seed=4, disturbances={"approach_offset_mm": [10, 10]}, standoff_m=0.08)
    from harvest_bt.sim.calibrate_strawberry_gripper import approach
    approach(scene, 0.08)
    pre_position(scene)
    log = regulate(scene, 6.0, 4.0)
    loaded = [f.data for f in log.frames if finger_totals(f.data).sum() > 1.0]
    assert loaded
    rows = np.sum([d.sum(axis=(0, 2)) for d in loaded], axis=0)
    assert rows[:3].sum() > 2.0 * rows[3:].sum()
    assert math.isclose(scene.fruit.truth.extra["approach_offset_mm"], 10.0)


def test_one_contact_query_lists_each_fingers_points_as_the_per_finger_query_does():
    """clean_frame reads the three fingers from one query (finger_contact_points): the same points, in
    the same order (so the same sums), as contact_points(k) per finger, through a grasp."""
    scene = grasp_scene(seed=3)
    pre_position(scene)
    model = scene.gripper.model
    touching = set()
    for _ in range(12):                 # the pads touch after about 1.6 s, 4 points each by 3 s
        regulate(scene, 6.0, 0.4)
        split = model.finger_contact_points()
        assert split == [model.contact_points(k) for k in range(3)]
        touching.update(k for k, points in enumerate(split) if points)
    assert touching == {0, 1, 2}
