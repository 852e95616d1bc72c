"""What every crop module does the same way: read its scenario fields, draw its disturbances.

``dataclass_from_mapping`` (``harvest_bt.typecheck``) builds their ``Layout`` from a scenario mapping.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from harvest_bt.sim.world import SimWorld

def field_of(obj: Any, key: str, default: Any = None) -> Any:
    """``obj[key]`` of a mapping or ``obj.key`` of an object (a parsed scenario or a plain dict)."""
    if obj is None:
        return default
    if isinstance(obj, Mapping):
        return obj.get(key, default)
    return getattr(obj, key, default)


def draw(world: SimWorld, rng_range: tuple[float, float]) -> float:
    """One value uniform in ``[lo, hi]`` from the world's seeded generator (``lo`` if the range is empty)."""
    lo, hi = rng_range
    return float(world.rng.uniform(lo, hi)) if hi > lo else float(lo)


def disturbance_ranges(disturbances: Any, defaults: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """The crop's ``[lo, hi]`` disturbance ranges: its defaults, overridden by the scenario's knobs."""
    ranges = dict(defaults)
    for key in defaults:
        value = field_of(disturbances, key)
        if value is not None:
            ranges[key] = (float(value[0]), float(value[1])) if isinstance(value, (list, tuple)) else (float(value),) * 2
    return ranges
