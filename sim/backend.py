"""The ``sim.pybullet`` simulation backend: one scene per episode, advanced by the runtime's clock.

A robot profile with ``simulation: {driver: sim.pybullet, physics_hz: 240}`` builds this first;
``start`` loads the scenario (with the ``--set scenario.*`` overrides) and builds the scene, and the
drivers built after it find the world in ``robot.backend.scene``. The runtime then calls
``advance_to(t)`` before every tick, drains the world's events into the trace and reads the
fruit metrics at the end.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

from harvest_bt.sim.scenario import load_scenario
from harvest_bt.sim.scene import Scene, build_scene
from harvest_bt.sim.world import gui_unavailable

from harvest_bt.errors import ConfigError, Location, Problem


@dataclass(frozen=True)
class PybulletParams:
    """Profile parameters of the simulation: the physics rate and a fallback scenario.

    ``scenario`` is used when neither the tree nor ``--scenario`` names one.
    """

    physics_hz: float = 240.0
    scenario: str | None = None

    def __post_init__(self) -> None:
        if self.physics_hz <= 0:
            raise ValueError(f"physics_hz must be positive, got {self.physics_hz}")


def _scenario_name(params: PybulletParams, scenario: str | None) -> str:
    name = scenario or params.scenario
    if name is None:
        raise ConfigError(Problem(Location("--scenario"), "a simulated robot needs a scenario: name one in the "
                                  "tree, with --scenario, or as 'scenario' of the profile's simulation"))
    return name


class PybulletBackend:
    """Owns the episode's Scene; ``Robot`` builds it as ``PybulletBackend(params, robot)``."""

    capability = "simulation"
    Params = PybulletParams
    gui_unavailable = staticmethod(gui_unavailable)
    """Why ``start(..., gui=True)`` cannot open the GUI here, or None (checked before a run starts)."""

    def __init__(self, params: PybulletParams, robot: Any) -> None:
        self.params = params
        self.scene: Scene | None = None

    @staticmethod
    def check(params: PybulletParams, scenario: str | None, overrides: dict[str, str]) -> None:
        """Load and check the scenario without building anything (``harvest-bt validate``)."""
        load_scenario(_scenario_name(params, scenario), overrides)

    def start(self, scenario: str | None, seed: int, overrides: dict[str, str], gui: bool) -> None:
        """Load and check the scenario, then build its world with the seed."""
        name = _scenario_name(self.params, scenario)
        self.scene = build_scene(load_scenario(name, overrides), seed, self.params.physics_hz, gui)
        if gui:
            from harvest_bt.sim.render import aim_gui

            aim_gui(self.scene)

    def advance_to(self, t: float) -> None:
        self.scene.world.advance_to(t)

    def drain_events(self) -> list[dict[str, Any]]:
        return self.scene.world.drain_events()

    def metrics(self) -> dict[str, Any]:
        """Fruit outcomes from the ground truth: how many were ripe, detached, damaged, deposited, lost,
        ``harvested`` (ripe, deposited and undamaged) and ``cycle_time_s`` (simulated time of the run
        so far per harvested fruit; absent when nothing was harvested)."""
        counts: Counter = Counter()
        for fruit in self.scene.world.fruits:
            counts["fruits"] += 1
            counts["ripe"] += fruit.ripe
            counts["detached"] += not fruit.attached
            counts["damaged"] += fruit.damaged
            counts["deposited"] += fruit.deposited
            counts["lost"] += fruit.lost
            counts["harvested"] += fruit.ripe and fruit.deposited and not fruit.damaged
        out: dict[str, Any] = dict(counts)
        if counts["harvested"]:
            out["cycle_time_s"] = round(self.scene.world.time / counts["harvested"], 3)
        return out

    def close(self) -> None:
        if self.scene is not None:
            self.scene.world.close()
            self.scene = None
