"""The shared harvesting leaves on the simulated strawberry robot: detect, plan_approach, motions."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from py_trees.common import Status

from harvest_bt.behaviours.common.poses import backed_off, facing, horizontal_from
from harvest_bt.leaf import Leaf
from harvest_bt.registry import REGISTRY
from harvest_bt.testing import run_tree

ROBOT = "robot: sim_strawberry\nscenario: strawberry_standard\n"

PLAN = ROBOT + """tree: plan
params: {checks: 1500, limit: 2.0}
root:
  sequence:
    - detect: {crop: strawberry, targets: "{targets}"}
    - select_target: {targets: "{targets}", target: "{target}"}
    - plan_approach: {target: "{target}", trajectory: "{path}", checks_per_tick: $checks, time_limit_s: $limit}
"""

GIVEN_TARGET = ROBOT + """tree: plan_given
params: {x: 0.32, y: 0.5, z: 0.85}     # beyond the end of the row: no fruit within reach of the gripper
root:
  sequence:
    - set: {key: target, value: {position: [$x, $y, $z], radius: 0.015}}
    - plan_approach: {target: "{target}", trajectory: "{path}"}
"""


def _body(robot, position, half, shape=p.GEOM_BOX) -> int:
    client = robot.backend.scene.world.client
    if shape == p.GEOM_BOX:
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    else:
        collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=half[0], height=2 * half[2], physicsClientId=client)
    return p.createMultiBody(0, collision, -1, position, physicsClientId=client)


def _truth(robot) -> list[tuple[bool, np.ndarray]]:
    world = robot.backend.scene.world
    return [(f.ripe, np.array(p.getBasePositionAndOrientation(f.body, physicsClientId=world.client)[0]))
            for f in world.fruits]


def test_detect_finds_every_ripe_fruit_of_the_standard_scene_and_no_unripe_one():
    seen = {}
    trace = run_tree(ROBOT + "tree: d\nroot:\n  detect: {crop: strawberry, targets: '{targets}'}\n",
                     setup_robot=lambda robot: seen.update(truth=_truth(robot)))
    event = trace.events("detect")[0]
    ripe = [pos for is_ripe, pos in seen["truth"] if is_ripe]
    unripe = [pos for is_ripe, pos in seen["truth"] if not is_ripe]
    assert event["ripe"] == len(ripe) == 4 and event["unripe"] == len(unripe) == 2
    for target in event["targets"]:
        assert min(np.linalg.norm(target - r) for r in ripe) < 0.003
        assert min(np.linalg.norm(target - u) for u in unripe) > 0.02
    assert trace.status == "SUCCESS"


def test_detect_reports_nothing_ripe_as_its_own_outcome():
    tree = ROBOT + """tree: picked
root:
  selector:
    - detect: {crop: strawberry, targets: "{targets}", nothing_ripe: "{done}"}
    - check: {key: done, equals: true}
"""
    trace = run_tree(tree, sets={"scenario.fruits.ripe_fraction": 0.0})
    assert trace.statuses("selector/detect") == ["FAILURE"]
    assert trace.events("detect")[0]["ripe"] == 0 and trace.status == "SUCCESS"


def _first_target_goal(robot) -> tuple[np.ndarray, np.ndarray]:
    """The leftmost ripe fruit and the first IK solution of its pre-grasp pose (as plan_approach finds them)."""
    arm = robot.drivers["arm"]
    target = min((pos for ripe, pos in _truth(robot) if ripe), key=lambda q: q[0])
    return target, arm.ik(backed_off(facing(target, horizontal_from(arm.base[:3, 3], target)), 0.08))[0]


def test_plan_approach_goes_around_a_stem_that_blocks_the_straight_line():
    blocked = {}

    def stem_on_the_straight_line(robot):
        arm = robot.drivers["arm"]
        _, goal = _first_target_goal(robot)
        # The stem stands where the wrist passes, on the joint-space line, farthest from the base's
        # axis (nearer the axis a stem would block every turn of the base, not just this line).
        along = [arm.kinematics.link_frames(arm.home + s * (goal - arm.home))[k][:3, 3]
                 for s in np.linspace(0.2, 0.8, 13) for k in (5, 6, 7)]
        stem = max(along, key=lambda point: np.hypot(point[0], point[1]))
        _body(robot, stem, (0.01, 0.0, 0.15), shape=p.GEOM_CYLINDER)
        checker = arm.collision_world()
        assert checker.is_valid(arm.home) and checker.is_valid(goal)
        straight = [arm.home + s * (goal - arm.home) for s in np.linspace(0, 1, 60)]
        blocked["straight_is_free"] = all(checker.is_valid(q) for q in straight)

    trace = run_tree(PLAN, setup_robot=stem_on_the_straight_line)
    assert blocked["straight_is_free"] is False
    assert trace.status == "SUCCESS", trace.result
    plan = trace.events("plan")[0]
    assert plan["waypoints"] > 2 and "reason" not in plan


@pytest.mark.parametrize("case, expected", [
    ("far_away", "IK unreachable"),
    ("box_around_the_arm", "start in collision"),
    ("box_at_the_pre_grasp_pose", "goal in collision"),
    ("one_check_per_tick", "no path within the time limit"),
])
def test_plan_approach_failure_reasons(case, expected):
    sets: dict = {}
    setup = None
    if case == "far_away":
        sets = {"y": 1.6}
    elif case == "box_around_the_arm":
        def setup(robot):
            _body(robot, robot.drivers["arm"].fk(robot.drivers["arm"].home)[:3, 3], (0.06, 0.06, 0.06))
    elif case == "box_at_the_pre_grasp_pose":
        def setup(robot):
            arm = robot.drivers["arm"]
            target = np.array([0.32, 0.5, 0.85])
            pre = backed_off(facing(target, horizontal_from(arm.base[:3, 3], target)), 0.08)
            _body(robot, pre[:3, 3], (0.05, 0.05, 0.05))
    tree = GIVEN_TARGET
    if case == "one_check_per_tick":  # one tick of one check: RRTConnect cannot join its trees in time
        tree = tree.replace('trajectory: "{path}"}', 'trajectory: "{path}", checks_per_tick: 1, time_limit_s: 0.04}')
    trace = run_tree(tree, sets=sets, setup_robot=setup)
    assert trace.status == "FAILURE"
    plan = trace.events("plan")[-1]
    assert plan["reason"] == expected
    assert trace.result["reason"] == f"sequence/plan_approach failed: {expected}"


@pytest.mark.parametrize("start_fix_rad", [0.15, 0.0])
def test_a_start_touching_an_obstacle_is_fixed_to_a_free_state_nearby(start_fix_rad):
    """A box 5 mm inside the gripper's planning stand-in at home (a fruit the arm pushed, say): the plan
    starts from a free state a few hundredths of a radian away, and the arm goes there first, then on
    to the pre-grasp pose; without the fix the plan fails."""
    def box_against_the_gripper(robot):
        arm = robot.drivers["arm"]
        tool = arm.fk(arm.home)
        _body(robot, tool[:3, 3] + tool[:3, 1] * 0.045, (0.01, 0.01, 0.01))
        assert not arm.collision_world().is_valid(arm.home)

    tree = GIVEN_TARGET.replace('trajectory: "{path}"}', f'trajectory: "{{path}}", start_fix_rad: {start_fix_rad}}}'
                                                        '\n    - move_to: {trajectory: "{path}"}')
    trace = run_tree(tree, setup_robot=box_against_the_gripper)
    if not start_fix_rad:
        assert trace.status == "FAILURE" and trace.events("plan")[-1]["reason"] == "start in collision"
        assert not trace.events("start_fixed")
        return
    assert trace.status == "SUCCESS", trace.result                  # planned and followed
    (fixed,) = trace.events("start_fixed")
    assert 0.0 < fixed["moved_rad"] <= 0.15


@pytest.mark.parametrize("yaws, expected", [("[0]", "goal in collision"), ("[0, 45, -45]", None)])
def test_plan_approach_turns_the_approach_past_a_box_on_the_straight_one(yaws, expected):
    """A box at the horizontal pre-grasp pose: with turned approaches allowed, one 45 deg off is planned."""
    def box_at_the_pre_grasp_pose(robot):
        arm = robot.drivers["arm"]
        target = np.array([0.32, 0.5, 0.85])
        pre = backed_off(facing(target, horizontal_from(arm.base[:3, 3], target)), 0.08)
        _body(robot, pre[:3, 3], (0.01, 0.01, 0.01))

    tree = GIVEN_TARGET.replace('trajectory: "{path}"}', f'trajectory: "{{path}}", yaw_options_deg: {yaws}}}')
    trace = run_tree(tree, setup_robot=box_at_the_pre_grasp_pose)
    plan = trace.events("plan")[-1]
    assert plan.get("reason") == expected
    assert trace.status == ("FAILURE" if expected else "SUCCESS")


def test_plans_are_deterministic_for_a_seed():
    first, second = run_tree(PLAN, seed=4), run_tree(PLAN, seed=4)
    assert first.records[1:] == second.records[1:]  # the header names each run's temporary file
    assert first.events("plan")[0]["seed"] == 4000


def test_move_to_fails_clearly_without_a_trajectory():
    tree = ROBOT + "tree: m\nroot:\n  sequence:\n    - set: {key: path, value: []}\n    - move_to: {trajectory: '{path}'}\n"
    trace = run_tree(tree)
    assert trace.result["reason"] == "sequence/move_to failed: no trajectory to follow"


class WallAheadOfTheWrist(Leaf):
    """Test stand-in for the world changing: puts a thin wall 9 cm ahead of the wrist, above the
    gripper, so the gripper passes under it and the wrist hits it halfway through the approach."""

    def update(self) -> Status:
        arm = self.ctx.driver("arm")
        tool = arm.tool_pose()
        wrist = arm.kinematics.link_frames(arm.joint_positions())[4][:3, 3]
        _body(self.ctx.robot, wrist + 0.09 * tool[:3, 2], (0.08, 0.005, 0.03))
        return Status.SUCCESS


REGISTRY.register("test_wall_ahead_of_the_wrist", WallAheadOfTheWrist)


def test_approach_stops_and_fails_when_the_arm_would_collide():
    tree = PLAN + """    - move_to: {trajectory: "{path}"}
    - test_wall_ahead_of_the_wrist: {}
    - approach: {distance_m: 0.08}
"""
    trace = run_tree(tree)
    assert trace.status == "FAILURE"
    assert trace.result["reason"].startswith("sequence/approach failed: the arm could not follow: collision")
    failed = [e for e in trace.events("motion") if e["action"] == "failed"]
    assert failed and failed[0]["kind"] == "approach"


def test_home_plans_back_and_succeeds_at_once_when_home():
    tree = PLAN + """    - move_to: {trajectory: "{path}"}
    - home: {}
    - home: {}
      name: home_again
"""
    trace = run_tree(tree)
    assert trace.status == "SUCCESS"
    assert [e["purpose"] for e in trace.events("plan")] == ["approach", "home"]
    assert trace.statuses("sequence/home_again")[-1] == "SUCCESS"
    assert trace.first_tick("sequence/home_again", "SUCCESS") == trace.first_tick("sequence/home", "SUCCESS")
