"""Algorithm 1 composed in YAML from the grasp leaves, run with ``harvest_bt.testing.run_tree`` on the
sim robot: detect and approach the first ripe fruit (the shared leaves), grasp under criteria and
fuzzy regulation with release / reposition / regrasp on a criterion, then twist-detach."""

from __future__ import annotations

from harvest_bt.testing import run_tree

TREE = """
tree: algorithm_1
robot: sim_strawberry
scenario: strawberry_standard
params: {attempts: 4}   # the mission's grasp_attempts
root:
  sequence:
    - detect: {crop: strawberry, targets: "{targets}"}
    - select_target: {targets: "{targets}", target: "{target}"}
    - plan_approach: {target: "{target}", trajectory: "{path}"}
    - move_to: {trajectory: "{path}"}
    - approach: {distance_m: 0.08}
    - retry:                                   # Algorithm 1, at most $attempts grasps
        sequence:
          - preshape: {target: "{target}", gap_m: 0.0}
          - selector:
              - parallel:                      # READSENSORS; criteria (eq. 3) beside FUZZYCONTROL
                  - evaluate_criteria: {secure: "{secure}", force_ref: "{force_ref}",
                                        criterion: "{criterion}", reposition: "{reposition}"}
                  - fuzzy_regulate: {force_ref: "{force_ref}", secure: "{secure}"}
                policy: all
                name: grasp
              - force_failure:                 # REPOSITIONGRIPPER with F_ref = 0, then grasp again
                  sequence:
                    - release: {target: "{target}", reposition: "{reposition}"}
                    - reposition: {reposition: "{reposition}"}
                name: reposition_gripper
      attempts: $attempts
      name: secure_grasp
    - parallel:                                # hold the force while the stem is bent and pulled
        - fuzzy_regulate: {finish_when_secure: false}
        - twist_detach: {technique: B}
      policy: one
      name: detach
"""


def test_algorithm_1_recovers_an_offset_grasp_and_detaches_the_fruit():
    trace = run_tree(TREE, seed=1, sets={"scenario.disturbances.approach_offset_mm": [8, 12],
                                         "scenario.disturbances.lateral_offset_mm": [0, 0]}, ticks=2500)
    assert trace.status == "SUCCESS", trace.result
    fired = [e["fired"] for e in trace.events("criteria")]
    assert fired[0] == "offset" and fired[-1] is None
    first = trace.events("criteria")[0]
    assert first["F_eq"] < 2.0
    trace.assert_event_order(["criteria", "release", "reposition", "criteria", "detach_motion", "detach"])
    assert trace.result["repositions"] == len(fired) - 1
    assert trace.result["detached"] == 1 and trace.result["damaged"] == 0
    assert max(e["F_eq"] for e in trace.events("force")) < 7.0
