"""``home``: plan a collision-free path back to the arm's home configuration and follow it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.motion.planned_move import PlannedMove
from harvest_bt.behaviours.plan.planning import PlanningParams
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class HomeParams(PlanningParams):
    tolerance_rad: float = 0.01
    """Already this close to home (every joint): nothing to do."""
    holding: bool = False
    """The gripper holds a fruit: leave what is within 3 cm of the tool out of the planning world
    (else nothing is left out: after a give-up the fruit just let go is an obstacle to sweep round)."""


@register_leaf("home")
class Home(PlannedMove):
    """Returns the arm to its home configuration (the one the episode started in), planning around
    the plant with OMPL like ``plan_approach`` does.

    Returns:
        SUCCESS at once when the arm is already home, else after planning and moving there.
        RUNNING while planning or moving.
        FAILURE with the planner's reason (start in collision, no path within the time limit) or the
        arm's (it could not follow).
    """

    Params = HomeParams

    def initialise(self) -> None:
        self._at_home = bool(np.max(np.abs(self.arm.joint_positions() - self.arm.home)) <= self.params.tolerance_rad)
        if not self._at_home:
            tool = self.arm.tool_pose()[:3, 3]
            held = self.arm.collision_world().bodies_near(tool, 0.03) if self.params.holding else ()
            self.begin_move([self.arm.home], self.params, "home", ignore=tuple(held))

    def update(self) -> Status:
        return Status.SUCCESS if self._at_home else self.tick_move()
