"""``count_up {step}``: adds ``step`` to a blackboard counter, an example of a third-party leaf.

This package registers the leaf through the ``harvest_bt.leaves`` entry point in its
pyproject.toml; once it is installed, any tree can use ``count_up``.
"""

from dataclasses import dataclass

from py_trees.common import Status

from harvest_bt.leaf import Leaf, Port


@dataclass(frozen=True)
class CountUpParams:
    step: int = 1
    """How much to add on each tick."""

    def __post_init__(self) -> None:
        if self.step < 1:
            raise ValueError(f"step must be at least 1, got {self.step}")


class CountUp(Leaf):
    """Adds ``step`` to the counter (0 when it was never written).

    Ports: ``counter`` (inout, int): the blackboard entry to count in.
    Returns: SUCCESS on every tick, after counting.
    """

    Params = CountUpParams
    ports = (Port("counter", "inout", int, "the running count"),)

    def update(self) -> Status:
        self.write("counter", self.read("counter", 0) + self.params.step)
        return Status.SUCCESS
