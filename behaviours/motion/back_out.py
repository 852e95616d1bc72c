"""``back_out``: go back the way the arm came, for instance after a protective stop on a collision."""

from __future__ import annotations

from dataclasses import dataclass

from harvest_bt.behaviours.motion.arm_motion import ArmMotion
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class BackOutParams:
    seconds: float = 0.5
    """How much of the arm's last motion to undo (seconds of that motion, not of the way back)."""

    def __post_init__(self) -> None:
        if self.seconds <= 0:
            raise ValueError("seconds must be positive")


@register_leaf("back_out")
class BackOut(ArmMotion):
    """Reverses the arm along the joint path of its last ``seconds`` of motion (``Arm.retreat``).

    A motion stopped by a collision leaves an arm link pressing on what it hit, and every planned
    move then fails with "start in collision". The path the arm came along was free until the
    contact, so going back along it needs no plan; what the arm is touching when it starts does not
    stop it until it has left it.

    Returns:
        RUNNING while moving back; SUCCESS once back; FAILURE if the arm has not moved, or hits
        something new on the way back.
    """

    Params = BackOutParams

    def start_motion(self) -> int:
        return self.arm.retreat(self.params.seconds)
