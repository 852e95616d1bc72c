"""One episode from command-line-level inputs: find the files, check them, run, trace.

``prepare`` does everything that can fail on bad input (it raises ConfigError before anything
moves); ``run_episode`` then builds the robot and runs. The CLI, campaigns, benchmarks and
``harvest_bt.testing`` all go through here, so they load missions exactly the same way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from harvest_bt.build import Substitute
from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.loader import Mission, load_mission
from harvest_bt.robot import Profile, Robot, check_mission_fits, load_profile, resolve
from harvest_bt.runtime import DEFAULT_MAX_TICKS, DEFAULT_TICK_HZ, RealTimePacer, RunResult, Runtime, TickObserver
from harvest_bt.trace import TraceWriter

SCENARIO_PREFIX = "scenario."


@dataclass(frozen=True)
class EpisodeConfig:
    """What ``harvest-bt run`` takes; a campaign varies only the seed."""

    tree: str
    robot: str | None = None
    scenario: str | None = None
    seed: int = 0
    sets: tuple[str, ...] = ()
    trace: str | None = None
    max_ticks: int = DEFAULT_MAX_TICKS
    tick_hz: float | None = None
    gui: bool = False
    record: str | None = None  # --record FILE.gif|.mp4 (harvest_bt.record)
    record_camera: str = "view"
    record_fps: float = 10.0

    def with_seed(self, seed: int) -> EpisodeConfig:
        return replace(self, seed=seed)


@dataclass
class Prepared:
    """A checked episode: the mission, its robot profile (None: no robot) and the overrides."""

    config: EpisodeConfig
    mission: Mission
    profile: Profile | None
    scenario: str | None
    scenario_overrides: dict[str, str] = field(default_factory=dict)

    @property
    def tick_hz(self) -> float:
        profile_hz = self.profile.tick_hz if self.profile else None
        return self.config.tick_hz or profile_hz or DEFAULT_TICK_HZ


def resolve_tree(tree: str) -> Path:
    """A tree file path, or the name of a packaged tree (``strawberry``)."""
    return resolve(tree, "harvest_bt.trees", "tree")


def split_sets(sets: tuple[str, ...]) -> tuple[dict[str, str], dict[str, str]]:
    """``--set k=v`` into mission parameters and ``scenario.*`` overrides."""
    params, scenario, problems = {}, {}, []
    for item in sets:
        key, sep, value = item.partition("=")
        if not sep or not key:
            problems.append(Problem(Location("--set"), f"'{item}' is not KEY=VALUE"))
        elif key.startswith(SCENARIO_PREFIX):
            scenario[key[len(SCENARIO_PREFIX):]] = value
        else:
            params[key] = value
    if problems:
        raise ConfigError(problems)
    return params, scenario


def prepare(config: EpisodeConfig) -> Prepared:
    """Load and check the tree, its robot profile and the overrides; raise ConfigError if bad."""
    params, scenario_overrides = split_sets(config.sets)
    tree_path = resolve_tree(config.tree)
    mission = load_mission(tree_path, params)
    robot_name = config.robot or mission.robot
    profile = None
    if robot_name is not None:
        where = Location(str(tree_path)) if config.robot is None else Location("--robot")
        profile = load_profile(resolve(robot_name, "harvest_bt.robots", "robot profile",
                                       relative_to=tree_path if config.robot is None else None, where=where))
        check_mission_fits(mission, profile)
    elif mission.requires:
        raise ConfigError(Problem(Location(str(tree_path), 1, 1), "the tree's leaves need the capabilities "
                                  f"{', '.join(sorted(mission.requires))}: name a robot with 'robot:' or --robot"))
    scenario = config.scenario
    if scenario is None and mission.scenario is not None:
        scenario = mission.scenario  # a path in the tree file is relative to the tree file
        if scenario.endswith((".yaml", ".yml")):
            scenario = str(tree_path.parent / scenario)
    if scenario_overrides and not (profile and profile.simulated):
        raise ConfigError(Problem(Location("--set"), "scenario.* overrides need a simulated robot"))
    if profile is not None and profile.simulated and hasattr(profile.simulation.cls, "check"):
        profile.simulation.cls.check(profile.simulation.params, scenario, scenario_overrides)
    if config.gui:
        _check_gui(profile)
    if config.record is not None:
        from harvest_bt.record import check_options

        check_options(config.record, config.record_camera, config.record_fps, profile)
    return Prepared(config, mission, profile, scenario, scenario_overrides)


def _check_gui(profile: Profile | None) -> None:
    """``--gui`` needs a simulated robot whose simulation can open a window here (a display)."""
    if profile is None or not profile.simulated:
        raise ConfigError(Problem(Location("--gui"), "the GUI needs a simulated robot (a profile with 'simulation:')"))
    unavailable = getattr(profile.simulation.cls, "gui_unavailable", None)
    reason = unavailable() if unavailable is not None else None
    if reason:
        raise ConfigError(Problem(Location("--gui"), f"cannot open the pybullet GUI: {reason}; run without "
                                  "--gui, or watch a recording made with --record FILE.mp4"))


def run_prepared(prepared: Prepared, substitute: Substitute | None = None, keep_trace: bool = False,
                 setup_robot: Callable[[Robot], None] | None = None) -> tuple[RunResult, list[dict[str, Any]] | None]:
    """Build the robot, run, close; ``setup_robot(robot)`` may change the world before the first tick."""
    config = prepared.config
    writer = TraceWriter(config.trace, keep=keep_trace)
    robot = recorder = None
    try:
        if prepared.profile is not None:
            robot = Robot(prepared.profile, prepared.scenario, config.seed, prepared.scenario_overrides,
                          gui=config.gui)
            if setup_robot is not None:
                setup_robot(robot)
        observers: list[TickObserver] = []
        if config.record is not None:
            from harvest_bt.record import Recorder

            recorder = Recorder(robot, config.record, config.record_camera, config.record_fps, prepared.tick_hz)
            observers.append(recorder)
        if config.gui:
            observers.append(RealTimePacer())
        runtime = Runtime(prepared.mission, robot, tick_hz=prepared.tick_hz, seed=config.seed, trace=writer,
                          substitute=substitute, max_ticks=config.max_ticks, observers=observers)
        result = runtime.run()
    finally:
        writer.close()
        try:
            if recorder is not None:
                recorder.close()
        finally:
            if robot is not None:
                robot.close()
    return result, writer.records


def run_episode(config: EpisodeConfig, substitute: Substitute | None = None, keep_trace: bool = False,
                setup_robot: Callable[[Robot], None] | None = None) -> tuple[RunResult, list[dict[str, Any]] | None]:
    """Prepare and run one episode; returns the result and, with ``keep_trace``, the trace records."""
    return run_prepared(prepare(config), substitute, keep_trace, setup_robot)
