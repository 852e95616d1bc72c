"""Fixtures of the simulation tests: a world with a floor and a UR5 on a pedestal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harvest_bt.sim import props, ur5
from harvest_bt.sim.drivers.arm import SimArm, SimArmParams
from harvest_bt.sim.world import SimWorld

BASE_POSITION = (0.0, 0.0, 0.6)
TOOL_OFFSET = 0.15
READY = np.radians([0.0, -90.0, 90.0, -90.0, -90.0, 0.0])


@pytest.fixture
def world():
    w = SimWorld(seed=0)
    yield w
    w.close()


@pytest.fixture
def arm(world: SimWorld) -> SimArm:
    """A UR5 with a 15 cm tool standing on a 0.6 m pedestal, settled at its home pose."""
    floor = props.add_floor(world.client)
    pedestal = props.add_pedestal(world.client, BASE_POSITION)
    base = ur5.base_transform(BASE_POSITION, 0.0)
    driver = SimArm(world, base, SimArmParams(tool_offset_m=TOOL_OFFSET), supports=(floor, pedestal))
    world.step(24)
    return driver


def run_until_done(world: SimWorld, arm: SimArm, max_seconds: float = 20.0, each_step=None) -> int:
    """Step until the arm's motion is done; returns the number of steps taken."""
    steps = 0
    while not arm.status().done and steps < max_seconds * world.physics_hz:
        world.step()
        steps += 1
        if each_step is not None:
            each_step()
    return steps


def random_pose_q(rng: np.random.Generator) -> np.ndarray:
    """A random configuration away from the wrist singularity (|sin q5| > 0.2)."""
    while True:
        q = rng.uniform(-math.pi, math.pi, 6)
        if abs(math.sin(q[4])) > 0.2:
            return q
