"""Sim driver ``sim.swing_cutter``: the swing cutter on its slide (Cutter) beside the sim parallel gripper.

Wraps :class:`~harvest_bt.sim.grippers.swing_cutter.SwingCutterModel`; every physics step of a stroke
hands the swept sector to the crop's ``cut`` (see that module and ``harvest_bt.sim.crops.sweet_pepper``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import pybullet as p

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.robots.interfaces.cutter import Cutter, CutterState
from harvest_bt.sim.drivers.mounting import ignore_arm_collisions, model_fields
from harvest_bt.sim.drivers.parallel_jaw import SimParallelJaw
from harvest_bt.sim.grippers.swing_cutter import SwingCutterModel, SwingCutterParams
from harvest_bt.sim.world import SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


class SimSwingCutter(Cutter):
    """The pybullet swing cutter behind the ``Cutter`` interface.

    Args:
        world: the episode.
        gripper: the parallel gripper it sits beside: its grasp centre is the slide's extended depth
            and the two bodies do not collide with each other; None for a cutter on its own.
        mount, offset: as for the gripper (the same gripper frame).
        crop: anything with ``cut(sweep)`` (the pepper plant), or None.
        **params: any :class:`SwingCutterParams` field; unknown keys raise.
    """

    def __init__(self, world: SimWorld, gripper: SimParallelJaw | None = None, mount: tuple[int, int] | None = None,
                 offset: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), crop: Any = None, **params: Any) -> None:
        prm = dataclass_from_mapping(SwingCutterParams, params, "swing-cutter parameter")
        if gripper is not None and "extended_pivot_z_m" not in params:
            prm = replace(prm, extended_pivot_z_m=gripper.tcp_local[2])
        self.model = SwingCutterModel(world, prm, mount=mount, offset=offset)
        if gripper is not None:
            for own in range(-1, p.getNumJoints(self.model.body, physicsClientId=world.client)):
                for other in range(-1, p.getNumJoints(gripper.body, physicsClientId=world.client)):
                    p.setCollisionFilterPair(self.model.body, gripper.body, own, other, 0, physicsClientId=world.client)
        if crop is not None and hasattr(crop, "cut"):
            self.model.listeners.append(crop.cut)
        self._cut_from: int | None = None

    @property
    def body(self) -> int:
        return self.model.body

    @property
    def travel_m(self) -> float:
        return self.model.params.travel_m

    def extend(self) -> None:
        self.model.extend()

    def retract(self) -> None:
        self.model.retract()

    def cut(self) -> None:
        self._cut_from = self.model.stepper.position
        self.model.cut()

    def stop(self) -> None:
        self.model.stop()

    def slide_position_m(self) -> float:
        return self.model.slide_m()

    def relay_on(self) -> bool:
        return self.model.relay

    @property
    def strokes(self) -> int:
        return self.model.strokes

    def state(self) -> CutterState:
        model = self.model
        if model.relay:
            return CutterState.CUTTING
        stepper = model.stepper
        if model.slide_moving:
            return CutterState.EXTENDING if stepper.target > stepper.position else CutterState.RETRACTING
        if model.strokes and model.last_stroke_slide == stepper.position == self._cut_from:
            return CutterState.DONE
        if stepper.position == 0:
            return CutterState.RETRACTED
        if stepper.position == model.params.travel_steps:
            return CutterState.EXTENDED
        return CutterState.STOPPED


@dataclass(frozen=True)
class SwingCutterDriverParams(SwingCutterParams):
    """Profile parameters of ``sim.swing_cutter``: the cutter model's (``extended_pivot_z_m`` is set to
    the gripper's grasp centre unless the profile gives it)."""

    extended_pivot_z_m: float | None = None


class SimSwingCutterDriver(SimSwingCutter):
    """The ``sim.swing_cutter`` profile driver: the cutter on the arm's flange beside the gripper."""

    capability = "cutter"
    Params = SwingCutterDriverParams

    def __init__(self, params: SwingCutterDriverParams, robot: Any) -> None:
        arm, gripper = robot.drivers.get("arm"), robot.drivers.get("gripper")
        if arm is None or not isinstance(gripper, SimParallelJaw):
            raise ConfigError(Problem(Location(robot.profile.file), "the cutter 'sim.swing_cutter' sits beside a "
                                      "'sim.parallel_jaw' gripper on the arm: list 'arm' and 'gripper' before 'cutter'"))
        values = model_fields(params, SwingCutterParams)
        if values["extended_pivot_z_m"] is None:
            del values["extended_pivot_z_m"]
        scene = robot.backend.scene
        super().__init__(scene.world, gripper, mount=(arm.body, arm.model.flange_link), crop=scene.crop, **values)
        arm.allow_contact(self.body)
        ignore_arm_collisions(arm, self.body)

    def safe_stop(self) -> None:
        """Runtime hook: the knife ceases operation and the slide halts (paper III.A)."""
        self.stop()
