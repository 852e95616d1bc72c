"""The mission recovers from a protective stop: the arm backs out the way it came and plans again."""

from __future__ import annotations

from harvest_bt.testing import run_tree

PICK = "sequence/selector/harvest_loop/next_fruit/selector/pick_fruit/sequence"


def test_a_carry_stopped_by_a_collision_backs_out_and_deposits_the_fruit_after_all():
    # seed 84: on the way down to the crate the wrist meets the crate's rim and the arm stops
    # pressing on it; every plan from there started in collision (the episode used to end FAILURE
    # at 'home: start in collision' with no fruit harvested).
    trace = run_tree("strawberry", seed=84)
    assert trace.first_tick(f"{PICK}/deposit_or_again/deposit", "FAILURE") is not None
    assert trace.first_tick(f"{PICK}/deposit_or_again/sequence/back_out", "SUCCESS") is not None
    assert trace.first_tick(f"{PICK}/deposit_or_again/sequence/deposit", "SUCCESS") is not None
    assert trace.status == "SUCCESS" and trace.result["harvested"] == 4 and trace.result["lost"] == 0
    assert trace.result["failures"] == {}
