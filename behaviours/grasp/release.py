"""``release``: open the grip to F_ref = 0 so a misplaced fruit is free before the tool repositions.

Reference: seeds/000_55cf54c4477cfe0b.txt, section 3.3 ("the reference force to the controller
switches to zero in order to release the misplaced strawberry") and Algorithm 1's REPOSITIONGRIPPER.

Reading: F_ref = 0 is reached by opening, not by regulating to zero force (the fuzzy loop's
closing speed is quasi-static: tens of steps per frame; an absolute move runs at the stepper
driver's travel acceleration). The opening target is a pre-close width, ``2 (r + clearance_m)`` for
the target's estimated radius r, so the regrasp starts near contact; fully open without a target.
The grip is released once the motor is there and F_eq (eq. 4) is below ``contact_n``. The leaf
only ever opens: a target wider than the present position is never a closing move.

With the ``reposition`` port bound, the opening also covers the move the tool is about to make in
its x-y plane: each pad opens by the move's lateral length more, so no pad reaches the fruit while
the tool moves. Without it, an uneven move of 6 mm towards finger 1 (up) brought fingers 2 and 3
under a hanging fruit 4 mm away: they lifted it, its peduncle folded and the fruit swung 8 mm along
the approach axis, then rested on the two pads, which dragged it along on every later offset move
(the tool moved 10 mm forward, the fruit 6 mm with it), so eq. 1 fired again and again (sim, seed 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from py_trees.common import Status

from harvest_bt.behaviours.grasp.tactile import FrameReader
from harvest_bt.behaviours.regulate.pps_forces import equivalent_force
from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class ReleaseParams:
    clearance_m: float = 0.004
    """Gap left between each pad and a centred fruit of the target's radius (m)."""
    contact_n: float = 0.2
    """F_eq below which the fingers no longer hold the fruit (N): PPS noise is about 0.05 N."""

    def __post_init__(self) -> None:
        if self.clearance_m < 0 or self.contact_n <= 0:
            raise ValueError("clearance_m must not be negative and contact_n must be positive")


@register_leaf("release")
class Release(Leaf):
    """Opens to a pre-close width (or fully) until the fingers no longer touch the fruit.

    Ports:
        target (in, optional): the fruit being grasped, a dict with ``radius`` (m) from the detector;
            without it the gripper opens fully.
        reposition (in, optional): the tool move that follows (tool frame, m); its x-y length widens
            the opening.

    Events: ``release`` {to_steps, F_eq} when the grip is open.

    Returns:
        RUNNING while the fingers open.
        SUCCESS once the motor reached the opening and F_eq < ``contact_n``.
        FAILURE if the fingers still feel the fruit when fully open (stuck or wedged fruit).
        A halt stops the motor where it is.
    """

    Params = ReleaseParams
    ports = (Port("target", "in", dict, "the fruit: a dict with 'radius' (m)", required=False),
             Port("reposition", "in", list, "the move that follows [x, y, z], tool frame, m", required=False))
    requires = ("gripper", "tactile")

    def bind(self, ctx: Any) -> None:
        self.gripper = ctx.driver("gripper")
        self.frames = FrameReader(ctx.driver("tactile"))
        self._active = False

    def initialise(self) -> None:
        self.frames.reset()
        self._active = True
        self.f_eq: float | None = None
        self.goal = min(self.gripper.position_steps(), self._opening())
        self.gripper.move_to_steps(self.goal)

    def update(self) -> Status:
        frame = self.frames.fresh()
        if frame is not None:
            self.f_eq = equivalent_force(frame.data)
        if self.gripper.is_moving() or self.f_eq is None:
            return Status.RUNNING
        if self.f_eq < self.params.contact_n:
            self.emit("release", to_steps=self.goal, F_eq=round(self.f_eq, 4))
            return Status.SUCCESS
        if self.goal > 0:
            self.goal = 0                      # still touching at the pre-close width: open fully
            self.gripper.open_fully()
            return Status.RUNNING
        return self.failed(f"the fingers still feel {self.f_eq:.2f} N when fully open")

    def terminate(self, new_status: Status) -> None:
        if self._active and new_status == Status.INVALID:
            self.gripper.stop()
        self._active = False

    def _opening(self) -> int:
        target = self.read("target", None) or {}
        radius = target.get("radius") if isinstance(target, dict) else None
        if radius is None:
            return 0
        move = self.read("reposition", None)
        lateral = 0.0
        if isinstance(move, (list, tuple)) and len(move) == 3:
            lateral = math.hypot(float(move[0]), float(move[1]))
        return self.gripper.steps_for_width(2.0 * (float(radius) + self.params.clearance_m + lateral))
