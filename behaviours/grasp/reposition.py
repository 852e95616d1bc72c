"""``reposition``: move the tool by the Section 3.3 reposition vector (Algorithm 1's REPOSITIONGRIPPER).

Reference: seeds/000_55cf54c4477cfe0b.txt, section 3.3 ("the manipulator of the gripper must be
commanded accordingly to reposition the end-effector in the right direction"), Fig. 9(d)-(e).

The vector comes from ``evaluate_criteria`` in the tool frame (offset: along tool z; uneven: in the
tool x-y plane); the arm moves the TCP along it in a straight line, orientation kept
(``Arm.move_linear(..., frame="tool")``). Run it after ``release``: the fingers must be off the
fruit, or the move drags the fruit along.
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from harvest_bt.behaviours.motion.arm_motion import ArmMotion
from harvest_bt.leaf import Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class RepositionParams:
    speed_m_s: float = 0.02
    """TCP speed of the move (m/s): slow, next to a hanging fruit."""
    max_distance_m: float = 0.03
    """Longest move accepted (m); a longer vector is a fault of the criteria, not a reposition."""

    def __post_init__(self) -> None:
        if self.speed_m_s <= 0 or self.max_distance_m <= 0:
            raise ValueError("speed_m_s and max_distance_m must be positive")


@register_leaf("reposition")
class Reposition(ArmMotion):
    """Moves the TCP by the reposition vector, in the tool frame.

    Ports:
        reposition (in): [x, y, z] in the tool frame (m), from ``evaluate_criteria``.

    Events: ``reposition`` {vector} when the move starts (and the ``motion`` events of every arm
    motion). Counts the mission metric ``repositions``.

    Returns:
        RUNNING while the arm moves.
        SUCCESS when the move completed (at once for a zero vector).
        FAILURE with the arm's reason if the move failed or was stopped, or if the vector is
            missing, malformed or longer than ``max_distance_m``.
        A halt stops the arm.
    """

    Params = RepositionParams
    ports = (Port("reposition", "in", list, "reposition move [x, y, z], tool frame, m"),)
    vector_port = "reposition"
    """The port holding the move; also the name of the event the move is traced as."""
    metric: str | None = "repositions"
    """The mission metric the move counts in (None: none)."""

    def start_motion(self) -> int | None:
        vector = self.read(self.vector_port, None)
        try:
            move = np.asarray(vector, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise ValueError(f"no usable {self.vector_port} vector: {vector!r}") from None
        distance = float(np.linalg.norm(move))
        if distance > self.params.max_distance_m:
            raise ValueError(f"{self.vector_port} of {distance * 1000:.1f} mm exceeds "
                             f"{self.params.max_distance_m * 1000:.0f} mm")
        if distance <= 1e-6:
            return None
        self.emit(self.vector_port, vector=[round(float(v), 5) for v in move])
        if self.ctx is not None and self.metric is not None:
            self.ctx.count(self.metric)
        return self.arm.move_linear(move / distance, distance, self.params.speed_m_s, frame="tool")
