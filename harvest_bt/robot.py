"""Robot profiles (``robots/*.yaml``) and the robot a run drives.

A profile names a driver, with its parameters, for each capability the robot has::

    robot: sim_strawberry
    tick_hz: 25
    simulation: {driver: sim.pybullet, physics_hz: 240}   # present: a simulated robot
    arm: {driver: sim.ur5}
    gripper: {driver: sim.three_finger_pps, max_force_n: 10}

It is validated strictly: unknown keys, unknown drivers, a driver for the wrong capability and
mistyped parameters are located errors. ``Robot`` builds the simulation backend (if any) and then
each driver, in the order the profile lists them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from harvest_bt.drivers import DriverEntry, capabilities, driver_entries
from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.loader import Mission, did_you_mean
from harvest_bt.typecheck import TypeMismatch, coerce, field_types, required_fields, type_name
from harvest_bt.yamlsrc import LocDict, load_file

PROFILE_KEYS = ("robot", "description", "tick_hz")
SIMULATION = "simulation"


@dataclass
class DriverConfig:
    """One capability of a profile: which driver, with which checked parameters."""

    capability: str
    entry: DriverEntry
    cls: type
    params: Any
    loc: Location


@dataclass
class Profile:
    name: str
    file: str
    tick_hz: float | None = None
    description: str = ""
    simulation: DriverConfig | None = None
    drivers: dict[str, DriverConfig] = field(default_factory=dict)

    @property
    def simulated(self) -> bool:
        return self.simulation is not None


def packaged(package: str, name: str) -> Path | None:
    """The packaged file ``name.yaml`` of ``package`` (``harvest_bt.robots``, ...), if it exists."""
    path = Path(str(resources.files(package))) / f"{name}.yaml"
    return path if path.is_file() else None


def resolve(value: str, package: str, what: str, relative_to: Path | None = None,
            where: Location | None = None) -> Path:
    """A file path (relative to ``relative_to`` if given) or the name of a packaged file."""
    candidates = [Path(value)]
    if relative_to is not None:
        candidates.insert(0, relative_to.parent / value)
    for path in candidates:
        if path.suffix in (".yaml", ".yml") and path.is_file():
            return path
    found = packaged(package, value)
    if found is not None:
        return found
    folder = Path(str(resources.files(package)))
    names = sorted(p.stem for p in folder.glob("*.yaml"))
    raise ConfigError(Problem(where or Location(value), f"no {what} '{value}'{did_you_mean(value, names)} "
                              f"(packaged: {', '.join(names) or 'none'}; or give a path to a .yaml file)"))


def load_profile(path: str | Path) -> Profile:
    """Read and validate a robot profile, importing the drivers it names."""
    file = str(path)
    doc = load_file(path)
    if not isinstance(doc, LocDict):
        raise ConfigError(Problem(Location(file, 1, 1), "a robot profile must be a mapping"))
    problems: list[Problem] = []
    allowed = PROFILE_KEYS + (SIMULATION,) + tuple(sorted(capabilities()))
    for key in doc:
        if key not in allowed:
            problems.append(Problem(doc.key_loc(key), f"unknown key '{key}' in a robot profile"
                                    f"{did_you_mean(key, allowed)}"))
    if not isinstance(doc.get("robot"), str):
        problems.append(Problem(doc.value_loc("robot") if "robot" in doc else doc.loc,
                                "a robot profile needs 'robot: NAME'"))
    tick_hz = doc.get("tick_hz")
    if tick_hz is not None and (not isinstance(tick_hz, (int, float)) or tick_hz <= 0):
        problems.append(Problem(doc.value_loc("tick_hz"), "'tick_hz' must be a positive number"))
    profile = Profile(str(doc.get("robot", "")), file, float(tick_hz) if tick_hz else None,
                      str(doc.get("description", "")))
    for key in doc:
        if key == SIMULATION or (key in allowed and key not in PROFILE_KEYS):
            config = _driver_config(key, doc[key], doc.value_loc(key), problems)
            if config is None:
                continue
            if key == SIMULATION:
                profile.simulation = config
            else:
                profile.drivers[key] = config
    if problems:
        raise ConfigError(problems)
    return profile


def _driver_config(capability: str, raw: Any, where: Location, problems: list[Problem]) -> DriverConfig | None:
    if not isinstance(raw, LocDict) or "driver" not in raw:
        problems.append(Problem(where, f"'{capability}' needs a mapping with 'driver: NAME' and its parameters"))
        return None
    name = raw["driver"]
    entries = driver_entries()
    entry = entries.get(name)
    if entry is None:
        problems.append(Problem(raw.value_loc("driver"), f"unknown driver '{name}'{did_you_mean(name, entries)}"))
        return None
    if entry.capability != capability:
        problems.append(Problem(raw.value_loc("driver"), f"driver '{name}' provides '{entry.capability}', "
                                f"not '{capability}'"))
        return None
    try:
        cls = entry.load(raw.value_loc("driver"))
    except ConfigError as exc:
        problems += exc.problems
        return None
    params = _driver_params(cls, name, raw, problems)
    return DriverConfig(capability, entry, cls, params, where) if params is not None else None


def _driver_params(cls: type, name: str, raw: LocDict, problems: list[Problem]) -> Any:
    types_ = field_types(cls.Params)
    values, before = {}, len(problems)
    for key, value in raw.items():
        if key == "driver":
            continue
        if key not in types_:
            problems.append(Problem(raw.key_loc(key), f"unknown parameter '{key}' for driver '{name}'"
                                    f"{did_you_mean(key, types_)} (takes: {', '.join(types_) or 'nothing'})"))
            continue
        try:
            values[key] = coerce(value, types_[key])
        except TypeMismatch as exc:
            problems.append(Problem(raw.value_loc(key), f"parameter '{key}' of driver '{name}': {exc}"))
    for key in sorted(required_fields(cls.Params) - set(raw)):
        problems.append(Problem(raw.loc, f"driver '{name}' is missing parameter '{key}' ({type_name(types_[key])})"))
    if len(problems) > before:
        return None
    try:
        return cls.Params(**values)
    except (TypeError, ValueError) as exc:
        problems.append(Problem(raw.loc, f"driver '{name}': {exc}"))
        return None


def check_mission_fits(mission: Mission, profile: Profile) -> None:
    """Every capability the mission's leaves need must be in the profile."""
    problems = []
    for node in mission.root.walk():
        for capability in node.leaf.cls.capabilities(node.params) if node.leaf else ():
            if capability not in profile.drivers:
                problems.append(Problem(node.loc, f"leaf '{node.kind}' needs the capability '{capability}', "
                                        f"which robot '{profile.name}' ({profile.file}) does not have"))
    if problems:
        raise ConfigError(problems)


class Robot:
    """The drivers of one run, built from a profile (and, for a simulated robot, a scenario)."""

    def __init__(self, profile: Profile, scenario: str | None = None, seed: int = 0,
                 scenario_overrides: dict[str, str] | None = None, gui: bool = False) -> None:
        self.profile = profile
        self.name = profile.name
        self.simulated = profile.simulated
        self.scenario = scenario
        self.seed = seed
        self.backend: Any = None
        self.drivers: dict[str, Any] = {}
        try:
            if profile.simulation is not None:
                self.backend = profile.simulation.cls(profile.simulation.params, self)
                self.backend.start(scenario, seed, scenario_overrides or {}, gui)
            for capability, config in profile.drivers.items():
                self.drivers[capability] = config.cls(config.params, self)
        except BaseException:
            self.close()
            raise

    def advance_to(self, t: float) -> None:
        if self.backend is not None:
            self.backend.advance_to(t)

    def drain_events(self) -> list[dict[str, Any]]:
        return self.backend.drain_events() if self.backend is not None else []

    def settle(self) -> list[dict[str, Any]] | None:
        """After the run, a simulation lets what is still moving come to rest (released fruits land);
        the world events of that, or None without a simulation that settles."""
        settle = getattr(self.backend, "settle", None)
        return settle() if settle is not None else None

    def metrics(self) -> dict[str, Any]:
        return self.backend.metrics() if self.backend is not None else {}

    def safe_stop(self, reason: str) -> None:
        """Release and stop every driver, last built first; one failing does not skip the others."""
        for driver in reversed(list(self.drivers.values())):
            stop = getattr(driver, "safe_stop", None)
            if stop is not None:
                try:
                    stop()
                except Exception:  # the robot must still stop the others
                    continue

    def close(self) -> None:
        for part in [*reversed(list(self.drivers.values())), self.backend]:
            close = getattr(part, "close", None)
            if close is not None:
                close()
