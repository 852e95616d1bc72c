"""``deposit``: carry the held fruit to the crate, let it go, and check that it landed in the crate."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.common.poses import facing
from harvest_bt.behaviours.detect.colour import PRESETS, ColourDetector
from harvest_bt.behaviours.motion.arm_motion import DONE, MOVING, motion_outcome
from harvest_bt.behaviours.motion.planned_move import PlannedMove
from harvest_bt.behaviours.plan.planning import PlanningParams
from harvest_bt.leaf import Port
from harvest_bt.registry import register_leaf
from harvest_bt.robots.interfaces.gripper import ThreeFingerGripper


@dataclass(frozen=True)
class DepositParams(PlanningParams):
    crop: Literal["strawberry", "apple", "sweet_pepper"] = "strawberry"
    """Whose colour the confirmation looks for in the crate."""
    drop_height_m: float = 0.0
    """Height of the tool centre point above the crate's rim when letting go: low, since a 25 g
    strawberry falling 0.2 m onto the crate's floor lands with over 10 N."""
    look_height_m: float = 0.15
    """How far the tool rises after letting go, so the camera sees the whole crate."""
    rise_speed_m_s: float = 0.5
    """Tool speed of that rise (the fruit is already out of the gripper)."""
    settle_s: float = 0.5
    """Time for the fruit to fall and come to rest before looking, counted from the pads clearing it
    (the 8 cm fall from the rim to the floor of the crate takes 0.13 s; the rest is for rolling)."""
    clear_m: float = 0.002
    """A stepper gripper's pads are clear of the fruit once each is this far outside its estimated
    radius (the detector's is good to about a millimetre): the rise starts then, while the fingers go
    on opening. Other grippers rise once fully open."""
    camera: Literal["hand", "far"] = "hand"
    """The camera that looks into the crate (the hand camera looks down from above it)."""
    release_margin_m: float = 0.012
    """A stepper gripper opens to the fruit's diameter plus this to let go (not fully: that is slow)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.crop not in PRESETS:
            raise ValueError(f"no colour thresholds for '{self.crop}' yet (have: {', '.join(PRESETS)})")
        if self.drop_height_m < 0 or self.look_height_m < 0 or self.settle_s <= 0 or self.rise_speed_m_s <= 0 \
                or self.clear_m < 0:
            raise ValueError("drop_height_m, look_height_m and clear_m must not be negative, settle_s and "
                             "rise_speed_m_s must be positive")


@register_leaf("deposit")
class Deposit(PlannedMove):
    """Plans and moves over the crate (tool pointing down, low over the rim), opens the gripper (a
    stepper gripper just wider than the fruit), rises once the pads are clear of it, and when the
    fruit has had time to settle looks into the crate with the camera: the fruit counts as deposited
    only if a ripe fruit of the crop is seen inside the crate's footprint, below its rim.

    The crate's place comes from the ``workcell`` capability (a surveyed fixture, not perception).
    The held fruit and whatever is within 3 cm of the tool are left out of the planning world.

    Returns:
        RUNNING while planning, moving, opening and settling.
        SUCCESS when the fruit is seen in the crate (the world's own ``deposit`` event, from ground
        truth, appears in the trace beside the leaf's ``deposit_check``).
        FAILURE when the crate is unreachable, the path cannot be planned or followed, or no fruit
        is seen in the crate after letting go.
    """

    Params = DepositParams
    ports = (Port("target", "in", dict, "the fruit held (its radius sets how far to open)", required=False),)

    @classmethod
    def capabilities(cls, params: DepositParams) -> tuple[str, ...]:
        return ("arm", "gripper", "workcell", f"{params.camera}_camera")

    def bind(self, ctx: Any) -> None:
        super().bind(ctx)
        self.gripper = ctx.driver("gripper")
        self.crate = ctx.driver("workcell").crate()
        self.camera = ctx.driver(f"{self.params.camera}_camera")
        self.detector = ColourDetector(PRESETS[self.params.crop])

    def initialise(self) -> None:
        self._phase = "carry"
        self._failure: str | None = None
        drop = self.crate.drop_point + np.array([0.0, 0.0, self.params.drop_height_m])
        goals = self.arm.ik(facing(drop, (0.0, 0.0, -1.0), up=(1.0, 0.0, 0.0)))
        if not goals:
            self._failure = "the drop pose over the crate is unreachable (IK unreachable)"
            return
        held = self.arm.collision_world().bodies_near(self.arm.tool_pose()[:3, 3], 0.03)
        self.begin_move(goals, self.params, "deposit", ignore=tuple(held))

    def update(self) -> Status:
        if self._failure is not None:
            return self.failed(self._failure)
        if self._phase == "carry":
            status = self.tick_move()
            if status is not Status.SUCCESS:
                return status
            self._let_go()
            self._phase = "open"
            return Status.RUNNING
        if self._phase == "open":
            if self._pads_clear():
                self._phase, self._opened = "rise", self.now
                self._rise = self.arm.move_linear((0.0, 0.0, 1.0), self.params.look_height_m,
                                                   self.params.rise_speed_m_s) \
                    if self.params.look_height_m > 0 else None
            return Status.RUNNING
        if self._rise is not None:
            outcome = motion_outcome(self.arm, self._rise)
            if outcome == MOVING:
                return Status.RUNNING
            if outcome != DONE:
                return self.failed(f"could not rise over the crate to look: {outcome}")
        if self.now - self._opened < self.params.settle_s - 1e-9:
            return Status.RUNNING
        return self._confirm()

    def _let_go(self) -> None:
        radius = (self.read("target") or {}).get("radius")
        self._clear_at = None
        if isinstance(self.gripper, ThreeFingerGripper) and radius:
            self.gripper.move_to_steps(self.gripper.steps_for_width(2 * radius + self.params.release_margin_m))
            self._clear_at = self.gripper.steps_for_width(2 * (radius + self.params.clear_m))
        else:
            self.gripper.open_fully()

    def _pads_clear(self) -> bool:
        """Open enough to rise: a stepper's pads past ``clear_m`` outside the fruit, others fully open."""
        if self._clear_at is not None and self.gripper.position_steps() <= self._clear_at:
            return True
        return not self.gripper.is_moving()

    def _confirm(self) -> Status:
        seen = [d for d in self.detector.detect(self.camera.capture())
                if d.label == "ripe" and self.crate.contains(np.asarray(d.position))]
        self.emit("deposit_check", seen=len(seen), positions=[d.as_target()["position"] for d in seen])
        if not seen:
            return self.failed("no fruit seen in the crate after letting go")
        return Status.SUCCESS
