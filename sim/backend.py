"""The ``sim.pybullet`` simulation backend: one scene per episode, advanced by the runtime's clock.

A robot profile with ``simulation: {driver: sim.pybullet, physics_hz: 240}`` builds this first;
``start`` loads the scenario (with the ``--set scenario.*`` overrides) and builds the scene, and the
drivers built after it find the world in ``robot.backend.scene``. The runtime then calls
``advance_to(t)`` before every tick, drains the world's events into the trace, lets released
fruits land once the tree has ended (``settle``) and reads the fruit metrics.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

from harvest_bt.sim.scenario import load_scenario
from harvest_bt.sim.scene import Scene, build_scene
from harvest_bt.sim.world import gui_unavailable

from harvest_bt.errors import ConfigError, Location, Problem


SETTLE_MAX_S = 5.0
"""How long ``settle`` waits at most for released fruits to land."""
SETTLE_STEPS = 24
"""``settle`` checks every 0.1 s of physics (at 240 Hz)."""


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
        self._mission_end_s: float | None = None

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

    def settle(self, max_s: float = SETTLE_MAX_S) -> list[dict[str, Any]]:
        """After the mission: step the world (the robot still, its drivers holding) until every detached
        fruit has landed, deposited or lost, for at most ``max_s``; return the world events of those
        steps. So a fruit released in the mission's last moments counts: a fruit still rolling on the
        crate's floor when the tree ended was not yet deposited. ``cycle_time_s`` stays per mission time."""
        world = self.scene.world
        self._mission_end_s = world.time
        until = world.time + max_s
        while world.time < until and any(not (f.attached or f.deposited or f.lost) for f in world.fruits):
            world.step(SETTLE_STEPS)
        return world.drain_events()

    def metrics(self) -> dict[str, Any]:
        """Fruit outcomes from the ground truth: how many were ripe, detached, damaged, deposited, lost,
        ``harvested`` (ripe, deposited and undamaged) and ``cycle_time_s`` (simulated time of the mission
        so far, or up to its end once settled, per harvested fruit; absent when nothing was harvested)."""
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
            mission_s = self.scene.world.time if self._mission_end_s is None else self._mission_end_s
            out["cycle_time_s"] = round(mission_s / counts["harvested"], 3)
        return out

    def close(self) -> None:
        if self.scene is not None:
            self.scene.world.close()
            self.scene = None
