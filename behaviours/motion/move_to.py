"""``move_to``: follow a planned joint trajectory from the blackboard."""

from __future__ import annotations

from harvest_bt.behaviours.motion.arm_motion import ArmMotion
from harvest_bt.leaf import Port
from harvest_bt.registry import register_leaf

@register_leaf("move_to")
class MoveTo(ArmMotion):
    """Follows the joint waypoints of ``trajectory`` (from ``plan_approach``), timed by the arm
    within its velocity limits.

    Ports:
        trajectory (in): joint waypoints (rad), the first at or near the arm's present position.

    Returns:
        RUNNING while the arm moves; SUCCESS when it arrived at the last waypoint.
        FAILURE when there is no trajectory or the arm could not follow it (collision, joint limit,
        did not settle); the reason is the arm's.
    """

    ports = (Port("trajectory", "in", list, "joint waypoints to follow"),)

    def start_motion(self) -> int:
        waypoints = self.read("trajectory")
        if not waypoints:
            raise ValueError("no trajectory to follow")
        return self.arm.follow_trajectory(waypoints)
