"""Sim driver ``sim.workcell``: the cell's fixed places, read from the scene as built."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.robots.interfaces.workcell import Bin, Workcell


@dataclass(frozen=True)
class SimWorkcellParams:
    """No parameters: the scene knows where its crate stands."""


class SimWorkcell(Workcell):
    """The crate of the episode's scene (the scenario's, or the one its crop module builds)."""

    capability = "workcell"
    Params = SimWorkcellParams

    def __init__(self, params: SimWorkcellParams, robot: Any) -> None:
        crate = robot.backend.scene.crate
        if crate is None:
            raise ConfigError(Problem(Location(robot.profile.file), "the scene has no crate: add 'crate:' "
                                      "to the scenario"))
        self._crate = Bin(tuple(crate.position), tuple(crate.size))

    def crate(self) -> Bin:
        return self._crate
