"""Apple taxel frames: shape, rate, stamps, raw range, force accounting, layout, pressure, seeded noise."""

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.robots.interfaces.taxels import (DEFAULT_CALIBRATION, RAW_MAX, RAW_MIN, TAXEL_AREA_M2, TAXEL_SHAPE,
                                                 TaxelFrame, finger_columns)
from harvest_bt.sim.drivers.four_finger import SimFourFingerGripper
from harvest_bt.sim.drivers.taxels import SimTaxels
from harvest_bt.sim.grippers.four_finger import FINGER_ANGLES_DEG, SkinContact
from harvest_bt.sim.tactile.taxels import peak_pressure_mpa
from harvest_bt.sim.world import SimWorld

RADIUS = 0.038


def _pushed(push_n, finger=0, along_m=0.0, seed=3, steps=480):
    """A free 76 mm sphere pushed onto one open finger's pad by a known force, without gravity."""
    world = SimWorld(seed=seed)
    p.setGravity(0, 0, 0, physicsClientId=world.client)
    gripper = SimFourFingerGripper(world, offset=((0, 0, 0.5), (0, 0, 0, 1)))
    taxels = SimTaxels(world, gripper)
    a = math.radians(FINGER_ANGLES_DEG[finger])
    out = np.array([math.cos(a), math.sin(a), 0.0])
    centre = np.array([0, 0, 0.5 + gripper.tcp_local[2] + along_m]) + out * (gripper.model.params.open_radius_m - RADIUS - 0.001)
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=RADIUS, physicsClientId=world.client)
    ball = p.createMultiBody(0.2, shape, -1, centre.tolist(), physicsClientId=world.client)
    p.changeDynamics(ball, -1, linearDamping=5.0, angularDamping=5.0, physicsClientId=world.client)
    for _ in range(steps):
        pos = p.getBasePositionAndOrientation(ball, physicsClientId=world.client)[0]
        p.applyExternalForce(ball, -1, (out * push_n).tolist(), pos, p.WORLD_FRAME, physicsClientId=world.client)
        world.step()
    return world, gripper, taxels


@pytest.mark.parametrize("push_n", [1.0, 5.0, 12.0])
def test_taxel_forces_sum_to_the_applied_force(push_n):
    world, gripper, taxels = _pushed(push_n, finger=2, along_m=0.006)
    clean = taxels.model.clean_forces()
    assert clean.sum() == pytest.approx(push_n, rel=0.05)
    assert clean[:, finger_columns(2)].sum() == pytest.approx(clean.sum())
    decoded = taxels.latest().finger_forces_n()
    responding = clean[clean >= DEFAULT_CALIBRATION.f_min_n].sum()    # taxels below 0.2 N read nothing
    assert decoded[2] == pytest.approx(responding, rel=0.03)
    if push_n >= 5.0:
        assert decoded[2] == pytest.approx(push_n, rel=0.12)
    assert decoded[[0, 1, 3]].sum() == 0.0
    world.close()


def test_frame_layout_fingertip_rows_and_finger_columns():
    world, gripper, taxels = _pushed(6.0, finger=1, along_m=0.035)
    raw = taxels.latest().raw
    loaded = np.argwhere(raw > RAW_MIN)
    assert set(loaded[:, 1]) <= set(range(4, 8))             # finger 1: columns 4-7
    assert loaded[:, 0].max() < 8                             # 35 mm towards the tip: arrays 0-1
    world.close()


def test_pressure_from_a_known_push():
    """p0 = sqrt(F K / (pi sqrt(R R_s))) for a patch inside the face; the taxels read one cell's average."""
    push = 10.0
    world, gripper, taxels = _pushed(push, finger=0, along_m=0.006)
    skin = gripper.model.params.skin
    expected = math.sqrt(push * skin.foundation_pa_per_m / (math.pi * math.sqrt(RADIUS * skin.along_radius(RADIUS)))) / 1e6
    assert peak_pressure_mpa(taxels.model, 0) == pytest.approx(expected, rel=0.03)
    sensed = taxels.finger_pressure_mpa()
    assert 0.7 * expected < sensed[0] <= expected and sensed[1:].sum() == 0.0
    frame = taxels.latest()
    assert sensed[0] == pytest.approx(frame.forces_n()[:, finger_columns(0)].max() / TAXEL_AREA_M2 / 1e6)
    world.close()


def test_skin_model_reaches_the_bruise_limit_at_tens_of_newtons():
    skin = SkinContact()
    for radius, lo, hi in ((0.036, 25.0, 33.0), (0.0425, 30.0, 40.0)):
        assert lo < skin.force_for(0.31e6 / skin.foundation_pa_per_m, radius) < hi
    assert skin.peak_pressure_pa(skin.force_for(4e-4, 0.04), 0.04) == pytest.approx(skin.foundation_pa_per_m * 4e-4)
    wide = SkinContact(width_m=0.004)       # a narrow face truncates the patch: more indentation for the force
    assert wide.indentation(10.0, 0.04) > skin.indentation(10.0, 0.04)


def test_rate_shape_stamps_and_raw_range():
    world, gripper, taxels = _pushed(8.0, steps=24)
    frames = []
    for _ in range(480):
        world.step()
        frame = taxels.latest()
        if frame is not None and (not frames or frame.seq != frames[-1].seq):
            frames.append(frame)
    assert taxels.rate_hz == pytest.approx(1 / 0.06)
    assert all(f.raw.shape == TAXEL_SHAPE and f.raw.dtype.kind == "i" for f in frames)
    assert all(RAW_MIN <= f.raw.min() and f.raw.max() <= RAW_MAX for f in frames)
    assert [f.seq for f in frames] == list(range(frames[0].seq, frames[0].seq + len(frames)))
    stamps = np.diff([f.stamp for f in frames])
    assert len(frames) == round((frames[-1].stamp - frames[0].stamp) / 0.06) + 1 and len(frames) >= 33
    assert stamps.mean() == pytest.approx(0.06, abs=0.002)
    assert stamps.min() >= 14 / 240 - 1e-9 and stamps.max() <= 15 / 240 + 1e-9
    assert 0.0 <= frames[-1].normalised().min() and frames[-1].normalised().max() <= 1.0
    assert frames[-1].flat().shape == (384,) and frames[-1].array_block(0, 5).shape == (4, 4)
    with pytest.raises(ValueError):
        frames[-1].raw[0, 0] = 1
    with pytest.raises(ValueError):
        TaxelFrame(0.0, np.zeros((16, 24), dtype=int), np.zeros(4))
    world.close()


def test_calibration_threshold_saturation_and_inverse():
    cal = DEFAULT_CALIBRATION
    assert cal.raw_of(0.19) == RAW_MIN and cal.raw_of(25.0) == RAW_MAX and cal.raw_of(0.2) == RAW_MIN
    forces = np.array([0.3, 1.0, 5.0, 19.0])
    assert cal.force_of(cal.raw_of(forces)) == pytest.approx(forces)
    assert np.all(np.diff(cal.raw_of(np.linspace(0.2, 20, 50))) > 0)


def _frames(seed):
    world, gripper, taxels = _pushed(8.0, seed=seed, steps=240)
    out = np.stack([taxels.model.sample().raw for _ in range(3)])
    world.close()
    return out


def test_noise_is_seeded_and_only_on_responding_taxels():
    a, b, c = _frames(5), _frames(5), _frames(6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert (a[0] == RAW_MIN).sum() > 300                      # unloaded films sit on the baseline
    loaded = a[:, a[0] > RAW_MIN + 50]
    assert loaded.size and 0 < loaded.std(axis=0).mean() < 15
