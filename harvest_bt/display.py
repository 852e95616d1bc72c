"""Text views of trees and traces: ``harvest-bt show`` and ``harvest-bt trace``."""

from __future__ import annotations

import fnmatch
from collections.abc import Iterator
from typing import Any

import py_trees

from harvest_bt.build import build
from harvest_bt.loader import Mission, NodeSpec

FORMATS = ("ascii", "unicode", "dot", "mermaid")


def show(mission: Mission, fmt: str) -> str:
    """The mission's tree as ascii or unicode art, Graphviz dot, or a Mermaid flowchart."""
    if fmt == "mermaid":
        return mermaid(mission.root)
    root = build(mission.root)
    if fmt == "dot":
        return py_trees.display.dot_tree(root).to_string()
    if fmt == "unicode":
        return py_trees.display.unicode_tree(root)
    return py_trees.display.ascii_tree(root)


def _label(node: NodeSpec) -> str:
    if node.leaf is None:
        extra = ", ".join(f"{k}={v}" for k, v in node.attrs.items())
        base = node.kind if node.name == node.kind else f"{node.name}: {node.kind}"
        return f"{base} ({extra})" if extra else base
    return node.name if node.name == node.kind else f"{node.name} [{node.kind}]"


def mermaid(root: NodeSpec) -> str:
    """A Mermaid ``flowchart TD``: composites and decorators as rounded boxes, leaves as boxes."""
    lines = ["flowchart TD"]
    ids: dict[int, str] = {}
    for index, node in enumerate(root.walk()):
        ids[id(node)] = f"n{index}"
        text = _label(node).replace('"', "'")
        shape = f'["{text}"]' if node.leaf is not None else f'("{text}")'
        lines.append(f"    n{index}{shape}")
    for node in root.walk():
        for child in node.children:
            lines.append(f"    {ids[id(node)]} --> {ids[id(child)]}")
    return "\n".join(lines)


def _fields(record: dict[str, Any], skip: tuple[str, ...]) -> str:
    return " ".join(f"{k}={v}" for k, v in record.items() if k not in skip)


def format_trace(records: list[dict[str, Any]], node_glob: str | None = None) -> Iterator[str]:
    """Readable lines for a trace; ``node_glob`` keeps only matching node paths and their events."""

    def keep(path: str) -> bool:
        return node_glob is None or fnmatch.fnmatchcase(path, node_glob)

    for record in records:
        kind = record.get("record")
        if kind == "header":
            yield (f"tree {record['tree']}  robot {record.get('robot')}  scenario {record.get('scenario')}  "
                   f"seed {record.get('seed')}  {record.get('tick_hz')} Hz")
        elif kind == "settle":
            events = [e for e in record["events"] if keep(e.get("node", ""))]
            if events:
                yield f"settle       t={record['t']:9.3f} s  (after the tree ended)"
                yield from _event_lines(events)
        elif kind == "result":
            yield f"result {record['status']}  " + _fields(record, ("record", "status"))
        elif "tick" in record:
            yield from _format_tick(record, keep)


def _format_tick(record: dict[str, Any], keep: Any) -> Iterator[str]:
    nodes = [(p, s) for p, s in record["nodes"] if keep(p)]
    halted = [p for p in record["halted"] if keep(p)]
    events = [e for e in record["events"] if keep(e.get("node", ""))]
    if not (nodes or halted or events):
        return
    yield f"tick {record['tick']:5d}  t={record['t']:9.3f} s"
    for path, status in nodes:
        yield f"    {status:<8} {path}"
    for path in halted:
        yield f"    {'HALTED':<8} {path}"
    yield from _event_lines(events)


def _event_lines(events: list[dict[str, Any]]) -> Iterator[str]:
    for event in events:
        yield f"    * {event['event']:<10} {event.get('node', '')}  " + _fields(event, ("event", "node"))
