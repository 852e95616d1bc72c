"""``give_up {reason}``: fail with a stated reason (after a bounded retry ran out, say)."""

from __future__ import annotations

from dataclasses import dataclass

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class GiveUpParams:
    reason: str
    """What went wrong, as ``skip_target`` and the result's failure counts will report it."""


@register_leaf("give_up")
class GiveUp(Leaf):
    """Fails with ``reason``, which becomes the run's latest failure reason.

    Returns: FAILURE on every tick.
    """

    Params = GiveUpParams

    def update(self) -> Status:
        return self.failed(self.params.reason, named=False)
