"""The leaf registry: every leaf a tree may name, with its typed parameters and blackboard ports.

A leaf is a ``Leaf`` subclass registered under a stable name with ``@register_leaf("name")``. The
loader reads ``Params`` (a dataclass) and ``ports`` without building the node, so a tree is checked
before anything moves. Built-in leaves live in ``harvest_bt.behaviours``; third-party leaves arrive
through the entry-point group ``harvest_bt.leaves`` (``name = "package.module:Class"``).
Registering a name twice is an error, never "last one wins".
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from harvest_bt.errors import HarvestBTError
from harvest_bt.leaf import Leaf, Port

ENTRY_POINT_GROUP = "harvest_bt.leaves"
RESERVED_NAMES = frozenset({"name", "params", "policy", "attempts", "count", "seconds"})


class RegistrationError(HarvestBTError):
    """A leaf could not be registered: a duplicate name or an ill-formed leaf class."""


@dataclass(frozen=True)
class LeafSpec:
    """What the loader knows about a leaf without building it."""

    name: str
    cls: type[Leaf]
    origin: str

    @property
    def params(self) -> type:
        return self.cls.Params

    @property
    def ports(self) -> dict[str, Port]:
        return {port.name: port for port in self.cls.ports}

    @property
    def requires(self) -> tuple[str, ...]:
        return self.cls.requires

    @property
    def summary(self) -> str:
        doc = (self.cls.__doc__ or "").strip()
        return doc.splitlines()[0] if doc else ""


class Registry:
    """Leaf names to classes. One process-wide instance, ``REGISTRY``; tests may build their own."""

    def __init__(self) -> None:
        self._leaves: dict[str, LeafSpec] = {}
        self._loaded = False

    def register(self, name: str, cls: type[Leaf], origin: str | None = None) -> None:
        _check_leaf_class(name, cls)
        origin = origin or cls.__module__
        if name in self._leaves and self._leaves[name].cls is not cls:
            raise RegistrationError(
                f"leaf '{name}' is registered twice: by {self._leaves[name].origin} and by {origin}"
            )
        cls.leaf_name = name
        self._leaves[name] = LeafSpec(name, cls, origin)

    def get(self, name: str) -> LeafSpec | None:
        self.load()
        return self._leaves.get(name)

    def names(self) -> list[str]:
        self.load()
        return sorted(self._leaves)

    def specs(self) -> list[LeafSpec]:
        return [self._leaves[n] for n in self.names()]

    def load(self) -> None:
        """Import the built-in leaf library and every installed entry point, once."""
        if self._loaded:
            return
        self._loaded = True
        _import_all("harvest_bt.behaviours")
        for entry in metadata.entry_points(group=ENTRY_POINT_GROUP):
            try:
                cls = entry.load()
            except Exception as exc:  # a broken plug-in must name itself, not crash the loader
                raise RegistrationError(f"entry point '{entry.name}' ({entry.value}): {exc}") from exc
            self.register(entry.name, cls, origin=f"entry point {entry.value}")


def _import_all(package_name: str) -> None:
    package = importlib.import_module(package_name)
    for info in pkgutil.walk_packages(package.__path__, prefix=f"{package_name}."):
        importlib.import_module(info.name)


def _check_leaf_class(name: str, cls: type) -> None:
    if not (isinstance(cls, type) and issubclass(cls, Leaf)):
        raise RegistrationError(f"leaf '{name}': {cls!r} is not a harvest_bt Leaf subclass")
    if name in RESERVED_NAMES or not name.replace("_", "").isalnum():
        raise RegistrationError(f"leaf name '{name}' is reserved or not a plain identifier")
    if not dataclasses.is_dataclass(cls.Params):
        raise RegistrationError(f"leaf '{name}': Params must be a dataclass")
    clash = {f.name for f in dataclasses.fields(cls.Params)} & {p.name for p in cls.ports}
    if clash:
        raise RegistrationError(f"leaf '{name}': {sorted(clash)} are both parameters and ports")


REGISTRY = Registry()


def register_leaf(name: str) -> Any:
    """Class decorator: ``@register_leaf("detect")`` registers the class under that name."""

    def decorate(cls: type[Leaf]) -> type[Leaf]:
        REGISTRY.register(name, cls)
        return cls

    return decorate


__all__ = ["Leaf", "LeafSpec", "Port", "REGISTRY", "Registry", "RegistrationError", "register_leaf"]
