"""``approach``: move the tool forward along its approach axis in a straight line."""

from __future__ import annotations

from dataclasses import dataclass

from harvest_bt.behaviours.motion.arm_motion import ArmMotion
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class LineParams:
    distance_m: float
    """How far to move the tool centre point."""
    speed_m_s: float = 0.05
    """Tool speed along the line (slower if a joint would pass its velocity limit)."""

    def __post_init__(self) -> None:
        if self.distance_m <= 0 or self.speed_m_s <= 0:
            raise ValueError("distance_m and speed_m_s must be positive")


@register_leaf("approach")
class Approach(ArmMotion):
    """Moves the tool ``distance_m`` forward along its z axis (the approach direction), keeping
    its orientation: from the pre-grasp pose onto the fruit.

    Returns:
        RUNNING while moving; SUCCESS at the end of the line; FAILURE if the arm cannot follow
        (unreachable, singular, joint limit, a collision of the arm).
    """

    Params = LineParams

    def start_motion(self) -> int:
        return self.arm.move_linear((0.0, 0.0, 1.0), self.params.distance_m, self.params.speed_m_s, frame="tool")
