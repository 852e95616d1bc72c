"""``select_target``: take the next fruit from the detector's ordered target list."""

from __future__ import annotations

from py_trees.common import Status

from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf


@register_leaf("select_target")
class SelectTarget(Leaf):
    """Writes the first of ``targets`` (already in picking order) to ``target`` and counts the fruit
    as attempted.

    Ports:
        targets (in): ripe fruit in picking order (from ``detect``).
        target (out): the fruit to pick now.

    Returns: SUCCESS with ``target`` set; FAILURE when the list is empty.
    """

    ports = (
        Port("targets", "in", list, "ripe fruit in picking order"),
        Port("target", "out", dict, "the fruit to pick now"),
    )

    def update(self) -> Status:
        targets = self.read("targets") or []
        if not targets:
            return self.failed("no target left")
        target = targets[0]
        self.write("target", target)
        if self.ctx is not None:
            self.ctx.count("attempted")
        self.emit("target", position=target["position"], radius=target.get("radius"))
        return Status.SUCCESS
