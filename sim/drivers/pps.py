"""Sim driver ``sim.pps``: the strawberry PPS arrays (PressureProfileSensor) on the sim gripper.

Wraps :class:`~harvest_bt.sim.tactile.pps.PPSModel`; frames are sampled by a world step hook at
``rate_hz`` with seeded noise from ``world.rng`` (see that module for the diffusion model).
"""

from __future__ import annotations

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
