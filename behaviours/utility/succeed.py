"""``succeed``: returns SUCCESS on every tick."""

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@register_leaf("succeed")
class Succeed(Leaf):
    """Always SUCCESS. Useful as a placeholder and in tests.

    Returns: SUCCESS on every tick.
    """

    def update(self) -> Status:
        return Status.SUCCESS
