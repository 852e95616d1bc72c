"""``skip_target``: give up on the current fruit, remember it, and say why."""

from __future__ import annotations

from dataclasses import dataclass

from py_trees.common import Status

from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class SkipParams:
    reason: str = ""
    """Why the fruit is skipped; empty: the reason of the latest leaf that failed."""


@register_leaf("skip_target")
class SkipTarget(Leaf):
    """Adds the target's position to ``skipped`` (so ``detect`` leaves it out from now on) and counts
    the reason under ``failures`` as ``skipped: REASON``.

    Ports:
        target (in): the fruit given up on.
        skipped (inout): positions of every fruit given up on so far.

    Returns: SUCCESS (the mission goes on with the next fruit).
    """

    Params = SkipParams
    ports = (
        Port("target", "in", dict, "the fruit given up on"),
        Port("skipped", "inout", list, "positions of the fruit given up on"),
    )

    def update(self) -> Status:
        target = self.read("target") or {}
        reason = self.params.reason or (self.ctx.last_failure if self.ctx else None) or "unknown"
        self.write("skipped", [*(self.read("skipped") or []), target.get("position")])
        if self.ctx is not None:
            self.ctx.failure(f"skipped: {reason}")
            self.ctx.count("skipped")
        self.emit("skip", position=target.get("position"), reason=reason)
        return Status.SUCCESS
