"""The driver registry: driver names in robot profiles to the classes that implement them.

Drivers are registered as ``"package.module:Class"`` strings and imported only when a profile
selects them, so pybullet or a hardware SDK is needed only by the robots that use it. Third-party
drivers arrive through the entry-point group ``harvest_bt.drivers``.

A driver class has ``capability`` (the profile key it fills: ``arm``, ``gripper``, ...), ``Params``
(a dataclass checked against the profile) and is built as ``Driver(params, robot)``, where ``robot``
gives access to the simulation backend (``robot.backend``) and the drivers built before it
(``robot.drivers``). Optional methods: ``safe_stop()`` (release, stop) and ``close()``.
"""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from harvest_bt.errors import ConfigError, DependencyMissing, Location, Problem

ENTRY_POINT_GROUP = "harvest_bt.drivers"

# The drivers that ship with harvest_bt: name -> (capability, "module:Class").
BUILTIN_DRIVERS: dict[str, tuple[str, str]] = {
    "sim.pybullet": ("simulation", "harvest_bt.sim.backend:PybulletBackend"),
    "sim.ur5": ("arm", "harvest_bt.sim.drivers.arm:SimUR5Driver"),
    "sim.far_camera": ("far_camera", "harvest_bt.sim.drivers.camera:SimFarCameraDriver"),
    "sim.hand_camera": ("hand_camera", "harvest_bt.sim.drivers.camera:SimHandCameraDriver"),
    "sim.three_finger_pps": ("gripper", "harvest_bt.sim.drivers.three_finger:SimThreeFingerDriver"),
    "sim.pps": ("tactile", "harvest_bt.sim.drivers.pps:SimPPSDriver"),
    "sim.workcell": ("workcell", "harvest_bt.sim.drivers.workcell:SimWorkcell"),
    "sim.four_finger_finray": ("gripper", "harvest_bt.sim.drivers.four_finger:SimFourFingerDriver"),
    "sim.taxel_array": ("tactile", "harvest_bt.sim.drivers.taxels:SimTaxelDriver"),
    "sim.parallel_jaw": ("gripper", "harvest_bt.sim.drivers.parallel_jaw:SimParallelJawDriver"),
    "sim.jaw_sensors": ("jaw_sensors", "harvest_bt.sim.drivers.jaw_sensors:SimJawSensorsDriver"),
    "sim.swing_cutter": ("cutter", "harvest_bt.sim.drivers.cutter:SimSwingCutterDriver"),
}


@dataclass(frozen=True)
class DriverEntry:
    name: str
    capability: str
    target: str

    def load(self, where: Location) -> type:
        """Import the driver class; a missing package is a located error naming it."""
        module_name, _, class_name = self.target.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and not exc.name.startswith("harvest_bt"):
                raise DependencyMissing(where, f"driver '{self.name}'", exc.name.replace("_", "-")) from None
            raise
        cls = getattr(module, class_name, None)
        if cls is None:
            raise ConfigError(Problem(where, f"driver '{self.name}': {self.target} does not exist"))
        return cls


@functools.cache
def driver_entries() -> dict[str, DriverEntry]:
    """Every known driver: the built-in ones and those of installed packages."""
    entries = {name: DriverEntry(name, cap, target) for name, (cap, target) in BUILTIN_DRIVERS.items()}
    for entry in metadata.entry_points(group=ENTRY_POINT_GROUP):
        cls = entry.load()
        entries[entry.name] = DriverEntry(entry.name, cls.capability, entry.value)
    return entries


def capabilities() -> set[str]:
    """Every capability some driver provides: the keys a robot profile may have."""
    return {entry.capability for entry in driver_entries().values()}


def describe(entry: DriverEntry) -> dict[str, Any]:
    return {"name": entry.name, "capability": entry.capability, "target": entry.target}
