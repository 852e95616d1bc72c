"""Detachment only by cutting the peduncle through: full cut, miss, partial cut, the fibre model."""

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.robots.interfaces.cutter import CutterState
from harvest_bt.sim.crops.sweet_pepper import break_force, fibre_offsets, fibres_cut
from harvest_bt.sim.grippers.swing_cutter import BladeSweep

from test_pepper_rig import rig


def _sweep(reach=0.034, phi=(-1.2, 1.2)):
    return BladeSweep(np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]),
                      phi[0], phi[1], 0.006, reach)


@pytest.mark.parametrize("x, expected", [(0.020, 1.0), (0.034, 0.5), (0.045, 0.0), (0.031, None)])
def test_fibre_model_counts_the_swept_share_of_the_cross_section(x, expected):
    """A peduncle of 8 mm crossing the blade plane at right angles, its axis at distance x from the pivot."""
    node, calyx = np.array([x, 0.03, 0.0]), np.array([x, -0.03, 0.0])
    share = fibres_cut(_sweep(), node, calyx, 0.004, fibre_offsets(256)).mean()
    if expected is None:
        assert 0.5 < share < 1.0                 # the reach circle crosses the disc off its centre
    else:
        assert share == pytest.approx(expected, abs=0.06)
    beside = fibres_cut(_sweep(), node + [0, 0.05, 0], calyx + [0, 0.1, 0], 0.004, fibre_offsets(256))
    assert not beside.any()                      # a peduncle that ends before the blade plane is never cut


def test_break_force_model():
    assert break_force(8.0, 2.0) == pytest.approx(2.0 * math.pi * 16.0)
    assert break_force(8.0, 2.0, 0.75) == pytest.approx(0.25 * break_force(8.0, 2.0))
    assert break_force(8.0, 2.0, 1.0) == 0.0


def test_a_full_cut_detaches_and_the_jaws_keep_the_fruit():
    r = rig(seed=11)
    r.approach()
    r.grasp()
    assert r.sensors.latest().in_place
    r.cutter.extend()
    assert r.cutter.state() is CutterState.EXTENDING
    r.run(1.6)
    assert r.cutter.state() is CutterState.EXTENDED and r.cutter.slide_position_m() == pytest.approx(0.035)
    r.cutter.cut()
    assert r.cutter.state() is CutterState.CUTTING and r.cutter.relay_on()
    r.run(0.6)
    assert r.cutter.state() is CutterState.DONE and r.cutter.strokes == 1
    events = r.world.drain_events()
    (detach,) = [e for e in events if e["event"] == "detach"]
    assert detach["cause"] == "cut" and detach["cut_fraction"] == 1.0
    assert [e["fraction"] for e in events if e["event"] == "cut"] == [1.0]
    assert not r.fruit.truth.attached and not r.fruit.truth.damaged
    held = np.array(p.getBasePositionAndOrientation(r.fruit.truth.body, physicsClientId=r.world.client)[0])
    r.run(1.0)
    still = np.array(p.getBasePositionAndOrientation(r.fruit.truth.body, physicsClientId=r.world.client)[0])
    assert np.linalg.norm(still - held) < 0.01 and r.gripper.holding()        # cut above the grip: held
    r.cutter.retract()
    r.gripper.open_fully()
    r.run(1.5)
    assert r.cutter.state() is CutterState.RETRACTED
    assert r.fruit.truth.lost                                                   # dropped on the floor
    r.world.close()


def test_a_cut_with_the_slide_retracted_misses():
    r = rig(seed=12)
    r.approach()
    r.grasp()
    r.cutter.cut()
    r.run(0.6)
    assert r.cutter.strokes == 1 and r.fruit.cut_fraction == 0.0
    assert r.fruit.truth.attached and not r.events("detach")
    r.world.close()


def test_a_partial_cut_leaves_the_fruit_attached():
    """Grasped 25 mm too deep (behind the pad: no sensor fires), the blade reaches part of the peduncle."""
    r = rig(seed=13, stem_mm=8.0)
    r.approach(depth_m=-0.025)
    r.grasp()
    assert r.sensors.latest().count == 0
    r.cut_through()
    events = r.world.drain_events()
    (cut,) = [e for e in events if e["event"] == "cut"]
    assert 0.1 < cut["fraction"] < 0.9
    assert r.fruit.truth.attached and not any(e["event"] == "detach" for e in events)
    assert r.plant.strength(r.fruit) > 10 * r.fruit.mass * 9.81              # the uncut fibres hold
    r.cutter.cut()                                                            # the same stroke again: no further
    r.run(0.6)
    assert r.fruit.cut_fraction == pytest.approx(cut["fraction"], abs=1e-4) and r.fruit.truth.attached
    r.world.close()


def test_a_cut_too_low_damages_the_fruit():
    """With the tool's +y pointing down the peduncle the blade swings through the fruit's shoulder."""
    r = rig(seed=14, stem_mm=7.0)
    r.rotation = r.rotation @ np.diag([-1.0, -1.0, 1.0])                      # turn the tool 180 deg about z
    pick = r.fruit.truth.extra["calyx"] + 0.010 * r.fruit.truth.extra["peduncle_axis"]
    r.glide(pick - 0.08 * r.rotation[:, 2], pick, 1.0)
    r.cutter.extend()
    r.run(1.6)
    r.cutter.cut()
    r.run(0.6)
    damage = r.events("damage")
    assert damage and damage[0]["cause"] == "blade" and r.fruit.truth.damaged
    r.world.close()
