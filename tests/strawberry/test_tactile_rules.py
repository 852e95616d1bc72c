"""The Section 3.3 reposition rules on synthetic PPS frames (row 1 at the fingertip, finger 1 on +x)."""

import numpy as np
import pytest

from harvest_bt.behaviours.grasp.tactile import finger_directions, offset_reposition, uneven_reposition
from harvest_bt.behaviours.regulate.pps_forces import offset_moments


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
