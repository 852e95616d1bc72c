"""``detect``: find ripe fruit with a camera and write an ordered list of targets.

Reference: the sweet-pepper paper's far/near detection (seeds/002, III.B: the far camera finds the
fruit and sets the picking order); the colour thresholds per crop follow the fruit colours the
strawberry and apple papers describe (ripe red against green leaves and pale unripe fruit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.common.poses import facing, horizontal_from
from harvest_bt.behaviours.detect.colour import PRESETS
from harvest_bt.behaviours.detect.detection import BACKENDS, Detection, load_backend
from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf

Crop = Literal["strawberry", "apple", "sweet_pepper"]


@dataclass(frozen=True)
class DetectParams:
    crop: Crop
    """Which crop's colour thresholds and fruit sizes to use."""
    camera: Literal["far", "hand"] = "far"
    """The fixed far camera or the eye-in-hand camera."""
    backend: str = "colour"
    """The detector backend (``colour``; a learned one can be registered in BACKENDS)."""
    picking_order: Literal["nearest", "lowest", "highest"] = "nearest"
    """Order of the targets: nearest the tool first, lowest first or highest first."""
    reachable_only: bool = True
    """Keep only fruit the arm can reach (inverse kinematics of the facing pose)."""
    skip_radius_m: float = 0.03
    """A detection this close to a skipped fruit is that fruit, and is left out: about a fruit's diameter,
    as a fruit given up on may still swing after the gripper let go (one was seen again 2.4 cm away)."""

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown detector backend '{self.backend}' (available: {', '.join(BACKENDS)})")
        if self.backend == "colour" and self.crop not in PRESETS:
            raise ValueError(f"the colour detector has no thresholds for '{self.crop}' yet "
                             f"(it has: {', '.join(PRESETS)})")


@register_leaf("detect")
class Detect(Leaf):
    """Renders the chosen camera, finds fruit, and writes the ripe ones as an ordered target list.

    Uses only what a real camera gives: colour, depth, intrinsics and the camera's pose; never the
    simulator's ground truth. A partly hidden fruit is still found and located (sphere fit on depth).

    Ports:
        targets (out): ripe fruit, ordered by ``picking_order``: dicts with ``position`` (world, m),
            ``radius``, ``label``, ``pixel``, ``area_px``.
        nothing_ripe (out, optional): True when the view holds no ripe fruit left to pick.
        skipped (in, optional): positions of fruit given up on; detections there are left out.

    Returns:
        SUCCESS: at least one ripe (and, with ``reachable_only``, reachable) fruit; ``targets`` set.
        FAILURE with ``nothing_ripe`` True: the image was read and holds no ripe fruit left to pick
            (the plant is picked: a mission ends cleanly on this).
        FAILURE with ``nothing_ripe`` False: the detection itself failed (an empty depth image, a
            camera that sees nothing); the feedback message says why.
    """

    Params = DetectParams
    ports = (
        Port("targets", "out", list, "ripe fruit to pick, in picking order"),
        Port("nothing_ripe", "out", bool, "True when no ripe fruit is left in view", required=False),
        Port("skipped", "in", list, "positions of fruit given up on", required=False),
    )

    @classmethod
    def capabilities(cls, params: DetectParams) -> tuple[str, ...]:
        return ("arm", f"{params.camera}_camera")

    def bind(self, ctx: Any) -> None:
        self.arm = ctx.driver("arm")
        self.camera = ctx.driver(f"{self.params.camera}_camera")
        backend = load_backend(self.params.backend)
        self.detector = backend(PRESETS[self.params.crop])

    def update(self) -> Status:
        frame = self.camera.capture()
        if not np.isfinite(frame.depth).any() or float(frame.depth.min()) >= 0.99 * float(frame.depth.max()):
            return self._failed("the camera sees no surface (empty depth image)")
        found = self.detector.detect(frame)
        ripe = [d for d in found if d.label == "ripe" and not self._skipped(d)]
        reachable = [d for d in ripe if self._reachable(d)] if self.params.reachable_only else ripe
        ordered = self._order(reachable)
        self.emit("detect", camera=self.params.camera, ripe=len(ripe), reachable=len(reachable),
                  unripe=sum(d.label == "unripe" for d in found),
                  targets=[d.as_target()["position"] for d in ordered])
        self.write("targets", [d.as_target() for d in ordered])
        self.write("nothing_ripe", not ordered)
        if not ordered:
            self.feedback_message = "nothing ripe in view"
            return Status.FAILURE
        return Status.SUCCESS

    def _failed(self, why: str) -> Status:
        self.feedback_message = f"detection failed: {why}"
        self.emit("detect", camera=self.params.camera, failed=why)
        self.write("nothing_ripe", False)
        return Status.FAILURE

    def _skipped(self, detection: Detection) -> bool:
        skipped = self.read("skipped", []) or []
        return any(np.linalg.norm(np.subtract(detection.position, s)) < self.params.skip_radius_m for s in skipped)

    def _reachable(self, detection: Detection) -> bool:
        base = self.arm.base[:3, 3]
        pose = facing(detection.position, horizontal_from(base, detection.position))
        return bool(self.arm.ik(pose))

    def _order(self, detections: list[Detection]) -> list[Detection]:
        if self.params.picking_order == "lowest":
            return sorted(detections, key=lambda d: d.position[2])
        if self.params.picking_order == "highest":
            return sorted(detections, key=lambda d: -d.position[2])
        tool = self.arm.tool_pose()[:3, 3]
        return sorted(detections, key=lambda d: float(np.linalg.norm(np.subtract(d.position, tool))))
