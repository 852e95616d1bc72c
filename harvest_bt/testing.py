"""Test a mission tick by tick: run it with scripted substitutions, then assert on its trace.

    from harvest_bt.testing import run_tree
    trace = run_tree("trees/strawberry.yaml", substitute={"*/plan_approach": ["RUNNING", "SUCCESS"]})
    assert trace.first_tick("root/harvest/grasp", "SUCCESS") == 42
    trace.assert_event_order(["criteria", "detach", "deposit"])

Substitution rules work like BehaviorTree.CPP's: every node whose path matches a glob is replaced by
a scripted leaf of the same name that returns the listed statuses, one per tick (the last one
repeats). ``assert_golden`` compares a trace with a committed file and rewrites it when the
environment variable ``HARVEST_BT_REGEN_GOLDEN=1`` is set (then review the diff).
"""

from __future__ import annotations

import fnmatch
import gzip
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from py_trees.common import Status

from harvest_bt.build import Substitute
from harvest_bt.episode import EpisodeConfig, run_episode
from harvest_bt.leaf import Leaf
from harvest_bt.loader import NodeSpec
from harvest_bt.runtime import DEFAULT_MAX_TICKS
from harvest_bt.trace import dumps, read_trace

REGEN_ENV = "HARVEST_BT_REGEN_GOLDEN"
_UNSTABLE_HEADER_KEYS = ("versions", "file")  # differ between machines, not between runs


class Scripted(Leaf):
    """A stand-in leaf that returns a scripted list of statuses, one per tick (the last repeats)."""

    def __init__(self, name: str, statuses: list[Status], path: str) -> None:
        super().__init__(name, path=path)
        self.script = statuses
        self.calls = 0

    def update(self) -> Status:
        status = self.script[min(self.calls, len(self.script) - 1)]
        self.calls += 1
        return status


def substitutions(rules: dict[str, Iterable[str | Status]]) -> Substitute:
    """A builder hook replacing the nodes whose paths match each glob by a Scripted leaf."""
    compiled = [(glob, [s if isinstance(s, Status) else Status(s.upper()) for s in statuses])
                for glob, statuses in rules.items()]
    for glob, statuses in compiled:
        if not statuses:
            raise ValueError(f"substitution '{glob}' needs at least one status")

    def substitute(spec: NodeSpec) -> Scripted | None:
        for glob, statuses in compiled:
            if fnmatch.fnmatchcase(spec.path, glob):
                return Scripted(spec.name, statuses, spec.path)
        return None

    return substitute


class Trace:
    """The records of one run, with queries and assertions by node path."""

    def __init__(self, records: list[dict[str, Any]]) -> None:
        self.records = records
        self.header = next((r for r in records if r.get("record") == "header"), {})
        self.result = next((r for r in records if r.get("record") == "result"), None)
        self.ticks = [r for r in records if "tick" in r]

    @classmethod
    def read(cls, path: str | Path) -> Trace:
        return cls(read_trace(path))

    @property
    def status(self) -> str | None:
        return self.result["status"] if self.result else None

    def statuses(self, path: str) -> list[str | None]:
        """The status ``path`` returned on each tick (None where it was not ticked)."""
        return [dict(map(tuple, r["nodes"])).get(path) for r in self.ticks]

    def first_tick(self, path: str, status: str) -> int | None:
        """The first tick on which ``path`` returned ``status``."""
        for record in self.ticks:
            if [path, status] in record["nodes"]:
                return record["tick"]
        return None

    def halted(self, path: str) -> list[int]:
        return [r["tick"] for r in self.ticks if path in r["halted"]]

    def events(self, name: str | None = None, node_glob: str | None = None) -> list[dict[str, Any]]:
        """Every event (with its ``tick``), optionally only of one name and of matching nodes."""
        out = []
        for record in self.ticks:
            for event in record["events"]:
                if (name is None or event["event"] == name) and \
                        (node_glob is None or fnmatch.fnmatchcase(event.get("node", ""), node_glob)):
                    out.append({"tick": record["tick"], **event})
        return out

    def assert_statuses(self, path: str, expected: list[str | None]) -> None:
        actual = self.statuses(path)[: len(expected)]
        if actual != expected:
            raise AssertionError(f"{path}: expected statuses {expected}, got {actual}")

    def assert_event_order(self, names: list[str]) -> None:
        """The events named occur in this order (other events may come between them)."""
        seen = iter(e["event"] for e in self.events())
        for name in names:
            if not any(event == name for event in seen):
                raise AssertionError(f"events {names} not in order; got {[e['event'] for e in self.events()]}")


def run_tree(tree: str | Path, *, ticks: int | None = None, substitute: dict[str, Iterable[str]] | None = None,
             sets: dict[str, Any] | None = None, robot: str | None = None, scenario: str | None = None,
             seed: int = 0, trace_file: str | Path | None = None,
             setup_robot: Callable[[Any], None] | None = None) -> Trace:
    """Load and run a tree (a path, a packaged name, or YAML text) and return its trace.

    ``sets`` override mission parameters (and ``scenario.KEY`` scenario values); ``setup_robot``
    is called with the built robot before the first tick, to change its world for a test.
    """
    text_source = isinstance(tree, str) and "\n" in tree
    with tempfile.TemporaryDirectory() as tmp:
        if text_source:
            path = Path(tmp) / "tree.yaml"
            path.write_text(tree, encoding="utf-8")
            tree = str(path)
        config = EpisodeConfig(tree=str(tree), robot=robot, scenario=scenario, seed=seed,
                               sets=tuple(f"{k}={json.dumps(v)}" for k, v in (sets or {}).items()),
                               trace=str(trace_file) if trace_file else None,
                               max_ticks=ticks or DEFAULT_MAX_TICKS)
        _, records = run_episode(config, substitutions(substitute) if substitute else None, keep_trace=True,
                                 setup_robot=setup_robot)
    return Trace(records or [])


def _stable(records: list[dict[str, Any]]) -> str:
    lines = []
    for record in records:
        if record.get("record") == "header":
            record = {k: v for k, v in record.items() if k not in _UNSTABLE_HEADER_KEYS}
        lines.append(dumps(record))
    return "\n".join(lines) + "\n"


def assert_golden(trace: Trace, golden: str | Path) -> None:
    """Compare with a committed golden trace; ``HARVEST_BT_REGEN_GOLDEN=1`` rewrites it instead.

    A ``.gz`` golden file is stored gzip-compressed (with a fixed timestamp, so regenerating an
    unchanged trace gives the same bytes): a mission's trace is large and very repetitive.
    """
    golden = Path(golden)
    text = _stable(trace.records)
    if os.environ.get(REGEN_ENV) == "1":
        golden.parent.mkdir(parents=True, exist_ok=True)
        data = text.encode("utf-8")
        golden.write_bytes(gzip.compress(data, mtime=0) if golden.suffix == ".gz" else data)
        return
    if not golden.is_file():
        raise AssertionError(f"no golden trace {golden}: run with {REGEN_ENV}=1 to create it, then review it")
    data = golden.read_bytes()
    expected = (gzip.decompress(data) if golden.suffix == ".gz" else data).decode("utf-8")
    if text != expected:
        for number, (got, want) in enumerate(zip(text.splitlines(), expected.splitlines()), start=1):
            if got != want:
                raise AssertionError(f"{golden}:{number}: trace differs\n  expected {want[:500]}\n  got      {got[:500]}")
        raise AssertionError(f"{golden}: trace has {len(text.splitlines())} lines, expected "
                             f"{len(expected.splitlines())}")
