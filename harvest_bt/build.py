"""Turn a validated ``NodeSpec`` tree into py_trees behaviours (the semantics are py_trees').

Every behaviour gets a ``trace_path`` attribute, its stable path in traces. ``timeout`` is the only
decorator not taken from py_trees as is: py_trees' Timeout reads the wall clock, ours reads the
runtime's clock, so a simulated mission times out in simulated seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import py_trees
from py_trees import composites, decorators
from py_trees.common import ParallelPolicy, Status

from harvest_bt.kinds import COMPOSITE, KINDS
from harvest_bt.loader import NodeSpec

Substitute = Callable[[NodeSpec], py_trees.behaviour.Behaviour | None]


class ClockTimeout(decorators.Decorator):
    """``timeout``: FAILURE once ``seconds`` have passed on the runtime's clock with the child RUNNING.

    The child is ticked first; if it finishes on the tick the time runs out, its status stands.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, seconds: float) -> None:
        super().__init__(name=name, child=child)
        self.seconds = seconds
        self._clock: Any = None
        self._started = 0.0

    def setup(self, **kwargs: Any) -> None:
        ctx = kwargs.get("ctx")
        self._clock = ctx.clock if ctx is not None else None

    def initialise(self) -> None:
        self._started = self._clock.now if self._clock else 0.0

    def update(self) -> Status:
        status = self.decorated.status
        elapsed = (self._clock.now if self._clock else 0.0) - self._started
        if status == Status.RUNNING and elapsed >= self.seconds - 1e-9:
            self.feedback_message = f"timed out after {self.seconds} s"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        return status


def _composite(spec: NodeSpec, children: list) -> py_trees.behaviour.Behaviour:
    name = spec.name
    if spec.kind == "sequence":
        return composites.Sequence(name, memory=True, children=children)
    if spec.kind == "selector":
        return composites.Selector(name, memory=True, children=children)
    if spec.kind == "reactive_sequence":
        return composites.Sequence(name, memory=False, children=children)
    if spec.kind == "reactive_selector":
        return composites.Selector(name, memory=False, children=children)
    policy = ParallelPolicy.SuccessOnAll(synchronise=True) if spec.attrs["policy"] == "all" \
        else ParallelPolicy.SuccessOnOne()
    return composites.Parallel(name, policy=policy, children=children)


def _decorator(spec: NodeSpec, child: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour:
    name, attrs = spec.name, spec.attrs
    makers: dict[str, Callable[[], py_trees.behaviour.Behaviour]] = {
        "retry": lambda: decorators.Retry(name, child, num_failures=attrs["attempts"]),
        "repeat": lambda: decorators.Repeat(name, child, num_success=-1 if attrs["count"] == "forever"
                                            else attrs["count"]),
        "timeout": lambda: ClockTimeout(name, child, attrs["seconds"]),
        "invert": lambda: decorators.Inverter(name, child),
        "force_success": lambda: decorators.FailureIsSuccess(name, child),
        "force_failure": lambda: decorators.SuccessIsFailure(name, child),
        "subtree": lambda: decorators.PassThrough(name, child),
    }
    return makers[spec.kind]()


def build(spec: NodeSpec, substitute: Substitute | None = None) -> py_trees.behaviour.Behaviour:
    """Build the behaviour for ``spec`` and its children; ``substitute`` may replace any node."""
    node = substitute(spec) if substitute else None
    if node is None:
        if spec.leaf is not None:
            node = spec.leaf.cls(spec.name, params=spec.params, bindings=spec.bindings, path=spec.path)
        else:
            children = [build(child, substitute) for child in spec.children]
            if KINDS[spec.kind].family == COMPOSITE:
                node = _composite(spec, children)
            else:
                node = _decorator(spec, children[0])
    node.trace_path = spec.path
    return node
