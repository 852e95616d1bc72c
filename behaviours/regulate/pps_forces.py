"""Force summaries of a strawberry PPS frame (paper seeds/000_55cf54c4477cfe0b.txt, eqs. 1, 2 and 4).

A frame is an array of shape (3, 6, 4): finger k = 1..3 (index 0..2), row i = 1..6 along the finger
(index 0..5; row 1 is at the fingertip, row 6 at the palm, see ``harvest_bt.sim.tactile.pps``),
column j = 1..4 across the finger; values in newtons.

Readings chosen (ALGORITHMS.md section 1):

* eq. 4, ``F_eq = (a1 SF^1 + a2 SF^2 + a3 SF^3) / (a1 + a2 + a3)``, ``a1 = 1``, ``a2 = a3 = cos 45 deg``;
  finger 1 is the one at 0 deg around the tool axis, fingers 2 and 3 at 135 and 225 deg.
* eq. 1 is read as a signed moment about the virtual axis l between rows 3 and 4: rows 1-3
  (fingertip side) count negative with lever ``4 - i``, rows 4-6 (palm side) positive with lever
  ``i - 3``. As printed both halves are positive, which would fire on every well-centred 6 N grasp;
  the paper's own reposition rule follows the sign of ``T^k``. A criterion fires on ``|T^k| > 3``.
* eq. 2, ``dF^k = |SF^k - SF^(k+1)|`` with k cyclic (finger 3 is compared with finger 1).
"""

from __future__ import annotations

import math

import numpy as np

EQ4_WEIGHTS: tuple[float, float, float] = (1.0, math.cos(math.radians(45.0)), math.cos(math.radians(45.0)))
"""a1, a2, a3 of eq. 4."""

ROW_LEVERS: np.ndarray = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])
"""Signed lever of rows 1..6 about axis l in eq. 1 (row units; negative towards the fingertip)."""


def finger_totals(frame: np.ndarray) -> np.ndarray:
    """SF^k: the total force on each finger, shape (3,)."""
    return np.asarray(frame, dtype=float).reshape(3, -1).sum(axis=1)


def equivalent_force(frame: np.ndarray, weights: tuple[float, float, float] = EQ4_WEIGHTS) -> float:
    """F_eq of eq. 4: the weighted mean of the finger totals, in newtons."""
    a = np.asarray(weights, dtype=float)
    return float(a @ finger_totals(frame) / a.sum())


def offset_moments(frame: np.ndarray) -> np.ndarray:
    """Signed T^k of eq. 1 per finger (N x row units); positive means the load sits towards the palm."""
    rows = np.asarray(frame, dtype=float).sum(axis=2)
    return rows @ ROW_LEVERS


def uneven_differences(frame: np.ndarray) -> np.ndarray:
    """dF^k of eq. 2 per finger: |SF^k - SF^(k+1)|, k cyclic, in newtons."""
    sf = finger_totals(frame)
    return np.abs(sf - np.roll(sf, -1))
