"""The joint planner on the UR5 collision copy (``sim/collision.py``): around a stem that blocks the way."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from harvest_bt.behaviours.plan.joint_planner import FailureReason, PlannerSettings, plan
from harvest_bt.sim import ur5
from harvest_bt.sim.collision import CollisionWorld
from harvest_bt.sim.world import SimWorld
from plan_worlds import motion_valid, path_valid

BOUNDS = (list(ur5.LOWER), list(ur5.UPPER))
START = [-0.7, -1.2, 1.2, -1.57, -1.57, 0.0]  # forearm level at 0.49 m, tool pointing down
GOAL = [0.7, -1.2, 1.2, -1.57, -1.57, 0.0]  # the same pose turned 80 degrees about the base
THROUGH_STEM = [0.0, -1.2, 1.2, -1.57, -1.57, 0.0]  # halfway: the forearm crosses the stem
SETTINGS = PlannerSettings(seed=0, time_limit=5.0)


@pytest.fixture(scope="module")
def scene():
    """A UR5 at the origin on a floor, a 2 cm thick, 0.8 m tall stem 0.45 m out on the -x axis."""
    world = SimWorld(seed=0)
    c = world.client
    floor = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c), physicsClientId=c)
    stem_shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=0.01, height=0.8, physicsClientId=c)
    stem = p.createMultiBody(0, stem_shape, -1, [-0.45, 0.0, 0.4], physicsClientId=c)
    collision = CollisionWorld(world, np.eye(4), supports=[floor])
    yield collision, stem
    world.close()


def test_ur5_plans_around_a_stem_between_start_and_goal(scene):
    collision, _ = scene
    valid = collision.is_valid
    assert valid(START) and valid(GOAL)
    assert not motion_valid(valid, START, GOAL, step=SETTINGS.resolution)  # the straight turn hits the stem
    result = plan(START, GOAL, BOUNDS, valid, SETTINGS)
    assert result.ok, result.detail
    assert result.path[0] == START and result.path[-1] == pytest.approx(GOAL)
    assert path_valid(valid, result.path, step=SETTINGS.resolution)
    again = plan(START, GOAL, BOUNDS, valid, SETTINGS)
    assert again.path == result.path


def test_ur5_goal_touching_the_stem_is_goal_in_collision(scene):
    collision, stem = scene
    assert collision.hits(THROUGH_STEM)[0].body == stem
    result = plan(START, THROUGH_STEM, BOUNDS, collision.is_valid, SETTINGS)
    assert result.reason is FailureReason.GOAL_IN_COLLISION and result.slices == 0


def test_ur5_plans_to_any_ik_solution_of_the_goal_pose(scene):
    collision, _ = scene
    kinematics = ur5.UR5Kinematics()
    solutions = kinematics.ik(kinematics.fk(GOAL), seed=START)
    assert len(solutions) > 1
    result = plan(np.array(START), solutions, BOUNDS, collision.is_valid, SETTINGS)  # numpy in, lists out
    assert result.ok, result.detail
    reached = solutions[result.goal_index]
    assert result.path[-1] == pytest.approx(list(reached))
    assert all(type(v) is float for q in result.path for v in q)
    assert np.allclose(kinematics.fk(result.path[-1]), kinematics.fk(GOAL), atol=1e-6)
    assert path_valid(collision.is_valid, result.path, step=SETTINGS.resolution)
