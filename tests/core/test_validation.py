"""Every validation error, reported before the first tick with its exact FILE:LINE:COL."""

from __future__ import annotations

import subprocess
import sys

import pytest

from harvest_bt.errors import ConfigError
from harvest_bt.loader import load_mission

CASES = {
    "yaml_syntax": ("tree: t\nroot:\n  sequence: [succeed: {}\n", "4:1", "YAML syntax error"),
    "no_kind_key": ("tree: t\nroot:\n  name: lonely\n", "3:3", "a node needs one kind key"),
    "two_kind_keys": ("tree: t\nroot:\n  sequence: [succeed: {}]\n  selector: [fail: {}]\n", "4:3",
                      "a node has exactly one kind key, found 2: 'sequence', 'selector'"),
    "unknown_kind": ("tree: t\nroot:\n  sequense: [succeed: {}]\n", "3:3",
                     "unknown node kind 'sequense' (did you mean 'sequence'?)"),
    "unknown_leaf_param": ("tree: t\nroot:\n  wait: {secnds: 1}\n", "3:10",
                           "unknown parameter 'secnds' for leaf 'wait' (did you mean 'seconds'?)"),
    "missing_leaf_param": ("tree: t\nroot:\n  wait: {}\n", "3:3", "leaf 'wait' is missing parameter 'seconds' (float)"),
    "mistyped_leaf_param": ("tree: t\nroot:\n  running: {ticks: two}\n", "3:20",
                            "parameter 'ticks' of 'running': expected int, got str 'two'"),
    "decorator_two_children": ("tree: t\nroot:\n  invert:\n    - succeed: {}\n    - fail: {}\n", "4:5",
                               "decorator 'invert' needs exactly one child, got 2"),
    "decorator_no_child": ("tree: t\nroot:\n  invert:\n", "3:10", "decorator 'invert' needs exactly one child, got none"),
    "empty_composite": ("tree: t\nroot:\n  sequence: []\n", "3:13", "'sequence' has no children"),
    "unknown_subtree": ("tree: t\nsubtrees:\n  grasp: {root: {succeed: {}}}\nroot:\n  subtree: grap\n", "5:12",
                        "unknown subtree 'grap' (did you mean 'grasp'?)"),
    "undefined_param": ("tree: t\nparams: {n: 1}\nroot:\n  running: {ticks: $m}\n", "4:20",
                        "undefined parameter '$m' (the tree defines: n)"),
    "unread_blackboard": ("tree: t\nroot:\n  check: {key: targets, equals: 1}\n", "3:3",
                          "blackboard entry 'targets' is read by 'check' but no leaf writes it"),
    "missing_attribute": ("tree: t\nroot:\n  retry: {fail: {}}\n", "3:3", "'retry' needs the attribute 'attempts'"),
    "wrong_attribute": ("tree: t\nroot:\n  sequence: [succeed: {}]\n  attempts: 2\n", "4:3",
                        "attribute 'attempts' is not allowed on 'sequence' (allowed: name)"),
    "bad_policy": ("tree: t\nroot:\n  parallel: [succeed: {}]\n  policy: any\n", "4:11",
                   "attribute 'policy': expected one of 'all' | 'one', got str 'any'"),
    "negative_seconds": ("tree: t\nroot:\n  timeout: {succeed: {}}\n  seconds: -1\n", "4:12",
                         "attribute 'seconds' must be positive"),
    "unknown_top_key": ("tree: t\nrobots: x\nroot: {succeed: {}}\n", "2:1",
                        "unknown key 'robots' in a tree file (did you mean 'robot'?)"),
    "missing_root": ("tree: t\n", "1:1", "missing required key 'root'"),
    "python_tag": ("tree: !!python/object:os.system t\nroot: {succeed: {}}\n", "1:7", "YAML syntax error"),
    "duplicate_key": ("tree: t\ntree: u\nroot: {succeed: {}}\n", "2:1", "duplicate key 'tree'"),
    "subtree_unknown_param": ("tree: t\nsubtrees:\n  s: {params: {a: 1}, root: {succeed: {}}}\n"
                              "root:\n  subtree: s\n  params: {b: 2}\n", "6:12", "subtree 's' has no parameter 'b'"),
    "subtree_recursion": ("tree: t\nsubtrees:\n  s: {root: {subtree: s}}\nroot: {subtree: s}\n", "3:23",
                          "subtree 's' uses itself: s -> s"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_error_has_exact_location(name, write_tree):
    text, where, message = CASES[name]
    path = write_tree(text)
    with pytest.raises(ConfigError) as info:
        load_mission(path)
    rendered = [str(p) for p in info.value.problems]
    assert any(line.startswith(f"{path}:{where}: ") and message in line for line in rendered), rendered


def test_every_problem_is_reported_in_one_pass(write_tree):
    path = write_tree("""tree: t
root:
  sequence:
    - sequense: [succeed: {}]
    - wait: {secnds: 1}
    - running: {ticks: $missing}
""")
    with pytest.raises(ConfigError) as info:
        load_mission(path)
    lines = [p.location.line for p in info.value.problems]
    assert lines == [4, 5, 5, 6]  # unknown kind; unknown param and missing 'seconds'; undefined $missing


def test_include_missing_and_cycle(write_tree):
    write_tree("include: [b.yaml]\nsubtrees: {x: {root: {succeed: {}}}}\n", "a.yaml")
    write_tree("include: [a.yaml]\n", "b.yaml")
    main = write_tree("tree: t\ninclude: [a.yaml, nowhere.yaml]\nroot: {subtree: x}\n")
    with pytest.raises(ConfigError) as info:
        load_mission(main)
    rendered = "\n".join(str(p) for p in info.value.problems)
    assert f"{main}:2:19: included file not found" in rendered
    assert "b.yaml:1:11: include cycle: tree.yaml -> a.yaml -> b.yaml -> a.yaml" in rendered


def test_include_resolves_relative_to_the_including_file(write_tree):
    write_tree("subtrees:\n  grasp: {params: {n: 1}, root: {running: {ticks: $n}}}\n", "common/grasping.yaml")
    main = write_tree("tree: t\ninclude: [common/grasping.yaml]\nroot:\n  subtree: grasp\n  params: {n: 2}\n",
                      "missions/m.yaml")
    (main.parent / "common").mkdir()
    (main.parent / "common" / "grasping.yaml").write_text(
        (main.parent.parent / "common" / "grasping.yaml").read_text())
    mission = load_mission(main)
    assert mission.root.children[0].params.ticks == 2


def test_bad_set_values(write_tree):
    path = write_tree("tree: t\nparams:\n  force_ref: 6.0\nroot: {succeed: {}}\n")
    with pytest.raises(ConfigError) as info:
        load_mission(path, {"force_ref": "strong", "forse_ref": "5"})
    rendered = [str(p) for p in info.value.problems]
    assert f"{path}:2:1: --set forse_ref=5: the tree has no parameter 'forse_ref' (did you mean 'force_ref'?)" \
        in rendered[0]
    assert rendered[1].startswith(f"{path}:3:14: --set force_ref=strong: expected float, got str 'strong'")
    assert load_mission(path, {"force_ref": "5"}).params["force_ref"] == 5.0


def test_cli_validate_prints_locations_and_exits_2_without_traceback(write_tree):
    path = write_tree("tree: t\nroot:\n  sequense: [succeed: {}]\n")
    done = subprocess.run([sys.executable, "-m", "harvest_bt.cli", "validate", str(path)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip() == f"{path}:3:3: unknown node kind 'sequense' (did you mean 'sequence'?)"
    assert "Traceback" not in done.stderr


def test_cli_run_rejects_bad_set_with_exit_2(write_tree):
    path = write_tree("tree: t\nparams: {n: 1}\nroot: {running: {ticks: $n}}\n")
    done = subprocess.run([sys.executable, "-m", "harvest_bt.cli", "run", str(path), "--set", "n=1.5"],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert "--set n=1.5: expected int, got float 1.5" in done.stderr
    assert "Traceback" not in done.stderr
