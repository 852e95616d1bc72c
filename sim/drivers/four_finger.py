"""Sim driver ``sim.four_finger_finray``: the apple gripper (FourFingerGripper) on pybullet.

Builds a :class:`~harvest_bt.sim.grippers.four_finger.FourFingerGripperModel` in the world, welded to
``mount`` (the arm's tool flange) or fixed in the world, and exposes it through the capability
interface. The taxels on its fingers are a separate driver (``harvest_bt.sim.drivers.taxels``).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from harvest_bt.robots.interfaces.four_finger import FourFingerGripper
from harvest_bt.sim.drivers.mounting import attach, model_fields, mounting_arm
from harvest_bt.sim.grippers.four_finger import FINGER_ANGLES_DEG, FourFingerGripperModel, FourFingerParams
from harvest_bt.sim.world import SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


class SimFourFingerGripper(FourFingerGripper):
    """The pybullet four-finger gripper behind the ``FourFingerGripper`` interface.

    Args:
        world: the episode.
        mount: ``(body, link)`` of the tool flange, or None to fix the gripper in the world.
        offset: gripper frame in the mount link's frame (or its world pose when ``mount`` is None).
        **params: any :class:`FourFingerParams` field (e.g. ``finray_stiffness_n_m``); unknown keys raise.
    """

    def __init__(self, world: SimWorld, mount: tuple[int, int] | None = None,
                 offset: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), **params: Any) -> None:
        model_params = dataclass_from_mapping(FourFingerParams, params, "four-finger gripper parameter")
        self.model = FourFingerGripperModel(world, model_params, mount=mount, offset=offset)

    @property
    def finger_angles_deg(self) -> tuple[float, float, float, float]:
        return FINGER_ANGLES_DEG

    @property
    def servo_range_deg(self) -> tuple[float, float]:
        return tuple(self.model.params.servo_range_deg)

    @property
    def max_servo_speed_deg_s(self) -> float:
        return self.model.params.servo_speed_deg_s

    @property
    def body(self) -> int:
        """The gripper's pybullet body (for collision worlds and ``plant.watch``)."""
        return self.model.body

    @property
    def tcp_local(self) -> tuple[float, float, float]:
        """The grasp centre (the pads' middle on the approach axis) in the gripper frame."""
        return (0.0, 0.0, self.model.params.tcp_z)

    @property
    def newtons_per_degree(self) -> float:
        """Finger force added per servo degree past contact (the fin-ray's stiffness at the rack)."""
        return self.model.params.newtons_per_degree

    def set_servo_angles(self, angles_deg: Sequence[float | None]) -> None:
        self.model.servos.command(list(angles_deg))

    def open_fully(self) -> None:
        self.model.servos.command([self.model.params.servo_range_deg[0]] * 4)

    def stop(self) -> None:
        self.model.servos.hold(self.model.servo_angles_deg())

    def servo_angles_deg(self) -> np.ndarray:
        return self.model.servo_angles_deg()

    def target_angles_deg(self) -> np.ndarray:
        return self.model.servos.target.copy()

    def angle_for_closing_m(self, closing_m: float) -> float:
        return math.degrees(closing_m / self.model.params.pinion_radius_m)

    def angle_for_width(self, diameter_m: float) -> float:
        return self.model.angle_for_width(diameter_m)


@dataclass(frozen=True)
class FourFingerDriverParams(FourFingerParams):
    """Profile parameters of ``sim.four_finger_finray``: the gripper model's, plus the pressure limit.

    ``max_pressure_mpa`` is the crop's bruise limit on contact pressure (0.31 MPa, paper section 3.6);
    force-raising leaves read it and never press a finger past it.
    """

    max_pressure_mpa: float = 0.31

    def __post_init__(self) -> None:
        if self.max_pressure_mpa <= 0 or self.servo_speed_deg_s <= 0 or self.finray_stiffness_n_m <= 0:
            raise ValueError("max_pressure_mpa, servo_speed_deg_s and finray_stiffness_n_m must be positive")


class SimFourFingerDriver(SimFourFingerGripper):
    """The ``sim.four_finger_finray`` profile driver: the gripper welded to the arm's flange.

    Built as ``SimFourFingerDriver(params, robot)`` after the arm. It is mounted on the flange with its
    approach axis along the tool's z, the arm ignores its contacts, and the crop watches it (the branch
    yields as the gripper arrives, the interfering leaf is laid under its finger, its skin's pressure is
    checked against the bruise limit). The arm's ``tool_offset_m`` must put the TCP on the grasp centre.
    """

    capability = "gripper"
    Params = FourFingerDriverParams

    def __init__(self, params: FourFingerDriverParams, robot: Any) -> None:
        arm = mounting_arm(robot, "sim.four_finger_finray")
        super().__init__(robot.backend.scene.world, mount=(arm.body, arm.model.flange_link),
                         **model_fields(params, FourFingerParams))
        self.max_pressure_mpa = params.max_pressure_mpa
        attach(robot, arm, self.body, self.tcp_local, self._watch_extras(robot.backend.scene.crop))

    def _watch_extras(self, crop: Any) -> dict[str, Any]:
        """The finger links and skin model, for crops whose ``watch`` takes them (the apple branch)."""
        if not hasattr(crop, "watch"):
            return {}
        accepted = inspect.signature(crop.watch).parameters
        extras = {"fingers": self.model.finger_links, "skin": self.model.params.skin}
        return {k: v for k, v in extras.items() if k in accepted}

    def safe_stop(self) -> None:
        """Runtime hook: release the fruit (open every finger)."""
        self.open_fully()
