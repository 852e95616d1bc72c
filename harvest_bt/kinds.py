"""The node kinds of the tree format besides leaves: composites, decorators and ``subtree``.

One table, read by the loader (what a node may contain and which attributes it takes), the builder
(which py_trees class it becomes) and the JSON Schema generator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

COMPOSITE = "composite"
DECORATOR = "decorator"
SUBTREE = "subtree"


@dataclass(frozen=True)
class Attribute:
    """A node attribute beside the kind key, e.g. ``attempts: 3`` on ``retry``."""

    name: str
    type: Any
    description: str
    required: bool = True


@dataclass(frozen=True)
class Kind:
    name: str
    family: str
    description: str
    attributes: tuple[Attribute, ...] = field(default_factory=tuple)


_POLICY = Attribute("policy", Literal["all", "one"],
                    "all: succeed once every child has succeeded; one: succeed when one child succeeds")

KINDS: dict[str, Kind] = {
    k.name: k
    for k in (
        Kind("sequence", COMPOSITE, "children in order; resumes at the RUNNING child (memory)"),
        Kind("selector", COMPOSITE, "first child that does not fail; resumes at the RUNNING child (memory)"),
        Kind("reactive_sequence", COMPOSITE, "children in order, re-evaluated from the first every tick"),
        Kind("reactive_selector", COMPOSITE, "priorities re-evaluated from the first child every tick"),
        Kind("parallel", COMPOSITE, "ticks every child each tick", (_POLICY,)),
        Kind("retry", DECORATOR, "runs the child again after a FAILURE; fails after `attempts` failures",
             (Attribute("attempts", int, "how many failures end the retry"),)),
        Kind("repeat", DECORATOR, "runs the child again after SUCCESS, `count` times or forever",
             (Attribute("count", int | Literal["forever"], "successes to complete, or 'forever'"),)),
        Kind("timeout", DECORATOR, "fails the child once `seconds` have passed on the runtime's clock",
             (Attribute("seconds", float, "time limit, on the runtime's clock"),)),
        Kind("invert", DECORATOR, "SUCCESS becomes FAILURE and FAILURE becomes SUCCESS"),
        Kind("force_success", DECORATOR, "FAILURE becomes SUCCESS"),
        Kind("force_failure", DECORATOR, "SUCCESS becomes FAILURE"),
        Kind(SUBTREE, SUBTREE, "a named subtree of this file or an included one",
             (Attribute("params", dict[str, Any], "values for the subtree's parameters", required=False),)),
    )
}

NAME_ATTRIBUTE = Attribute("name", str, "the node's name in paths and traces", required=False)
ATTRIBUTE_NAMES = frozenset({"name"} | {a.name for k in KINDS.values() for a in k.attributes})
