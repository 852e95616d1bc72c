"""``back_out`` in a tree: the arm goes back the way it came (the protective-stop case itself, an arm
pressing on what it hit, is tested on the arm: tests/sim/test_sim_arm.py)."""

from __future__ import annotations

import numpy as np

from harvest_bt.testing import run_tree

TREE = """
tree: back_out
robot: sim_strawberry
scenario: strawberry_standard
root:
  sequence:
%s
"""


def test_back_out_returns_the_tool_along_the_way_it_came():
    seen = {}

    def keep(robot):
        arm = robot.drivers["arm"]
        seen["start"] = arm.tool_pose()[:3, 3]
        robot.backend.scene.world.add_step_hook(lambda world: seen.update(end=arm.tool_pose()[:3, 3]))

    steps = "    - approach: {distance_m: 0.06, speed_m_s: 0.1}\n    - back_out: {seconds: 0.3}"
    trace = run_tree(TREE % steps, setup_robot=keep, ticks=200)
    assert trace.status == "SUCCESS"
    moved = seen["end"] - seen["start"]     # the line's last 0.3 s (with its slow-down) undone
    assert -0.05 < moved[2] < -0.03 and np.linalg.norm(moved[:2]) < 0.003


def test_back_out_fails_with_a_reason_when_the_arm_has_not_moved():
    trace = run_tree(TREE % "    - back_out: {seconds: 0.5}", ticks=20)
    assert trace.status == "FAILURE" and "has not moved" in trace.result["reason"]
