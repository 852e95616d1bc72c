"""Synthetic joint spaces for the planner tests: obstacles as plain predicates, so every test is fast.

Each world is a ``valid(q)`` function plus bounds and a query whose straight line collides. The
helpers check motions densely, independently of OMPL, so a test can verify a returned path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

Validity = Callable[[Sequence[float]], bool]

# --- 2-D: a wall at x = 0 with a gap near the top --------------------------------------------------
BOUNDS_2D = ([-1.0, -1.0], [1.0, 1.0])
START_2D = [-0.6, 0.0]
GOAL_2D = [0.6, 0.0]
GAP_2D = (0.5, 0.8)


def wall_2d(q: Sequence[float]) -> bool:
    """Valid unless inside the wall |x| < 0.1, which is open for GAP_2D[0] < y < GAP_2D[1]."""
    return not (abs(q[0]) < 0.1 and not GAP_2D[0] < q[1] < GAP_2D[1])


def caged_goal_2d(q: Sequence[float]) -> bool:
    """``wall_2d`` plus a closed square ring around GOAL_2D: the goal is valid but unreachable."""
    ring = max(abs(q[0] - GOAL_2D[0]), abs(q[1] - GOAL_2D[1]))
    return wall_2d(q) and not 0.15 < ring < 0.25


# --- 6-D: a slab at q0 = 0 with a window in the next ``k`` joints -----------------------------------
BOUNDS_6D = ([-3.0] * 6, [3.0] * 6)
START_6D = [-2.0, 0.0, 0.0, 0.0, 0.0, 0.0]
GOAL_6D = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0]


def slab_6d(k: int) -> Validity:
    """Valid unless -0.3 < q0 < 0.3 outside the window 0.5 < q1..qk < 1.5 (harder as k grows)."""

    def valid(q: Sequence[float]) -> bool:
        return not (-0.3 < q[0] < 0.3 and not all(0.5 < q[i] < 1.5 for i in range(1, k + 1)))

    return valid


def motion_valid(valid: Validity, a: Sequence[float], b: Sequence[float], step: float) -> bool:
    """True if the segment a-b is valid when checked every ``step`` (joint-space distance).

    With ``step`` equal to the planner's resolution these are the states OMPL's discrete motion
    validator checks (``ceil(d / step)`` equal parts), which is all a resolution-complete planner
    promises: a corner thinner than ``step`` can still be clipped between two checks.
    """
    n = max(1, math.ceil(math.dist(a, b) / step))
    return all(valid([x + (y - x) * i / n for x, y in zip(a, b)]) for i in range(n + 1))


def path_valid(valid: Validity, path: Sequence[Sequence[float]], step: float) -> bool:
    """Every segment of ``path`` passes ``motion_valid`` at ``step``."""
    return all(motion_valid(valid, a, b, step) for a, b in zip(path, path[1:]))
