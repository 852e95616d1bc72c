"""The Section 3.3 reposition rules on synthetic PPS frames (row 1 at the fingertip, finger 1 on +x)."""

import numpy as np
import pytest

from harvest_bt.behaviours.grasp.evaluate_criteria import EvaluateCriteria, EvaluateCriteriaParams
from harvest_bt.behaviours.grasp.tactile import finger_directions, load_centroids, offset_reposition, uneven_reposition
from harvest_bt.behaviours.regulate.pps_forces import finger_totals, offset_moments


def _frame(rows=None, fingers=(1.0, 1.0, 1.0)):
    frame = np.zeros((3, 6, 4))
    for k, total in enumerate(fingers):
        profile = np.asarray(rows if rows is not None else [0, 0, 1, 1, 0, 0], dtype=float)
        frame[k] = (total * profile / profile.sum())[:, None] / 4.0
    return frame


@pytest.mark.parametrize("rows, estimate, expected_mm", [
    ([1, 0, 0, 0, 0, 0], "max_row", 12.5),      # load at the fingertip: tool forward, 2.5 pitches
    ([1, 0, 0, 0, 0, 0], "centroid", 12.5),
    ([0, 1, 1, 0, 0, 0], "max_row", 7.5),
    ([0, 1, 1, 0, 0, 0], "centroid", 5.0),      # between rows 2 and 3
    ([0, 0, 0, 0, 1, 3], "max_row", -12.5),     # towards the palm: tool back
    ([0, 0, 0, 0, 1, 3], "centroid", -11.25),
])
def test_offset_moves_along_the_tool_axis_by_the_sign_of_the_moment(rows, estimate, expected_mm):
    frame = _frame(rows, fingers=(3.0, 2.0, 2.0))
    move = offset_reposition(frame, offset_moments(frame), 0.005, estimate)
    assert move[:2] == [0.0, 0.0] and move[2] * 1000 == pytest.approx(expected_mm)


def test_uneven_moves_away_from_the_unloaded_finger():
    for k in range(3):
        loads = [3.0, 2.12, 2.12]
        loads[k] = 0.0
        move = np.array(uneven_reposition(_frame(fingers=loads), 0.006))
        assert np.linalg.norm(move) == pytest.approx(0.006)
        assert np.dot(move, finger_directions()[k]) < -0.004          # the fruit approaches finger k
    both = np.array(uneven_reposition(_frame(fingers=(3.0, 0.0, 0.0)), 0.006))
    assert both == pytest.approx([0.006, 0.0, 0.0])                  # between two idle fingers: straight to 1
    assert uneven_reposition(_frame(fingers=(1.0, 0.7071, 0.7071)), 0.006) == pytest.approx([0.0, 0.0, 0.0])


def test_load_centroids_are_signed_distances_from_axis_l():
    frame = _frame([0, 0, 1, 1, 0, 0], fingers=(2.0, 1.0, 1.0))
    frame[1] = _frame([1, 0, 0, 0, 0, 0])[1]             # finger 2 loaded at the fingertip row
    assert load_centroids(frame, 0.005) * 1000 == pytest.approx([0.0, -12.5, 0.0])


@pytest.mark.parametrize("rows, limit_m, fires", [
    ([0, 0, 1, 3, 0, 0], 0.0025, False),   # T = 6 at 8 N, but the load sits 1.25 mm off axis l: held
    ([0, 0, 1, 3, 0, 0], 0.0, True),       # the paper's eq. 1 alone fires on it
    ([0, 0, 0, 1, 3, 0], 0.0025, True),    # 6.25 mm off: fires
])
def test_the_offset_criterion_needs_the_load_off_axis_l_not_only_a_large_moment(rows, limit_m, fires):
    leaf = EvaluateCriteria("criteria", params=EvaluateCriteriaParams(offset_limit_m=limit_m))
    frame = _frame(rows, fingers=(8.0, 6.0, 6.0))
    assert np.abs(offset_moments(frame)).max() > 3.0
    assert leaf._offset_fires(offset_moments(frame), frame) is fires


class _Stepper:
    """The gripper as the yield check sees it: a stepper position and the width-to-steps map."""

    def __init__(self) -> None:
        self.steps = 5000

    def position_steps(self) -> int:
        return self.steps

    def steps_for_width(self, diameter_m: float) -> int:      # 9000 steps over 28 mm of pad travel
        return round((0.034 - diameter_m / 2.0) / 0.028 * 9000)


class _Drivers:
    """The run context's ``driver(name)`` for the leaf alone: the stepper, and no sensor (never read here)."""

    def __init__(self) -> None:
        self.stepper = _Stepper()

    def driver(self, name: str):
        return self.stepper if name == "gripper" else None


def _pushing(closure: float, steps_per_frame: int = 40, frames: int = 30):
    """Frames of a fruit pushed aside by fingers 2 and 3 with 0.2 N while the pads close."""
    leaf = EvaluateCriteria("criteria", params=EvaluateCriteriaParams(yield_closure_m=closure))
    drivers = _Drivers()
    leaf.bind(drivers)
    leaf.initialise()
    frame = _frame(fingers=(0.0, 0.4, 0.4))
    for _ in range(frames):
        leaf._totals = finger_totals(frame)
        fired = leaf._fired(offset_moments(frame), np.zeros(3), 0.2, frame)
        if fired:
            return fired, leaf._uneven_move(frame), drivers.stepper.steps
        drivers.stepper.steps += steps_per_frame
    return None, None, drivers.stepper.steps


def test_a_push_without_force_fires_uneven_after_the_yield_closure_and_moves_as_far_towards_the_pushers():
    fired, move, steps = _pushing(0.002)
    assert fired == "uneven"
    pushed_m = (steps - 5000) / (9000 / 0.028)
    assert pushed_m >= 0.002 and np.linalg.norm(move) == pytest.approx(pushed_m, rel=1e-3)
    towards = finger_directions()[1] + finger_directions()[2]           # fingers 2 and 3 pushed
    assert move[2] == 0.0 and np.dot(move[:2], towards[:2]) > 0


def test_without_the_yield_check_the_same_push_fires_nothing():
    assert _pushing(0.0)[0] is None
