"""``log {message}``: emits a ``log`` event into the trace."""

from dataclasses import dataclass

from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class LogParams:
    message: str
    """The text of the event."""


@register_leaf("log")
class Log(Leaf):
    """Emits ``{"event": "log", "message": ...}`` in this tick's trace record.

    Returns: SUCCESS on every tick.
    """

    Params = LogParams

    def update(self) -> Status:
        self.emit("log", message=self.params.message)
        return Status.SUCCESS
