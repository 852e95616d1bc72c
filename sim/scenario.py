"""Scenario files (``sim/scenarios/*.yaml``): what world an episode runs in, checked before it is built.

A scenario names the crop and gives its fruits, the crop-specific ``layout`` (and optional
``model`` parameters), where the robot's base stands, where the crate and the cameras are, and the
disturbance knobs that the crop module draws per fruit from the world's seeded ``rng`` (uniform
``[lo, hi]`` ranges; a knob left out takes the crop's default)::

    scenario: strawberry_standard
    crop: strawberry
    fruits: {count: 6, ripe_fraction: 0.67}
    layout: {origin: [0.0, 0.55, 1.0]}          # fields of harvest_bt.sim.crops.strawberry.Layout
    robot_base: {position: [0.0, 0.0, 0.7], yaw_deg: 0}
    cameras:
      far: {position: [0.25, 0.1, 1.15], target: [0.0, 0.53, 0.85], fov_deg: 60}
      hand: {offset: [0.0, 0.07, 0.03]}
    disturbances: {approach_offset_mm: [0, 5], stem_diameter_mm: [1.5, 2.7]}

Each crop has a module ``harvest_bt.sim.crops.<crop>`` that declares a ``Layout`` dataclass (and,
if it takes them, ``ModelParams``) and ``build(world, scenario)``; it is imported only when a
scenario names the crop. Every problem is reported with its file, line and column, unknown keys with
a "did you mean"; ``apply_override`` applies ``--set scenario.KEY=VALUE`` before validation.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import types
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harvest_bt.errors import ConfigError, Location, Problem
from harvest_bt.typecheck import TypeMismatch, coerce, field_types, required_fields
from harvest_bt.yamlsrc import LocDict, LocList, load_file, parse_scalar

CROPS = ("strawberry", "apple", "sweet_pepper")
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
CROP_PACKAGE = "harvest_bt.sim.crops"

Vec3 = tuple[float, float, float]
Range = tuple[float, float]


def bounds(lo: float | None = None, hi: float | None = None, *, above: bool = False,
           ordered: bool = False) -> dict[str, Any]:
    """Field metadata: every number of the value within [lo, hi] (``above``: strictly above lo);
    ``ordered``: a ``[lo, hi]`` range whose first item is not above its second."""
    return {"lo": lo, "hi": hi, "above": above, "ordered": ordered}


@dataclass(frozen=True)
class Fruits:
    """How many fruits the plant carries and which share of them is ripe."""

    count: int = field(metadata=bounds(1, 200))
    ripe_fraction: float = field(default=1.0, metadata=bounds(0.0, 1.0))


@dataclass(frozen=True)
class RobotBase:
    """Where the arm's base frame stands (metres, world frame) and its heading about world z."""

    position: Vec3
    yaw_deg: float = field(default=0.0, metadata=bounds(-360.0, 360.0))


@dataclass(frozen=True)
class CrateSpec:
    """The crate: ``position`` is the centre of its floor's underside, ``size`` its outer x, y, z."""

    position: Vec3
    size: Vec3 = field(metadata=bounds(0.0, 2.0, above=True))


@dataclass(frozen=True)
class FarCamera:
    """A fixed camera at ``position`` looking at ``target``; vertical field of view in degrees."""

    position: Vec3
    target: Vec3
    fov_deg: float = field(default=60.0, metadata=bounds(1.0, 170.0))
    width: int = field(default=320, metadata=bounds(8, 4096))
    height: int = field(default=240, metadata=bounds(8, 4096))


@dataclass(frozen=True)
class HandCamera:
    """The eye-in-hand camera: ``offset`` from the flange (flange frame), looking along the tool axis."""

    offset: Vec3 = (0.0, 0.07, 0.03)
    fov_deg: float = field(default=70.0, metadata=bounds(1.0, 170.0))
    width: int = field(default=320, metadata=bounds(8, 4096))
    height: int = field(default=240, metadata=bounds(8, 4096))


@dataclass(frozen=True)
class Cameras:
    far: FarCamera
    hand: HandCamera = HandCamera()


@dataclass(frozen=True)
class Disturbances:
    """Per-fruit disturbance knobs (uniform [lo, hi] ranges); None takes the crop's default."""

    approach_offset_mm: Range | None = field(default=None, metadata=bounds(-50.0, 50.0, ordered=True))
    lateral_offset_mm: Range | None = field(default=None, metadata=bounds(-50.0, 50.0, ordered=True))
    leaf_interference: float | None = field(default=None, metadata=bounds(0.0, 1.0))
    peduncle_tilt_deg: Range | None = field(default=None, metadata=bounds(-90.0, 90.0, ordered=True))
    stem_diameter_mm: Range | None = field(default=None, metadata=bounds(0.1, 20.0, ordered=True))


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``layout`` and ``model`` are instances of the crop module's dataclasses."""

    scenario: str
    crop: str
    fruits: Fruits
    robot_base: RobotBase
    cameras: Cameras
    description: str = ""
    layout: Any = None
    model: Any = None
    crate: CrateSpec | None = None
    disturbances: Disturbances = Disturbances()
    file: str = field(default="", metadata={"yaml": False})


# --------------------------------------------------------------------------------------------------
# Loading


def scenario_names() -> list[str]:
    """The packaged scenarios."""
    return sorted(path.stem for path in SCENARIO_DIR.glob("*.yaml"))


def scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file: an existing path, or the name of a packaged scenario."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") and path.is_file():
        return path
    packaged = SCENARIO_DIR / f"{name_or_path}.yaml"
    if packaged.is_file():
        return packaged
    names = scenario_names()
    raise ConfigError(Problem(Location(str(name_or_path)), f"no scenario '{name_or_path}'"
                              f"{did_you_mean(str(name_or_path), names)} (packaged: {', '.join(names)})"))


def load_scenario(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read, override (``{"disturbances.approach_offset_mm": "[8, 12]"}``) and validate a scenario."""
    path = scenario_path(name_or_path)
    raw = load_file(path)
    for key, value in (overrides or {}).items():
        apply_override(raw, key, value)
    return validate(raw, str(path))


def validate(raw: Any, file: str) -> Scenario:
    """Check a parsed scenario against the schema and the crop's own dataclasses; raise every problem."""
    problems: list[Problem] = []
    where = raw.loc if isinstance(raw, LocDict) else Location(file, 1, 1)
    values = _fields(Scenario, raw, where, "", problems)
    if values is not None and "crop" in values:
        module = _crop_module(values["crop"], raw.value_loc("crop"), problems)
        if module is not None:
            for key, cls_name in (("layout", "Layout"), ("model", "ModelParams")):
                values[key] = _crop_part(module, cls_name, key, raw, problems)
    if problems or values is None:
        raise ConfigError(problems or [Problem(where, "a scenario must be a mapping")])
    return Scenario(**values, file=file)


def _crop_module(crop: str, where: Location, problems: list[Problem]) -> types.ModuleType | None:
    try:
        return importlib.import_module(f"{CROP_PACKAGE}.{crop}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{CROP_PACKAGE}.{crop}":
            raise
        problems.append(Problem(where, f"crop '{crop}' has no world yet (no module {CROP_PACKAGE}.{crop})"))
        return None


def _crop_part(module: types.ModuleType, cls_name: str, key: str, raw: LocDict,
               problems: list[Problem]) -> Any:
    """The crop's ``Layout`` or ``ModelParams`` from ``raw[key]`` (its defaults when absent)."""
    cls = getattr(module, cls_name, None)
    if key not in raw:
        return cls() if cls is not None else None
    if cls is None:
        problems.append(Problem(raw.key_loc(key), f"crop '{raw['crop']}' takes no '{key}'"))
        return None
    values = _fields(cls, raw[key], raw.value_loc(key), key, problems)
    return cls(**values) if values is not None else None


# --------------------------------------------------------------------------------------------------
# The generic dataclass check


def did_you_mean(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _yaml_fields(cls: type) -> dict[str, Any]:
    hints = field_types(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.metadata.get("yaml", True)}


def _fields(cls: type, raw: Any, where: Location, path: str, problems: list[Problem]) -> dict[str, Any] | None:
    """Checked constructor arguments of dataclass ``cls`` from a mapping, or None if it is not one."""
    what = f"'{path}'" if path else "a scenario"
    if not isinstance(raw, Mapping):
        problems.append(Problem(where, f"{what} must be a mapping"))
        return None
    hints = _yaml_fields(cls)
    inside = f" in '{path}'" if path else ""
    for key in raw:
        if key not in hints:
            problems.append(Problem(_key_loc(raw, key, where), f"unknown key '{key}'{inside}"
                                    f"{did_you_mean(str(key), hints)}"))
    for name in sorted((required_fields(cls) & set(hints)) - set(raw)):
        problems.append(Problem(where, f"missing key '{name}'{inside}"))
    specs = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    for name, hint in hints.items():
        if name in raw:
            value = _value(hint, specs[name], raw[name], _value_loc(raw, name, where), _join(path, name), problems)
            if value is not _BAD:
                values[name] = value
    return values


_BAD = object()


def _value(hint: Any, spec: dataclasses.Field, raw: Any, where: Location, path: str,
           problems: list[Problem]) -> Any:
    nested = _dataclass_in(hint)
    if nested is not None and raw is not None:
        values = _fields(nested, raw, where, path, problems)
        return nested(**values) if values is not None and _complete(nested, values) else _BAD
    if path == "crop":
        if raw not in CROPS:
            problems.append(Problem(where, f"unknown crop '{raw}'{did_you_mean(str(raw), CROPS)}; "
                                    f"crops: {', '.join(CROPS)}"))
            return _BAD
        return raw
    try:
        value = coerce(raw, hint)
    except TypeMismatch as exc:
        problems.append(Problem(where, f"'{path}': {exc}"))
        return _BAD
    message = _out_of_bounds(value, spec.metadata)
    if message:
        problems.append(Problem(where, f"'{path}' {message}"))
        return _BAD
    return value


def _complete(cls: type, values: dict[str, Any]) -> bool:
    return required_fields(cls) <= set(values)


def _dataclass_in(hint: Any) -> type | None:
    """The dataclass of a hint ``D`` or ``D | None``, else None."""
    if dataclasses.is_dataclass(hint):
        return hint
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        inner = [a for a in typing.get_args(hint) if dataclasses.is_dataclass(a)]
        return inner[0] if inner else None
    return None


def _out_of_bounds(value: Any, meta: Mapping[str, Any]) -> str:
    """Why ``value`` breaks its field's bounds, or ''."""
    if value is None or not meta:
        return ""
    numbers = list(value) if isinstance(value, (tuple, list)) else [value]
    lo, hi, above = meta.get("lo"), meta.get("hi"), meta.get("above")
    for number in numbers:
        if (lo is not None and (number <= lo if above else number < lo)) or (hi is not None and number > hi):
            left = "(" if above else "["
            return f"must be in {left}{lo:g}, {hi:g}], got {_show(value)}"
    if meta.get("ordered") and numbers[0] > numbers[1]:
        return f"is a [lo, hi] range but lo {numbers[0]:g} is above hi {numbers[1]:g}"
    return ""


def _show(value: Any) -> str:
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(f"{v:g}" for v in value) + "]"
    return f"{value:g}"


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _key_loc(raw: Mapping, key: Any, default: Location) -> Location:
    return raw.key_loc(key) if isinstance(raw, LocDict) else default


def _value_loc(raw: Mapping, key: Any, default: Location) -> Location:
    return raw.value_loc(key) if isinstance(raw, LocDict) else default


# --------------------------------------------------------------------------------------------------
# Overrides


def apply_override(raw: LocDict, key: str, value: Any, where: Location | None = None) -> LocDict:
    """Set ``raw[a][b]... = value`` for ``key = "a.b..."`` (``--set scenario.a.b=value``), in place.

    A string value is parsed as a YAML flow value (``[8, 12]``, ``0.3``). Every part of the key must
    be a field of the scenario schema (the crop's for ``layout.*`` and ``model.*``), so a typo is a
    located error rather than a silently ignored setting; the new value is validated with the rest
    and its problems are located at the ``--set``.
    """
    where = where or Location(f"--set scenario.{key}")
    if isinstance(value, str):
        value = parse_scalar(value, where)
    parts = key.split(".")
    cls: Any = Scenario
    container = raw
    for depth, part in enumerate(parts):
        hints = _yaml_fields(cls) if cls is not None else {}
        if part not in hints:
            prefix = ".".join(parts[:depth])
            inside = f" in '{prefix}'" if prefix else ""
            raise ConfigError(Problem(where, f"unknown scenario key '{part}'{inside}{did_you_mean(part, hints)}"))
        if depth == len(parts) - 1:
            _set(container, part, _located(value, where), where)
            return raw
        cls = _part_class(cls, part, hints[part], raw)
        child = container.get(part)
        if not isinstance(child, LocDict):
            child = _located({}, where)
            _set(container, part, child, where)
        container = child
    return raw


def _part_class(cls: Any, part: str, hint: Any, raw: LocDict) -> Any:
    """The dataclass a key part descends into (the crop's Layout / ModelParams for layout and model)."""
    if cls is Scenario and part in ("layout", "model"):
        crop = raw.get("crop")
        module = _crop_module(crop, Location("--set"), []) if crop in CROPS else None
        return getattr(module, "Layout" if part == "layout" else "ModelParams", None)
    return _dataclass_in(hint)


def _set(container: LocDict, key: str, value: Any, where: Location) -> None:
    container[key] = value
    container.key_locs[key] = where
    container.value_locs[key] = where


def _located(value: Any, where: Location) -> Any:
    """A plain value from the command line as LocDict / LocList located at ``where``."""
    if isinstance(value, dict):
        out = LocDict()
        out.loc, out.key_locs, out.value_locs = where, {}, {}
        for k, v in value.items():
            _set(out, k, _located(v, where), where)
        return out
    if isinstance(value, list):
        items = LocList(_located(v, where) for v in value)
        items.loc, items.item_locs = where, [where] * len(items)
        return items
    return value
