"""Sim driver ``sim.jaw_sensors``: the three thin-film sensors (JawSensors) on the sim parallel gripper.

Wraps :class:`~harvest_bt.sim.tactile.jaw_sensors.JawSensorModel`; readings are sampled by a world
step hook at ``rate_hz`` with seeded noise from ``world.rng`` (see that module for the patch model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.robots.interfaces.jaw_sensors import JawReading, JawSensors
from harvest_bt.sim.drivers.parallel_jaw import SimParallelJaw
from harvest_bt.sim.tactile.jaw_sensors import JawSensorModel
from harvest_bt.sim.world import SimWorld


@dataclass(frozen=True)
class JawSensorsParams:
    """Profile parameters of ``sim.jaw_sensors`` (see :class:`JawSensorModel`)."""

    rate_hz: float = 50.0
    threshold_n: float = 1.0
    noise_n: float = 0.05
    spread_m: float = 0.002
    saturation_n: float = 50.0

    def __post_init__(self) -> None:
        if self.rate_hz <= 0 or self.threshold_n <= 0 or min(self.noise_n, self.spread_m) < 0:
            raise ValueError("rate_hz and threshold_n must be positive; noise_n and spread_m not negative")
        if self.saturation_n <= self.threshold_n:
            raise ValueError("saturation_n must be above threshold_n")


class SimJawSensors(JawSensors):
    """Thin-film sensor readings of a :class:`SimParallelJaw`."""

    def __init__(self, world: SimWorld, gripper: SimParallelJaw, params: JawSensorsParams | None = None) -> None:
        prm = params or JawSensorsParams()
        self.model = JawSensorModel(world, gripper.model, rate_hz=prm.rate_hz, threshold_n=prm.threshold_n,
                                    noise_n=prm.noise_n, spread_m=prm.spread_m, saturation_n=prm.saturation_n)

    @property
    def rate_hz(self) -> float:
        return self.model.rate_hz

    @property
    def threshold_n(self) -> float:
        return self.model.threshold_n

    def latest(self) -> JawReading | None:
        return self.model.latest()


class SimJawSensorsDriver(SimJawSensors):
    """The ``sim.jaw_sensors`` profile driver: the sensors on the profile's ``sim.parallel_jaw`` gripper."""

    capability = "jaw_sensors"
    Params = JawSensorsParams

    def __init__(self, params: JawSensorsParams, robot: Any) -> None:
        gripper = robot.drivers.get("gripper")
        if not isinstance(gripper, SimParallelJaw):
            raise ConfigError(Problem(Location(robot.profile.file), "'sim.jaw_sensors' reads the jaw of a "
                                      "'sim.parallel_jaw' gripper: list that gripper before 'jaw_sensors'"))
        super().__init__(robot.backend.scene.world, gripper, params)
