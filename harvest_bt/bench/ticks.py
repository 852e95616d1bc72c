"""Tick cost: a 100-node tree loaded from YAML and traced, against the same tree in bare py_trees.

Both trees are ``repeat forever`` over a sequence of 9 sequences of succeed leaves (100 nodes in
all), so every node is ticked on every tick. The harvest_bt tree runs in the runtime with the trace
written to a file; the baseline is built directly with py_trees and ticked with
``BehaviourTree.tick()`` and no trace. Both are measured in the same process, alternating, and the
median of several rounds is reported, with the harvest_bt tree untraced as a third figure (the
cost of the trace itself). harvest_bt leaves skip py_trees' per-tick debug-log formatting, which
is why the traced tree can be faster than the bare one. Also: loading, validating and building a
1,000-node tree.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import py_trees

from harvest_bt.build import build
from harvest_bt.loader import load_mission
from harvest_bt.runtime import Runtime
from harvest_bt.trace import TraceWriter


def layout(nodes: int) -> list[int]:
    """Leaves per group so that repeat + sequence + groups + leaves is exactly ``nodes``."""
    groups = max(1, nodes // 11)
    leaves = nodes - 2 - groups
    return [leaves // groups + (1 if g < leaves % groups else 0) for g in range(groups)]


def tree_yaml(nodes: int) -> str:
    """``repeat forever`` over a sequence of sequences of succeed leaves, ``nodes`` nodes in all."""
    lines = ["tree: bench", "root:", "  repeat:", "    sequence:"]
    for g, leaves in enumerate(layout(nodes)):
        lines.append("      - sequence:")
        lines.extend("          - succeed: {}" for _ in range(leaves))
        lines.append(f"        name: group{g}")
    lines.append("  count: forever")
    return "\n".join(lines) + "\n"


def bare_tree(nodes: int) -> py_trees.trees.BehaviourTree:
    children = [
        py_trees.composites.Sequence(f"group{g}", memory=True,
                                     children=[py_trees.behaviours.Success(f"succeed{i}") for i in range(leaves)])
        for g, leaves in enumerate(layout(nodes))
    ]
    body = py_trees.composites.Sequence("sequence", memory=True, children=children)
    return py_trees.trees.BehaviourTree(py_trees.decorators.Repeat("repeat", body, num_success=-1))


def _ours_us(mission, ticks: int, trace_path: Path | None) -> float:
    writer = TraceWriter(trace_path)
    runtime = Runtime(mission, trace=writer, max_ticks=ticks)
    result = runtime.run()
    writer.close()
    return result.wall_s / ticks * 1e6


def _bare_us(tree: py_trees.trees.BehaviourTree, ticks: int) -> float:
    start = time.perf_counter()
    for _ in range(ticks):
        tree.tick()
    return (time.perf_counter() - start) / ticks * 1e6


def run(quick: bool = False) -> dict:
    ticks, rounds = (200, 3) if quick else (2000, 7)
    with tempfile.TemporaryDirectory() as tmp:
        tree_file = Path(tmp) / "bench100.yaml"
        tree_file.write_text(tree_yaml(100), encoding="utf-8")
        mission = load_mission(tree_file)
        bare = bare_tree(100)
        ours, untraced, base = [], [], []
        for _ in range(rounds):
            ours.append(_ours_us(mission, ticks, Path(tmp) / "trace.jsonl"))
            untraced.append(_ours_us(mission, ticks, None))
            base.append(_bare_us(bare, ticks))
        big = Path(tmp) / "bench1000.yaml"
        big.write_text(tree_yaml(1000), encoding="utf-8")
        load_ms = []
        for _ in range(3 if quick else 5):
            start = time.perf_counter()
            build(load_mission(big).root)
            load_ms.append((time.perf_counter() - start) * 1e3)
        big_nodes = load_mission(big).node_count()
    us, baseline = statistics.median(ours), statistics.median(base)
    return {"nodes": mission.node_count(), "us_per_tick": round(us, 1),
            "baseline_us_per_tick": round(baseline, 1), "ratio": round(us / baseline, 3),
            "untraced_us_per_tick": round(statistics.median(untraced), 1),
            "load_1000_ms": round(statistics.median(load_ms), 1), "load_nodes": big_nodes,
            "ticks": ticks, "rounds": rounds}
