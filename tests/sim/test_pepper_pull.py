"""Pulling does not detach a pepper: the plant bends and holds; only a pull above F_break tears it off."""

import numpy as np
import pybullet as p
import pytest

from test_pepper_rig import pepper_world


def _pull(world, fruit, direction, max_force_n, seconds=1.5):
    """A rigid hand welded to the fruit, moved 0.4 m away along ``direction`` but pulling with at most
    ``max_force_n`` (its constraint yields beyond that). Returns the largest attachment load seen."""
    cid = world.client
    world.keep_awake(fruit.truth.body)       # a dormant fruit sleeps, and ignores a moved constraint
    pos, orn = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=cid)
    hand = p.createConstraint(fruit.truth.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                              childFrameOrientation=orn, physicsClientId=cid)
    steps = int(seconds * 240)
    goal = np.array(pos) + 0.4 * np.asarray(direction) / np.linalg.norm(direction)
    loads = []
    for k in range(1, steps + 1):
        target = np.array(pos) + (goal - np.array(pos)) * min(1.0, 2.0 * k / steps)
        p.changeConstraint(hand, target.tolist(), jointChildFrameOrientation=orn, maxForce=max_force_n, physicsClientId=cid)
        world.step()
        loads.append(world.fruits[fruit.truth.fruit_id].attached and plant_load(world, fruit))
    p.removeConstraint(hand, physicsClientId=cid)
    return max(loads)


def plant_load(world, fruit):
    state = p.getConstraintState(fruit.attach, physicsClientId=world.client) if fruit.attach is not None else (0, 0, 0)
    return float(np.linalg.norm(state[:3]))


@pytest.mark.parametrize("direction", [(0.0, -1.0, 0.0), (0.0, -0.5, -1.0), (1.0, 0.0, 0.0)])
def test_a_strong_pull_bends_the_plant_but_does_not_detach(direction):
    world, plant = pepper_world(seed=21, stem_mm=8.0)
    fruit = plant.fruits[0]
    world.step(24)
    peak = _pull(world, fruit, direction, max_force_n=60.0)
    assert 50.0 < peak < plant.strength(fruit)                     # F_break = 2 MPa x 50 mm^2 = 100 N
    assert fruit.truth.attached and not fruit.truth.damaged
    events = world.drain_events()
    assert not any(e["event"] == "detach" for e in events)
    (shook,) = [e for e in events if e["event"] == "plant_shook"]
    assert shook["displacement_mm"] > 15.0
    world.step(720)                                                 # let go: the plant springs back
    rest = np.array(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0])
    assert np.linalg.norm(rest - fruit.rest_position) < 0.005
    world.close()


def test_a_pull_above_the_peduncle_strength_tears_the_fruit_off():
    world, plant = pepper_world(seed=22, stem_mm=6.0)             # F_break = 57 N
    fruit = plant.fruits[0]
    world.step(24)
    _pull(world, fruit, (0.0, -1.0, -0.3), max_force_n=150.0)
    events = world.drain_events()
    (detach,) = [e for e in events if e["event"] == "detach"]
    assert detach["cause"] == "torn" and detach["force_n"] == pytest.approx(plant.strength(fruit), rel=0.15)
    assert fruit.truth.damaged and fruit.truth.extra["damage_cause"] == "torn"
    world.close()
