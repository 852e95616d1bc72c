"""The base class of every leaf, and the blackboard ports leaves declare.

A leaf declares, as class data the loader reads without building it:

* ``Params``: a frozen dataclass of typed parameters (set in the YAML file, checked at load time);
* ``ports``: ``Port`` entries for the blackboard values it reads or writes at run time;
* ``requires``: the robot capabilities it needs (``"arm"``, ``"gripper"``...), checked against the
  robot profile before the first tick.

Lifecycle (py_trees'): ``bind(ctx)`` once at setup to take drivers from the run context,
``initialise()`` when a run starts, ``update()`` every tick (poll, never block, never sleep, read time
only from ``self.now``), ``terminate(status)`` on completion or when halted (may be called twice:
make it idempotent).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Iterator, Literal

import py_trees
from py_trees.common import Access, Status

from harvest_bt.errors import RuntimeFault

if TYPE_CHECKING:
    from harvest_bt.context import RunContext

Direction = Literal["in", "out", "inout"]
_ACCESS = {"in": Access.READ, "out": Access.WRITE, "inout": Access.WRITE}


@dataclass(frozen=True)
class Port:
    """A blackboard value a leaf reads (``in``), writes (``out``) or both (``inout``).

    In a tree file the port is bound to a blackboard entry with ``"{key}"``; an input port may also
    take a literal of its type. An optional output port that is left unbound is simply not written.
    """

    name: str
    direction: Direction
    type: Any
    description: str
    required: bool = True


@dataclass(frozen=True)
class NoParams:
    """For leaves without parameters."""


@dataclass(frozen=True)
class Binding:
    """How one port is bound in a tree: to a blackboard key, or (inputs only) to a literal."""

    key: str | None = None
    literal: Any = None


class Leaf(py_trees.behaviour.Behaviour):
    """Base of every registered leaf. Subclasses set ``Params``, ``ports`` and ``requires``."""

    leaf_name: ClassVar[str] = ""
    Params: ClassVar[type] = NoParams
    ports: ClassVar[tuple[Port, ...]] = ()
    requires: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, *, params: Any = None, bindings: dict[str, Binding] | None = None,
                 path: str | None = None) -> None:
        super().__init__(name=name)
        self.params = params if params is not None else self.Params()
        self.bindings = bindings or {}
        self.path = path or name
        self.ctx: RunContext | None = None
        self._bb = self.attach_blackboard_client(name=self.path)
        for port in self.ports:
            binding = self.bindings.get(port.name)
            if binding is not None and binding.key is not None:
                self._bb.register_key(key=_absolute(binding.key), access=_ACCESS[port.direction])

    @classmethod
    def capabilities(cls, params: Any) -> tuple[str, ...]:
        """The robot capabilities this leaf needs with these parameters (default: ``requires``)."""
        return cls.requires

    @classmethod
    def blackboard_keys(cls, params: Any, bindings: dict[str, Binding]) -> list[tuple[str, Direction]]:
        """The entries this leaf reads and writes, for the loader's read-without-writer check."""
        by_name = {port.name: port for port in cls.ports}
        return [(b.key, by_name[n].direction) for n, b in bindings.items() if b.key is not None]

    # -- py_trees lifecycle ------------------------------------------------------------------------
    def setup(self, **kwargs: Any) -> None:
        self.ctx = kwargs.get("ctx")
        if self.ctx is not None:
            self.bind(self.ctx)

    def bind(self, ctx: RunContext) -> None:
        """Take drivers from the run context (``ctx.driver("gripper")``). Called once, at setup."""

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        # py_trees' own tick, without its per-call debug-log formatting (the hot path of every run).
        if self.status != Status.RUNNING:
            self.initialise()
        new_status = self.update()
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def stop(self, new_status: Status) -> None:
        self.terminate(new_status)
        self.status = new_status

    # -- services for subclasses -------------------------------------------------------------------
    @property
    def now(self) -> float:
        """The runtime's clock in seconds (simulated time with a simulated robot)."""
        return self.ctx.clock.now if self.ctx is not None else 0.0

    def emit(self, event: str, **fields: Any) -> None:
        """Record a domain event in this tick's trace record."""
        if self.ctx is not None:
            self.ctx.emit(self.path, event, fields)

    def is_bound(self, port: str) -> bool:
        return port in self.bindings

    def read(self, port: str, default: Any = None) -> Any:
        """The value of an input port: its literal, or its blackboard entry (``default`` if unset)."""
        binding = self.bindings.get(port)
        if binding is None:
            return default
        if binding.key is None:
            return binding.literal
        key = _absolute(binding.key)
        return self._bb.get(key) if self._bb.exists(key) else default

    def write(self, port: str, value: Any) -> None:
        """Set an output port's blackboard entry; an unbound optional port is not written."""
        binding = self.bindings.get(port)
        if binding is None or binding.key is None:
            return
        self._bb.set(_absolute(binding.key), value, overwrite=True)

    def failed(self, reason: str, *, named: bool = True) -> Status:
        """Return FAILURE with a reason: shown as feedback, and kept as the run's latest failure
        (``"leaf_name: reason"``, or the reason alone with ``named=False``) so a recovery branch
        (``skip_target``) can say why it gave up."""
        self.feedback_message = reason
        if self.ctx is not None:
            self.ctx.last_failure = f"{self.leaf_name}: {reason}" if named else reason
        return Status.FAILURE

    def fault(self, message: str) -> RuntimeFault:
        """A run-time fault naming this leaf: ``raise self.fault("gripper not responding")``."""
        return RuntimeFault(f"{self.path}: {message}")

    def describe_params(self) -> dict[str, Any]:
        return dataclasses.asdict(self.params)


def _absolute(key: str) -> str:
    return key if key.startswith("/") else "/" + key
