"""Golden tick traces of the strawberry mission on one fruit: the grasp cases of issue 5.

Each case runs the packaged mission (trees/strawberry.yaml, sim_strawberry) on a one-fruit row of
one of the paper's experiment scenarios with a fixed seed. The test asserts what a user relies on
(which criterion fired, at what force, what followed) and then compares the whole trace with the
committed golden file: any change in behaviour shows as a diff. Regenerate after an intended change
with ``HARVEST_BT_REGEN_GOLDEN=1 pytest tests/strawberry/test_golden_missions.py`` and review it.
"""

from __future__ import annotations

from pathlib import Path

from harvest_bt.testing import Trace, assert_golden, run_tree

GOLDEN = Path(__file__).parent / "golden"
ONE_RIPE_FRUIT = {"scenario.fruits.count": 1, "scenario.fruits.ripe_fraction": 1.0}

# case -> (scenario, seed, extra --set values); seeds chosen where the case shows, then frozen.
CASES = {
    "correct": ("strawberry_correct", 0, {}),
    "offset": ("strawberry_offset", 1, {}),
    "uneven": ("strawberry_uneven", 0, {}),
    "not_graspable": ("strawberry_uneven", 6, {"grasp_attempts": 2}),
}


def run_case(name: str) -> Trace:
    scenario, seed, extra = CASES[name]
    return run_tree("strawberry", scenario=scenario, seed=seed, sets={**ONE_RIPE_FRUIT, **extra})


def fired(trace: Trace) -> list:
    return [event["fired"] for event in trace.events("criteria")]


def test_a_correct_grasp_is_secured_without_a_criterion_then_detached_and_deposited():
    trace = run_case("correct")
    assert fired(trace) == [None]  # secure: the checks stop
    trace.assert_event_order(["criteria", "detach", "deposit", "deposit_check"])
    assert trace.result["harvested"] == 1 and trace.result["damaged"] == 0
    secured = trace.events("criteria")[0]["tick"]
    assert max(e["F_eq"] for e in trace.events("force") if e["tick"] <= secured) < 7.0  # Table IV: under 7 N
    assert_golden(trace, GOLDEN / "correct.jsonl.gz")


def test_an_offset_grasp_fires_offset_early_then_is_repositioned_and_regrasped():
    trace = run_case("offset")
    criteria = trace.events("criteria")
    assert criteria[0]["fired"] == "offset" and criteria[0]["F_eq"] < 2.0
    assert criteria[-1]["fired"] is None
    trace.assert_event_order(["criteria", "release", "reposition", "criteria", "detach", "deposit"])
    assert trace.result["harvested"] == 1 and trace.result["repositions"] >= 1
    assert_golden(trace, GOLDEN / "offset.jsonl.gz")


def test_an_uneven_grasp_fires_uneven_then_releases_and_repositions_towards_the_least_loaded_finger():
    trace = run_case("uneven")
    criteria = trace.events("criteria")
    assert criteria[0]["fired"] == "uneven" and criteria[0]["F_eq"] < 2.0
    assert criteria[-1]["fired"] is None
    trace.assert_event_order(["criteria", "release", "reposition", "criteria", "detach", "deposit"])
    assert trace.result["harvested"] == 1
    move = trace.events("reposition")[0]["vector"]
    assert move[2] == 0.0 and (move[0] or move[1])  # in the tool's x-y plane, not along the fingers
    assert_golden(trace, GOLDEN / "uneven.jsonl.gz")


def test_a_fruit_not_graspable_after_n_repositions_is_skipped_with_a_reason_and_the_mission_goes_on():
    trace = run_case("not_graspable")
    assert len(fired(trace)) == 2 and None not in fired(trace)  # two grasps (one reposition), both fired
    skip = trace.events("skip")
    assert len(skip) == 1 and skip[0]["reason"] == "not graspable: a criterion fired on every grasp"
    assert trace.status == "SUCCESS"  # the row is done: nothing ripe left that is not skipped
    assert trace.result["failures"] == {"skipped: not graspable: a criterion fired on every grasp": 1}
    assert trace.result.get("harvested", 0) == 0
    assert_golden(trace, GOLDEN / "not_graspable.jsonl.gz")
