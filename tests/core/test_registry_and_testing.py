"""The leaf registry, entry-point leaves, ports, and the harvest_bt.testing helpers."""

from __future__ import annotations

import pytest

from harvest_bt.errors import ConfigError
from harvest_bt.leaf import Leaf
from harvest_bt.loader import load_mission
from harvest_bt.registry import REGISTRY, RegistrationError, Registry
from harvest_bt.testing import Trace, assert_golden, run_tree


class _One(Leaf):
    """A leaf for registry tests."""


class _Two(Leaf):
    """Another leaf for registry tests."""


def test_duplicate_leaf_names_are_an_error():
    registry = Registry()
    registry.register("dup", _One)
    with pytest.raises(RegistrationError, match="leaf 'dup' is registered twice"):
        registry.register("dup", _Two)


def test_reserved_and_bad_names_are_rejected():
    with pytest.raises(RegistrationError, match="reserved"):
        Registry().register("attempts", _One)
    with pytest.raises(RegistrationError, match="not a harvest_bt Leaf"):
        Registry().register("thing", object)  # type: ignore[arg-type]


def test_entry_point_leaf_is_registered_and_checked(write_tree):
    spec = REGISTRY.get("count_up")
    assert spec is not None and spec.origin.startswith("entry point harvest_bt_example_leaf")
    bad = write_tree("tree: t\nroot:\n  count_up: {step: 0, counter: 5}\n")
    with pytest.raises(ConfigError) as info:
        load_mission(bad)
    assert [str(p).split(": ", 1)[1] for p in info.value.problems] == [
        "port 'counter' of 'count_up' is an output: bind it to a blackboard entry like '{counter}'"]
    zero = write_tree("tree: t\nroot:\n  count_up: {step: 0, counter: '{n}'}\n", "zero.yaml")
    with pytest.raises(ConfigError, match=r"zero.yaml:3:3: leaf 'count_up': step must be at least 1"):
        load_mission(zero)


def test_substitution_replaces_matching_nodes_with_scripted_statuses():
    trace = run_tree("""
tree: t
root:
  sequence:
    - fail: {}
      name: detect
    - succeed: {}
      name: grasp
""", substitute={"*/detect": ["RUNNING", "SUCCESS"], "sequence/gr*": ["FAILURE"]})
    trace.assert_statuses("sequence/detect", ["RUNNING", "SUCCESS"])
    trace.assert_statuses("sequence/grasp", [None, "FAILURE"])
    assert trace.status == "FAILURE"


def test_trace_queries():
    trace = run_tree("""
tree: t
root:
  sequence:
    - log: {message: one}
    - running: {ticks: 1}
    - log: {message: two}
      name: second
""")
    assert trace.first_tick("sequence/second", "SUCCESS") == 1
    assert trace.first_tick("sequence/second", "FAILURE") is None
    assert [e["message"] for e in trace.events("log")] == ["one", "two"]
    assert [e["tick"] for e in trace.events(node_glob="*/second")] == [1]
    trace.assert_event_order(["log", "log"])
    with pytest.raises(AssertionError, match="not in order"):
        trace.assert_event_order(["log", "log", "log"])
    with pytest.raises(AssertionError, match="expected statuses"):
        trace.assert_statuses("sequence/running", ["SUCCESS"])


def test_golden_trace_compare_and_regenerate(tmp_path, monkeypatch, write_tree):
    tree = write_tree("tree: t\nparams: {n: 1}\nroot: {running: {ticks: $n}}\n")
    golden = tmp_path / "golden" / "t.jsonl"
    with pytest.raises(AssertionError, match="no golden trace"):
        assert_golden(run_tree(tree), golden)
    monkeypatch.setenv("HARVEST_BT_REGEN_GOLDEN", "1")
    assert_golden(run_tree(tree), golden)
    monkeypatch.delenv("HARVEST_BT_REGEN_GOLDEN")
    assert_golden(run_tree(tree), golden)
    with pytest.raises(AssertionError, match=r"t.jsonl:1: trace differs"):
        assert_golden(run_tree(tree, sets={"n": 2}), golden)
    assert Trace.read(golden).status == "SUCCESS"
    packed = tmp_path / "golden" / "t.jsonl.gz"
    monkeypatch.setenv("HARVEST_BT_REGEN_GOLDEN", "1")
    assert_golden(run_tree(tree), packed)
    first = packed.read_bytes()
    assert_golden(run_tree(tree), packed)
    assert packed.read_bytes() == first  # regenerating the same trace gives the same bytes
    monkeypatch.delenv("HARVEST_BT_REGEN_GOLDEN")
    assert_golden(run_tree(tree), packed)
    with pytest.raises(AssertionError, match="t.jsonl.gz:1: trace differs"):
        assert_golden(run_tree(tree, sets={"n": 2}), packed)


def test_readme_example():
    from tests.conftest import REPO

    trace = run_tree(str(REPO / "examples" / "first_tree.yaml"))
    trace.assert_statuses("selector/look_again", ["RUNNING"] * 17 + ["FAILURE"])
    assert trace.first_tick("selector/finish", "SUCCESS") == 17
