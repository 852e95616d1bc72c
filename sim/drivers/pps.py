"""Sim driver ``sim.pps``: the strawberry PPS arrays (PressureProfileSensor) on the sim gripper.

Wraps :class:`~harvest_bt.sim.tactile.pps.PPSModel`; frames are sampled by a world step hook at
``rate_hz`` with seeded noise from ``world.rng`` (see that module for the diffusion model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.robots.interfaces.tactile import PressureProfileSensor, TactileFrame
from harvest_bt.sim.drivers.three_finger import SimThreeFingerGripper
from harvest_bt.sim.tactile.pps import PPSModel
from harvest_bt.sim.world import SimWorld


class SimPPS(PressureProfileSensor):
    """PPS frames of a :class:`SimThreeFingerGripper`.

    Args:
        world: the episode.
        gripper: the sim gripper whose fingers carry the arrays.
        rate_hz: frames per second (25).
        noise_n: per-taxel noise standard deviation, newtons.
        spread_m: foam point-load spread, metres.
        latency_s: delay from sampling to availability.
    """

    def __init__(self, world: SimWorld, gripper: SimThreeFingerGripper, rate_hz: float = 25.0,
                 noise_n: float = 0.01, spread_m: float = 0.004, latency_s: float = 0.0) -> None:
        self.model = PPSModel(world, gripper.model, rate_hz=rate_hz, noise_n=noise_n, spread_m=spread_m,
                              latency_s=latency_s)

    @property
    def rate_hz(self) -> float:
        return self.model.rate_hz

    def latest(self) -> TactileFrame | None:
        return self.model.latest()


@dataclass(frozen=True)
class PPSDriverParams:
    """Profile parameters of ``sim.pps`` (see :class:`SimPPS`)."""

    rate_hz: float = 25.0
    noise_n: float = 0.01
    spread_m: float = 0.004
    latency_s: float = 0.0

    def __post_init__(self) -> None:
        if self.rate_hz <= 0 or min(self.noise_n, self.spread_m, self.latency_s) < 0:
            raise ValueError("rate_hz must be positive; noise_n, spread_m and latency_s not negative")


class SimPPSDriver(SimPPS):
    """The ``sim.pps`` profile driver: the PPS arrays on the profile's ``sim.three_finger_pps`` gripper."""

    capability = "tactile"
    Params = PPSDriverParams

    def __init__(self, params: PPSDriverParams, robot: Any) -> None:
        gripper = robot.drivers.get("gripper")
        if not isinstance(gripper, SimThreeFingerGripper):
            raise ConfigError(Problem(Location(robot.profile.file), "'sim.pps' reads the fingers of a "
                                      "'sim.three_finger_pps' gripper: list that gripper before 'tactile'"))
        super().__init__(robot.backend.scene.world, gripper, rate_hz=params.rate_hz, noise_n=params.noise_n,
                         spread_m=params.spread_m, latency_s=params.latency_s)
