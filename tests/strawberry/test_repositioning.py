"""What made eq. 1 fire on every grasp in the mission (issue 5): a release too narrow for the move that
followed left the fruit resting on the pads, which dragged it along. These tests pin the fix down on the
sim robot (the stem's own model is tested in tests/sim/test_strawberry_crop.py)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from grasp_harness import fruit_position, robot_at_fruit, run_on

from harvest_bt.sim.backend import PybulletBackend, PybulletParams
from harvest_bt.sim.world import FruitTruth


def test_release_opens_wide_enough_for_the_lateral_move_that_follows():
    robot, fruit = robot_at_fruit(seed=2)
    try:
        gripper = robot.drivers["gripper"]
        trace = run_on(robot, """
sequence:
  - set: {key: target, value: {radius: %(r)f}}
  - set: {key: move, value: [0.006, 0.0, 0.0]}
  - preshape: {target: "{target}", gap_m: 0.0}
  - release: {target: "{target}", reposition: "{move}"}
  - set: {key: along, value: [0.0, 0.0, 0.004]}
  - release: {target: "{target}", reposition: "{along}"}
""" % {"r": fruit.radius}, 300)
        assert trace.status == "SUCCESS", trace.result
        wide, narrow = (e["to_steps"] for e in trace.events("release"))
        assert wide == gripper.steps_for_width(2 * (fruit.radius + 0.004 + 0.006))
        assert narrow == wide                    # an along-z move needs no more room (and release never closes)
    finally:
        robot.close()


def test_an_uneven_move_towards_finger_1_no_longer_lifts_and_drags_the_fruit():
    """Release with the move, then the move itself: the pads stay clear of the fruit, so it stays where it hangs."""
    robot, fruit = robot_at_fruit(seed=2)
    try:
        rest = fruit_position(robot, fruit)
        trace = run_on(robot, """
sequence:
  - set: {key: target, value: {radius: %(r)f}}
  - set: {key: move, value: [0.006, 0.0, 0.0]}
  - preshape: {target: "{target}", gap_m: 0.0}
  - release: {target: "{target}", reposition: "{move}"}
  - reposition: {reposition: "{move}"}
  - set: {key: forward, value: [0.0, 0.0, 0.008]}
  - reposition: {reposition: "{forward}"}
""" % {"r": fruit.radius}, 400)
        assert trace.status == "SUCCESS", trace.result
        moved = np.linalg.norm(fruit_position(robot, fruit) - rest)
        assert moved < 0.0015, moved                                 # neither lifted nor dragged along
    finally:
        robot.close()


def test_mission_metrics_count_harvested_fruit_and_the_cycle_time():
    fruits = [FruitTruth(0, 1, "strawberry", ripe=True, attached=False, deposited=True),
              FruitTruth(1, 2, "strawberry", ripe=True, attached=False, deposited=True, damaged=True),
              FruitTruth(2, 3, "strawberry", ripe=False, attached=False, deposited=True),
              FruitTruth(3, 4, "strawberry", ripe=True)]
    backend = PybulletBackend(PybulletParams(), robot=None)
    backend.scene = SimpleNamespace(world=SimpleNamespace(fruits=fruits, time=42.0))
    metrics = backend.metrics()
    assert metrics["harvested"] == 1 and metrics["cycle_time_s"] == 42.0
    assert metrics["damaged"] == 1 and metrics["deposited"] == 3 and metrics["ripe"] == 3
    backend.scene.world.fruits = fruits[3:]
    assert "cycle_time_s" not in backend.metrics() and backend.metrics()["harvested"] == 0
