"""``retract``: back the tool out along a straight line."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from harvest_bt.behaviours.motion.arm_motion import ArmMotion
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class RetractParams:
    distance_m: float
    """How far to move the tool centre point."""
    speed_m_s: float = 0.05
    """Tool speed along the line."""
    direction: Literal["back", "up"] = "back"
    """``back``: along the tool's -z (out the way it came); ``up``: straight up in the world."""

    def __post_init__(self) -> None:
        if self.distance_m <= 0 or self.speed_m_s <= 0:
            raise ValueError("distance_m and speed_m_s must be positive")


@register_leaf("retract")
class Retract(ArmMotion):
    """Moves the tool ``distance_m`` back along its approach axis (or up), orientation kept.

    Returns:
        RUNNING while moving; SUCCESS at the end of the line; FAILURE if the arm cannot follow.
    """

    Params = RetractParams

    def start_motion(self) -> int:
        if self.params.direction == "up":
            return self.arm.move_linear((0.0, 0.0, 1.0), self.params.distance_m, self.params.speed_m_s)
        return self.arm.move_linear((0.0, 0.0, -1.0), self.params.distance_m, self.params.speed_m_s, frame="tool")
