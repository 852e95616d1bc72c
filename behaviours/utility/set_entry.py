"""``set {key, value}``: writes a blackboard entry."""

from dataclasses import dataclass
from typing import Any

from py_trees.common import Access, Status

from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


def plain_key(key: str) -> str:
    """``"{done}"`` and ``"done"`` both name the entry ``/done``."""
    key = key[1:-1] if key.startswith("{") and key.endswith("}") else key
    return key if key.startswith("/") else "/" + key


@dataclass(frozen=True)
class SetParams:
    key: str
    """The blackboard entry to write (``done`` or ``"{done}"``)."""
    value: Any = None
    """The value to write (any YAML value)."""


@register_leaf("set")
class SetEntry(Leaf):
    """Writes ``value`` to the blackboard entry ``key``.

    Returns: SUCCESS on every tick, after writing.
    """

    Params = SetParams

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self._key = plain_key(self.params.key)
        self._bb.register_key(key=self._key, access=Access.WRITE)

    @classmethod
    def blackboard_keys(cls, params: Any, bindings: dict) -> list:
        return [(plain_key(params.key), "out")]

    def update(self) -> Status:
        self._bb.set(self._key, self.params.value, overwrite=True)
        return Status.SUCCESS
