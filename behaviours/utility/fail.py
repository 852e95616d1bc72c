"""``fail``: returns FAILURE on every tick."""

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@register_leaf("fail")
class Fail(Leaf):
    """Always FAILURE.

    Returns: FAILURE on every tick.
    """

    def update(self) -> Status:
        return Status.FAILURE
