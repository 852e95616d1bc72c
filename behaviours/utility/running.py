"""``running {ticks: N}``: RUNNING for N ticks, then SUCCESS."""

from dataclasses import dataclass

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class RunningParams:
    ticks: int = 1
    """How many ticks to stay RUNNING after the leaf starts."""


@register_leaf("running")
class Running(Leaf):
    """RUNNING on its first N ticks after it starts, SUCCESS on the next.

    Returns: RUNNING on ticks 1..N of a run, then SUCCESS; a new run starts after SUCCESS or a halt.
    """

    Params = RunningParams

    def initialise(self) -> None:
        self._ticked = 0

    def update(self) -> Status:
        self._ticked += 1
        return Status.RUNNING if self._ticked <= self.params.ticks else Status.SUCCESS
