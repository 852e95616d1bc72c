"""The grasp leaves on the simulated strawberry robot: outcomes come from the physics, the tool is put
on the fruit by the harness (ground truth, as the paper's operator guides the gripper)."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from grasp_harness import PROFILE, fruit_position, robot_at_fruit, run_on, tcp_in_tool

from harvest_bt.robot import Robot, load_profile

from harvest_bt.sim.crops.strawberry import tension_strength

ALGORITHM_1 = """
sequence:
  - set: {key: target, value: {radius: %(radius)f}}
  - retry:
      sequence:
        - preshape: {target: "{target}", gap_m: 0.0}
        - selector:
            - parallel:
                - evaluate_criteria: {secure: "{secure}", force_ref: "{force_ref}", criterion: "{criterion}",
                                      reposition: "{reposition}"}
                - fuzzy_regulate: {force_ref: "{force_ref}", secure: "{secure}"}
              policy: all
              name: grasp
            - force_failure:
                sequence:
                  - release: {target: "{target}"}
                  - reposition: {reposition: "{reposition}"}
    attempts: 3
    name: attempts
"""
GRASP = "sequence/attempts/sequence/selector/grasp"


def _algorithm_1(robot, fruit, ticks=700):
    return run_on(robot, ALGORITHM_1 % {"radius": fruit.radius}, ticks)


def _cosine_xy(move, offset):
    """Cosine between a reposition move and the fruit's offset, in the tool's x-y plane."""
    return np.dot(move[:2], offset[:2]) / np.linalg.norm(offset[:2]) / np.linalg.norm(move[:2])


def test_a_correct_grasp_gets_secure_without_any_criterion():
    robot, fruit = robot_at_fruit(seed=2)
    try:
        trace = _algorithm_1(robot, fruit)
        assert trace.status == "SUCCESS"
        criteria = trace.events("criteria")
        assert [e["fired"] for e in criteria] == [None]
        forces = trace.events("force", node_glob=f"{GRASP}/fuzzy_regulate")
        ticked = [s for s in trace.statuses(f"{GRASP}/fuzzy_regulate") if s is not None]
        assert len(forces) == len(ticked) > 50                         # one force event per tick
        f_eq = np.array([e["F_eq"] for e in forces])
        assert 5.82 <= f_eq[-1] <= 6.18 and f_eq.max() < 7.0             # secure band, Table IV's 7 N
        assert not trace.events("damage") and not fruit.truth.damaged
        assert trace.first_tick(GRASP, "SUCCESS") == criteria[0]["tick"]
    finally:
        robot.close()


def test_the_regulator_never_pushes_past_the_damage_limit_and_a_halt_stops_the_motor():
    robot, fruit = robot_at_fruit(seed=4)
    try:
        gripper = robot.drivers["gripper"]
        trace = run_on(robot, """
sequence:
  - set: {key: target, value: {radius: %f}}
  - preshape: {target: "{target}", gap_m: 0.0}
  - timeout:
      fuzzy_regulate: {f_ref: 12.0, finish_when_secure: false}
    seconds: 10.0
""" % fruit.radius, 600)
        assert trace.status == "FAILURE"                                # the timeout halted it
        forces = trace.events("force")
        assert {e["F_ref"] for e in forces} == {gripper.max_force_n - 2.0}
        assert max(e["F_eq"] for e in forces) < gripper.max_force_n
        assert not trace.events("damage") and not fruit.truth.damaged
        assert not gripper.is_moving()
    finally:
        robot.close()


def test_an_offset_fruit_fires_offset_below_2n_then_release_reposition_and_regrasp_succeed():
    robot, fruit = robot_at_fruit(seed=2, disturbances={"approach_offset_mm": [8, 12]})
    try:
        before = tcp_in_tool(robot, fruit_position(robot, fruit))
        trace = _algorithm_1(robot, fruit)
        first = trace.events("criteria")[0]
        assert first["fired"] == "offset" and first["F_eq"] < 2.0
        assert max(abs(t) for t in first["T"]) > 3.0
        assert first["reposition"][2] > 0.0 and first["reposition"][:2] == [0.0, 0.0]   # forward, along z
        trace.assert_event_order(["criteria", "release", "reposition", "criteria"])
        assert trace.status == "SUCCESS" and trace.events("criteria")[-1]["fired"] is None
        after = tcp_in_tool(robot, fruit_position(robot, fruit))
        assert abs(before[2]) > 0.008 and abs(after[2]) < 0.004         # the fruit now sits on axis l
        assert not fruit.truth.damaged
    finally:
        robot.close()


def test_an_uneven_fruit_fires_uneven_and_the_move_points_at_the_fruit():
    robot, fruit = robot_at_fruit(seed=9, disturbances={"lateral_offset_mm": [8, 12]})
    try:
        offset = tcp_in_tool(robot, fruit_position(robot, fruit))
        trace = _algorithm_1(robot, fruit)
        first = trace.events("criteria")[0]
        assert first["fired"] == "uneven" and first["F_eq"] < 2.0
        move = np.array(first["reposition"])
        assert move[2] == 0.0 and _cosine_xy(move, offset) > 0.5         # towards the fruit, within 60 deg
        release = "sequence/attempts/sequence/selector/force_failure/sequence/release"
        assert trace.first_tick(release, "RUNNING") == first["tick"]    # releasing from the same tick
    finally:
        robot.close()


CENTRING = """
sequence:
  - set: {key: target, value: {radius: %f}}
  - preshape: {target: "{target}", gap_m: 0.008}
  - preshape: {target: "{target}", gap_m: 0.0, centring: "{centring}"}
  - centre: {centring: "{centring}"}
  - preshape: {target: "{target}", gap_m: 0.0}
"""


@pytest.mark.parametrize("misplaced_mm", [-3.0, 2.0])
def test_a_fruit_met_by_one_side_is_centred_before_force_control(misplaced_mm):
    """The tool sits below (-) or above (+) the fruit: finger 1 (up) or fingers 2 and 3 meet it first and
    stop the pre-close while the others are millimetres away; centre moves the tool onto the fruit."""
    robot, fruit = robot_at_fruit(seed=2, lateral_mm=misplaced_mm, lateral_axis="x")
    try:
        offset = tcp_in_tool(robot, fruit_position(robot, fruit))
        trace = run_on(robot, CENTRING % fruit.radius, 300)
        _, first, last = trace.events("preshape")          # to 8 mm, to the fruit, again
        (centring,) = trace.events("centring")
        after = tcp_in_tool(robot, fruit_position(robot, fruit))
    finally:
        robot.close()
    assert trace.status == "SUCCESS" and first["contact"]
    assert first["to_steps"] - first["stopped_at"] > 300                 # stopped a millimetre and more short
    move = np.array(centring["vector"])
    assert move[2] == 0.0 and _cosine_xy(move, offset) > 0.95 and 0.001 < np.linalg.norm(move) <= 0.004
    assert np.linalg.norm(offset[:2]) > 0.0017 and np.linalg.norm(after[:2]) < 0.0007   # on the axis now
    assert last["to_steps"] - last["stopped_at"] < 160                   # all pads within 0.5 mm of the fruit
    assert "repositions" not in trace.result                             # not a criterion's reposition


def test_a_centred_fruit_needs_no_centring():
    robot, fruit = robot_at_fruit(seed=2)
    try:
        trace = run_on(robot, CENTRING % fruit.radius, 300)
    finally:
        robot.close()
    assert trace.status == "SUCCESS" and not trace.events("centring")
    assert {e["stopped_at"] for e in trace.events("preshape")[1:]} == {trace.events("preshape")[1]["to_steps"]}


ONE_SIDED = """
sequence:
  - set: {key: target, value: {radius: %f}}
  - preshape: {target: "{target}", gap_m: 0.0, centring: "{centring}", push_frames: %d}
  - evaluate_criteria: {centring: "{centring}", reposition: "{reposition}"}
"""


def test_a_fruit_pushed_aside_stops_the_pre_close_and_fires_uneven_at_the_first_touch():
    """The plant yields 8-12 mm sideways: fingers 2 and 3 lift the fruit with about its weight (under the
    0.3 N contact load) for millimetres. The push rule stops there; without it the pre-close runs on."""
    shortfalls = {}
    for push_frames in (3, 0):
        robot, fruit = robot_at_fruit(seed=1, disturbances={"lateral_offset_mm": [8, 12]})
        try:
            offset = tcp_in_tool(robot, fruit_position(robot, fruit))
            trace = run_on(robot, ONE_SIDED % (fruit.radius, push_frames), 100)
        finally:
            robot.close()
        (preshape,) = trace.events("preshape")
        shortfalls[push_frames] = preshape["to_steps"] - preshape["stopped_at"]
        if push_frames:
            first = trace.events("criteria")[0]
            assert first["fired"] == "uneven" and first["F_eq"] < 0.5
            assert first["tick"] == trace.events("preshape")[0]["tick"]            # on its first frame
            move = np.array(first["reposition"])
            assert move[2] == 0.0 and _cosine_xy(move, offset) > 0.5           # towards the fruit, within 60 deg
    assert np.linalg.norm(offset[:2]) > 0.008
    assert shortfalls[3] > 1000 > 300 > shortfalls[0]                       # 3 mm short, against 1 mm


TWIST = """
sequence:
  - set: {key: target, value: {radius: %(radius)f}}
  - preshape: {target: "{target}", gap_m: 0.0}
  - parallel:
      - evaluate_criteria: {secure: "{secure}", force_ref: "{force_ref}"}
      - fuzzy_regulate: {force_ref: "{force_ref}", secure: "{secure}"}
    policy: all
  - parallel:
      - fuzzy_regulate: {finish_when_secure: false}
      - twist_detach: {%(twist)s}
    policy: one
"""


@pytest.mark.parametrize("twist, low, high, bend", [
    ("technique: B", 2.4, 5.1, (40.0, 95.0)),                      # Table I technique B: 1.57-5.10 N
    ("technique: A, retract_frame: down", 12.5, 15.5, (0.0, 10.0)),  # pure tension: 13.94 N at 2.17 mm
])
def test_twist_detach_technique_b_needs_a_quarter_of_the_pull_of_technique_a(twist, low, high, bend):
    robot, fruit = robot_at_fruit(seed=4, disturbances={"stem_diameter_mm": [2.17, 2.17],
                                                        "peduncle_tilt_deg": [0, 0]})
    try:
        trace = run_on(robot, TWIST % {"radius": fruit.radius, "twist": twist}, 700)
        assert trace.status == "SUCCESS", trace.result
        (detach,) = trace.events("detach")
        assert low <= detach["force_n"] <= high and bend[0] <= detach["bend_deg"] <= bend[1]
        assert tension_strength(2.17) == pytest.approx(13.94, abs=0.01)
        motion = trace.events("detach_motion")
        assert [m["phase"] for m in motion] == ["start", "done"] and motion[-1]["F_eq"] > 4.0
        assert not fruit.truth.attached and not fruit.truth.damaged
    finally:
        robot.close()


def _block(robot, position):
    """A 4 cm box at ``position`` in the planning copy only (what the leaf checks; the arm never meets it)."""
    cid = robot.drivers["arm"].collision_world().client
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.02] * 3, physicsClientId=cid)
    p.createMultiBody(0.0, shape, -1, list(position), physicsClientId=cid)


def _wrist_after(robot, axis, angle_deg):
    """Where the wrist (10 cm behind the grasp centre) would be after rotating the tool about its ``axis``."""
    pose = robot.drivers["arm"].tool_pose()
    turned = pose[:3, :3] @ Rotation.from_rotvec(np.asarray(axis) * np.radians(angle_deg)).as_matrix()
    return pose[:3, 3] - 0.10 * turned[:, 2]


@pytest.mark.parametrize("blocked, options, used", [
    ([], "other_axes: [yaw]", ("pitch", 60.0)),                   # free: the given bend
    ([60], "other_axes: [yaw]", ("yaw", -60.0)),                  # -60 pitch is free to 35 deg only here
    ([60], "other_axes: []", ("pitch", -30.0)),                   # as far as it is free, less a 5 deg step
])
def test_twist_detach_bends_the_way_that_is_free(blocked, options, used):
    robot, fruit = robot_at_fruit(seed=4, disturbances={"stem_diameter_mm": [2.17, 2.17],
                                                        "peduncle_tilt_deg": [0, 0]})
    try:
        for angle in blocked:
            _block(robot, _wrist_after(robot, (0, 1, 0), angle))
        trace = run_on(robot, TWIST % {"radius": fruit.radius,
                                       "twist": f"technique: B, angle_deg: 60, {options}"}, 700)
        start = trace.events("detach_motion")[0]
        assert (start["axis"], start["angle_deg"]) == used
        assert trace.status == "SUCCESS", trace.result
        assert not fruit.truth.damaged
    finally:
        robot.close()


def test_twist_detach_fails_without_moving_when_no_bend_is_free():
    robot, fruit = robot_at_fruit(seed=4)
    try:
        for angle in (10, -10):
            _block(robot, _wrist_after(robot, (0, 1, 0), angle))
        before = robot.drivers["arm"].joint_positions()
        trace = run_on(robot, TWIST % {"radius": fruit.radius, "twist": "technique: B, angle_deg: 60"}, 700)
        assert trace.status == "FAILURE"
        assert "no free wrist rotation of at least 30 deg either way" in trace.result["reason"]
        assert trace.events("detach_motion")[0]["angle_deg"] is None
        assert np.max(np.abs(robot.drivers["arm"].joint_positions() - before)) < 0.01   # it never rotated
    finally:
        robot.close()


def test_twist_detach_fails_with_a_reason_when_nothing_is_held():
    robot, fruit = robot_at_fruit(seed=4)
    try:
        trace = run_on(robot, "twist_detach: {technique: B}\n", 200)
        assert trace.status == "FAILURE"
        assert "grip lost during the rotate" in trace.result["reason"]
        assert trace.events("detach_motion")[-1]["phase"] == "failed"
        assert not robot.drivers["arm"].status().state.value == "moving"
    finally:
        robot.close()


def test_leaves_fail_clearly_on_bad_inputs():
    robot, fruit = robot_at_fruit(seed=4)
    try:
        no_radius = run_on(robot, "sequence:\n  - set: {key: t, value: {}}\n  - preshape: {target: '{t}'}\n", 20)
        assert no_radius.result["reason"] == "sequence/preshape failed: the target has no radius to pre-close to"
        too_far = run_on(robot, "sequence:\n  - set: {key: v, value: [0.0, 0.0, 0.05]}\n"
                                "  - reposition: {reposition: '{v}'}\n", 20)
        assert too_far.result["reason"] == "sequence/reposition failed: reposition of 50.0 mm exceeds 30 mm"
    finally:
        robot.close()


def test_preshape_counts_contact_only_near_the_target_so_the_start_up_transient_does_not_stop_it():
    """A fresh robot's gripper settles in its first steps with a large reading on the PPS (991 N on
    finger 1 in the first frame here; it lasted 0.2 s before the stem model changed): a pre-close
    started at t = 0 (the mission's, beside the arm's first move) once stopped on it at step 4. With
    ``reach_m`` contact counts only near the target's surface, so it runs to its width."""
    tree = """
sequence:
  - set: {key: target, value: {radius: 0.013}}
  - preshape: {target: "{target}", gap_m: 0.004, reach_m: 0.01}
"""
    robot = Robot(load_profile(PROFILE), "strawberry_standard", 3, {})
    try:
        (event,) = run_on(robot, tree, 200).events("preshape")
    finally:
        robot.close()
    assert not event["contact"] and event["stopped_at"] == event["to_steps"]


def test_regulating_an_empty_gripper_fails_instead_of_running_for_ever():
    from harvest_bt.testing import run_tree

    # (after the gripper's settling transient of the first 0.2 s, which the PPS reads as contact)
    trace = run_tree("tree: t\nrobot: sim_strawberry\nscenario: strawberry_standard\nroot:\n"
                     "  sequence: [wait: {seconds: 0.4}, fuzzy_regulate: {}]\n", ticks=600)
    assert trace.status == "FAILURE"
    assert trace.result["reason"] == ("sequence/fuzzy_regulate failed: closed for 4 s without touching: no fruit "
                                      "between the fingers")
    assert trace.first_tick("sequence/fuzzy_regulate", "FAILURE") == 10 + 100  # 4 s at 25 Hz after the wait
    assert all(e["d_phi"] >= 0 for e in trace.events("force"))  # it only ever closed
