"""``preshape``: a fast absolute pre-close to just outside the target's size, so force control starts near contact.

Reference: seeds/000_55cf54c4477cfe0b.txt, section 3.4 ("the motion of the fingers should be
quasistatic to avoid damage") and section 4 (the stepper driver controls position, velocity and
acceleration). The fuzzy loop's relative moves are quasi-static (the driver's control
acceleration), far too slow to close the whole stroke; an absolute move at the travel acceleration
brings the pads to ``gap_m`` from a centred fruit of the detector's estimated radius.

Safety without ground truth: the detector's radius can be wrong, so the PPS is watched during the
move and the motor stops as soon as any finger's total force SF^k reaches ``contact_n``, or holds
``push_n`` for ``push_frames`` frames (a fruit pushed aside); the leaf never closes past first
contact at travel speed. (Not F_eq: a fruit hanging off-centre between
fingers 2 and 3 loads only them, and F_eq's weights 0.707 / 2.41 let them push it 10 mm along the
fingers before F_eq reached the threshold, in the sim.)

Contact counts only once the pads are within ``reach_m`` of the target's surface: a load while they
are further out is not the fruit. In the sim the gripper's start-up settling reads tens of newtons
for 0.2 s, and the mission's first pre-close (started at t = 0 beside the arm's move) stopped at
step 4 of 5,500 on it, leaving the whole stroke to the slow grasp-time pre-close.

Centring (the optional ``centring`` output, for the ``centre`` leaf): stopped on contact by some
fingers while the others still read nothing, the fruit is off the axis towards the touching ones,
by about how far outside the target's surface their pads were when they met it (the shortfall of the
stepper from the goal, in pad travel, divided by the touching fingers' reach in that direction).
The direction is Section 3.3's uneven rule on the first touch (``tactile.uneven_reposition``'s
share-weighted direction), capped at ``max_centring_m``. In the mission the hand sits 1-3 mm below
the fruit's centre (the detector places it and sizes it about a millimetre low), so finger 1 lands
on the fruit's top and carries its weight while fingers 2 and 3 are still short of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.grasp.tactile import FrameReader, finger_directions, pad_steps_per_m, uneven_reposition
from harvest_bt.behaviours.regulate.pps_forces import EQ4_WEIGHTS, finger_totals
from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class PreshapeParams:
    gap_m: float = 0.001
    """Gap left between each pad and a centred fruit of the target's radius (m)."""
    contact_n: float = 0.3
    """Total force on any one finger at which the pre-close stops early: it touches the fruit (N)."""
    reach_m: float = 0.01
    """Contact counts only once the pads are within this of the target's surface (radially, m): a
    load while they are further out cannot be the fruit the pre-close is aimed at (0: always)."""

    push_n: float = 0.12
    """A lighter load that lasts is contact too: any finger at this total on ``push_frames`` frames in a
    row (N). A hanging fruit met on one side is pushed along by that side with about its own weight
    (0.15-0.25 N in the sim, for 5 mm) and never loads one finger to ``contact_n`` before the pads
    reach their width; the PPS noise is 0.05 N per finger."""
    push_frames: int = 3
    """Consecutive frames of ``push_n`` that stop the pre-close (0: contact_n only)."""
    max_centring_m: float = 0.004
    """Longest centring move written to ``centring`` (m); the fingers are 8 mm out before the pre-close."""

    def __post_init__(self) -> None:
        if self.gap_m < 0 or self.contact_n <= 0 or self.reach_m < 0 or self.push_n <= 0 or self.push_frames < 0:
            raise ValueError("gap_m, reach_m and push_frames must not be negative, contact_n and push_n must be "
                             "positive")


@register_leaf("preshape")
class Preshape(Leaf):
    """Pre-closes the fingers at travel speed to ``gap_m`` outside the target's diameter.

    Ports:
        target (in): the fruit, a dict with ``radius`` (m) estimated by the detector.
        centring (out, optional): [x, y, 0] in the tool frame (m): the move that centres a fruit met
            on one side; zero when all three fingers touched or none did.

    Events: ``preshape`` {to_steps, stopped_at, contact} when done.

    Returns:
        RUNNING while the fingers move.
        SUCCESS when the pads are at the width, or stopped early on contact (a finger's SF^k >= contact_n,
            or >= push_n on push_frames frames in a row).
        FAILURE if the target has no usable radius.
        A halt stops the motor where it is.
    """

    Params = PreshapeParams
    ports = (Port("target", "in", dict, "the fruit: a dict with 'radius' (m)"),
             Port("centring", "out", list, "tool move [x, y, 0] (m) that centres the fruit touched on one side",
                  required=False))
    requires = ("gripper", "tactile")

    def bind(self, ctx: Any) -> None:
        self.gripper = ctx.driver("gripper")
        self.frames = FrameReader(ctx.driver("tactile"))
        self._active = False

    def initialise(self) -> None:
        self.frames.reset()
        self._active = True
        target = self.read("target", None) or {}
        radius = target.get("radius") if isinstance(target, dict) else None
        self.goal = None if radius is None or radius <= 0 else \
            self.gripper.steps_for_width(2.0 * (float(radius) + self.params.gap_m))
        self.armed_at = None
        self._push: list[np.ndarray] = []
        if self.goal is not None:
            self.gripper.move_to_steps(self.goal)
            if self.params.reach_m > 0:
                self.armed_at = self.gripper.steps_for_width(2.0 * (float(radius) + self.params.reach_m))

    def update(self) -> Status:
        if self.goal is None:
            return self.failed("the target has no radius to pre-close to")
        frame = self.frames.fresh()
        armed = self.armed_at is None or self.gripper.position_steps() >= self.armed_at
        touch = self._touch(finger_totals(frame.data)) if armed and frame is not None else None
        if touch is not None:
            self.gripper.stop()
            self.write("centring", self._centring(touch))
        elif not self.gripper.is_moving():
            self.write("centring", [0.0, 0.0, 0.0])
        if touch is not None or not self.gripper.is_moving():
            self.emit("preshape", to_steps=self.goal, stopped_at=self.gripper.position_steps(),
                      contact=touch is not None)
            return Status.SUCCESS
        return Status.RUNNING

    def _touch(self, totals: np.ndarray) -> np.ndarray | None:
        """The finger loads that stop the pre-close (one frame of contact_n, or the mean over a push), or None."""
        if float(totals.max()) >= self.params.contact_n:
            return totals
        if self.params.push_frames == 0 or float(totals.max()) < self.params.push_n:
            self._push = []
            return None
        self._push.append(totals)
        return np.mean(self._push, axis=0) if len(self._push) >= self.params.push_frames else None

    def _centring(self, totals: np.ndarray) -> list[float]:
        """The tool move that centres a fruit met by some fingers only: towards them, by how far
        outside the target's surface the pads were when they touched."""
        shares = totals / np.asarray(EQ4_WEIGHTS)
        if shares.min() >= 0.5 * shares.max():
            return [0.0, 0.0, 0.0]                 # all three touch: centred
        outside = max(0.0, (self.goal - self.gripper.position_steps()) / pad_steps_per_m(self.gripper))
        unit = np.asarray(uneven_reposition(totals[:, None, None], 1.0))    # Section 3.3's direction
        directions = finger_directions()
        touching = shares >= 0.5 * shares.max()
        reach = float(max(directions[touching] @ unit))
        move = min(self.params.max_centring_m, outside / max(reach, 0.5))
        return [float(v) for v in move * unit]

    def terminate(self, new_status: Status) -> None:
        if self._active and new_status == Status.INVALID:
            self.gripper.stop()
        self._active = False
