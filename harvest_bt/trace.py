"""Tick traces: JSON lines, a header, one record per tick, a settle record, a result.

Record shapes::

    {"record": "header", "tree": ..., "robot": ..., "scenario": ..., "seed": ..., "params": {...}, ...}
    {"tick": k, "t": seconds, "nodes": [[path, status], ...], "halted": [path, ...], "events": [...]}
    {"record": "settle", "t": seconds, "events": [...]}
    {"record": "result", "status": "SUCCESS", "ticks": ..., "sim_time_s": ..., "metrics": {...}, ...}

``nodes`` lists every node ticked in that tick, in the order py_trees visits them (children before
their parent); ``halted`` the nodes stopped without being ticked. Every record is flushed as it is
written, so a crash keeps every tick before it. Tick records hold no wall-clock values, so the same
inputs give a byte-identical trace. ``settle`` (simulated robots) holds the world events after the
tree ended, while released fruits landed (``deposit``, ``lost``, ``damage``); the result counts them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

import numpy as np


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (set, frozenset, tuple)):
        return list(value)
    raise TypeError(f"cannot write {type(value).__name__} to a trace")


def dumps(record: dict[str, Any]) -> str:
    return json.dumps(record, separators=(",", ":"), default=_jsonable)


class TraceWriter:
    """Writes records to a JSON-lines file (flushed per record) and/or keeps them in memory."""

    def __init__(self, path: str | Path | None = None, keep: bool = False) -> None:
        self._file: IO[str] | None = open(path, "w", encoding="utf-8") if path else None
        self.records: list[dict[str, Any]] | None = [] if keep else None

    @property
    def active(self) -> bool:
        return self._file is not None or self.records is not None

    def write(self, record: dict[str, Any]) -> None:
        if self._file is not None:
            self._file.write(dumps(record) + "\n")
            self._file.flush()
        if self.records is not None:
            # A JSON round trip, so in-memory records equal what a reader of the file would get.
            self.records.append(json.loads(dumps(record)))

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def read_trace(path: str | Path) -> list[dict[str, Any]]:
    """Every record of a trace file; a truncated last line (a crash mid-write) is dropped."""
    records = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return records
