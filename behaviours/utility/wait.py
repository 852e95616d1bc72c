"""``wait {seconds: S}``: RUNNING until S seconds of the runtime's clock have passed."""

from dataclasses import dataclass

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class WaitParams:
    seconds: float
    """How long to wait, on the runtime's clock (simulated time with a simulated robot)."""


@register_leaf("wait")
class Wait(Leaf):
    """Waits on the runtime's clock, never on the wall clock.

    Returns: SUCCESS on the first tick at which the clock is at least ``seconds`` past the tick the
    leaf started on; RUNNING before that.
    """

    Params = WaitParams

    def initialise(self) -> None:
        self._started = self.now

    def update(self) -> Status:
        # A small tolerance, so that 0.2 s at 25 Hz ends on tick 5 whatever the float rounding.
        done = self.now - self._started >= self.params.seconds - 1e-9
        return Status.SUCCESS if done else Status.RUNNING
