"""Sim driver ``sim.taxel_array``: the apple gripper's 384 taxels (TaxelSensor) on the sim gripper.

Wraps :class:`~harvest_bt.sim.tactile.taxels.TaxelModel`; frames are sampled by a world step hook every
``period_s`` with seeded noise from ``world.rng`` (see that module for the pressure model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.robots.interfaces.taxels import TaxelCalibration, TaxelFrame, TaxelSensor
from harvest_bt.sim.drivers.four_finger import SimFourFingerGripper
from harvest_bt.sim.tactile.taxels import TaxelModel
from harvest_bt.sim.world import SimWorld


class SimTaxels(TaxelSensor):
    """Taxel frames of a :class:`SimFourFingerGripper`.

    Args:
        world: the episode.
        gripper: the sim gripper whose fingers carry the arrays.
        period_s: time between frames (60 ms).
        noise_counts: reading noise of a responding taxel (counts).
        latency_s: delay from sampling to availability.
    """

    def __init__(self, world: SimWorld, gripper: SimFourFingerGripper, period_s: float = 0.06,
                 noise_counts: float = 4.0, latency_s: float = 0.0) -> None:
        self.model = TaxelModel(world, gripper.model, period_s=period_s, noise_counts=noise_counts,
                                latency_s=latency_s)

    @property
    def rate_hz(self) -> float:
        return self.model.rate_hz

    @property
    def calibration(self) -> TaxelCalibration:
        return self.model.calibration

    def latest(self) -> TaxelFrame | None:
        return self.model.latest()


@dataclass(frozen=True)
class TaxelDriverParams:
    """Profile parameters of ``sim.taxel_array`` (see :class:`SimTaxels`)."""

    period_s: float = 0.06
    noise_counts: float = 4.0
    latency_s: float = 0.0

    def __post_init__(self) -> None:
        if self.period_s <= 0 or min(self.noise_counts, self.latency_s) < 0:
            raise ValueError("period_s must be positive; noise_counts and latency_s not negative")


class SimTaxelDriver(SimTaxels):
    """The ``sim.taxel_array`` profile driver: the taxels on the profile's ``sim.four_finger_finray`` gripper."""

    capability = "tactile"
    Params = TaxelDriverParams

    def __init__(self, params: TaxelDriverParams, robot: Any) -> None:
        gripper = robot.drivers.get("gripper")
        if not isinstance(gripper, SimFourFingerGripper):
            raise ConfigError(Problem(Location(robot.profile.file), "'sim.taxel_array' reads the fingers of a "
                                      "'sim.four_finger_finray' gripper: list that gripper before 'tactile'"))
        super().__init__(robot.backend.scene.world, gripper, period_s=params.period_s,
                         noise_counts=params.noise_counts, latency_s=params.latency_s)
