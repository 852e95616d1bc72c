"""``check {key, equals}``: compares a blackboard entry with a value."""

from dataclasses import dataclass
from typing import Any

from py_trees.common import Access, Status

from harvest_bt.behaviours.utility.set_entry import plain_key
from harvest_bt.leaf import Leaf
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class CheckParams:
    key: str
    """The blackboard entry to read (``done`` or ``"{done}"``)."""
    equals: Any = None
    """The value it must equal."""


@register_leaf("check")
class Check(Leaf):
    """Compares the blackboard entry ``key`` with ``equals``.

    Returns: SUCCESS if the entry exists and equals the value, else FAILURE (an entry that was never
    written is FAILURE, not an error).
    """

    Params = CheckParams

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self._key = plain_key(self.params.key)
        self._bb.register_key(key=self._key, access=Access.READ)

    @classmethod
    def blackboard_keys(cls, params: Any, bindings: dict) -> list:
        return [(plain_key(params.key), "in")]

    def update(self) -> Status:
        if self._bb.exists(self._key) and self._bb.get(self._key) == self.params.equals:
            return Status.SUCCESS
        return Status.FAILURE
