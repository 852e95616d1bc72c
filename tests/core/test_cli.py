"""The harvest-bt command line: outputs, exit codes, campaign and benchmark shapes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile

import jsonschema
import yaml

from tests.conftest import REPO

FIRST_TREE = REPO / "examples" / "first_tree.yaml"


def harvest_bt(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "harvest_bt.cli", *args], capture_output=True, text=True)


def test_run_json_last_line_and_exit_codes(write_tree):
    done = harvest_bt("run", str(FIRST_TREE), "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["status"] == "SUCCESS" and summary["ticks"] == 18 and summary["sim_time_s"] == 0.68
    assert summary["wall_s"] >= 0
    failing = write_tree("tree: t\nroot: {fail: {}}\n")
    assert harvest_bt("run", str(failing)).returncode == 1
    endless = write_tree("tree: t\nroot: {running: {ticks: 100}}\n")
    done = harvest_bt("run", str(endless), "--max-ticks", "10", "--json")
    assert done.returncode == 1
    assert json.loads(done.stdout.splitlines()[-1])["status"] == "UNFINISHED"


def test_tick_hz_sets_the_clock(write_tree):
    tree = write_tree("tree: t\nroot: {wait: {seconds: 1.0}}\n")
    summary = json.loads(harvest_bt("run", str(tree), "--tick-hz", "10", "--json").stdout.splitlines()[-1])
    assert summary["ticks"] == 11 and summary["sim_time_s"] == 1.0


def test_show_formats():
    unicode_tree = harvest_bt("show", str(FIRST_TREE)).stdout
    assert "look_again" in unicode_tree and "finish" in unicode_tree
    assert "look_again" in harvest_bt("show", str(FIRST_TREE), "--format", "ascii").stdout
    dot = harvest_bt("show", str(FIRST_TREE), "--format", "dot").stdout
    assert dot.startswith("digraph") and "look_again" in dot
    mermaid = harvest_bt("show", str(FIRST_TREE), "--format", "mermaid").stdout.splitlines()
    assert mermaid[0] == "flowchart TD"
    assert '    n1("look_again: retry (attempts=3)")' in mermaid
    assert "    n0 --> n1" in mermaid


def test_trace_command_filters_by_node(tmp_path):
    trace = tmp_path / "first.jsonl"
    assert harvest_bt("run", str(FIRST_TREE), "--trace", str(trace)).returncode == 0
    lines = harvest_bt("trace", str(trace), "--node", "*/finish*").stdout.splitlines()
    assert lines[0].startswith("tree first_tree")
    assert "    SUCCESS  selector/finish/set" in lines
    assert not any("look_again" in line for line in lines)
    assert lines[-1].startswith("result SUCCESS")


def test_leaves_lists_params_and_ports():
    rows = {row["name"]: row for row in json.loads(harvest_bt("leaves", "--json").stdout)}
    assert {"succeed", "fail", "running", "wait", "set", "check", "log", "count_up"} <= set(rows)
    assert rows["wait"]["params"] == [{"name": "seconds", "type": "float", "required": True, "default": None}]
    assert rows["count_up"]["ports"][0]["direction"] == "inout"
    assert "count_up" in harvest_bt("leaves").stdout


def test_schema_accepts_valid_trees_and_rejects_bad_ones():
    schema = json.loads(harvest_bt("schema").stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in [FIRST_TREE, REPO / "examples" / "custom_leaf" / "count_to_three.yaml",
                 *sorted((REPO / "trees").glob("*.yaml"))]:
        errors = list(validator.iter_errors(yaml.safe_load(path.read_text())))
        assert not errors, (path, errors[0].message)
    assert list(validator.iter_errors({"tree": "t", "root": {"wait": {"secnds": 1}}}))
    assert list(validator.iter_errors({"tree": "t", "root": {"sequence": []}}))


def test_campaign_summary_and_rows(tmp_path):
    out = tmp_path / "campaign"
    done = harvest_bt("campaign", str(FIRST_TREE), "--episodes", "4", "--workers", "2", "--seed-start", "10",
                      "--out", str(out), "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.splitlines()[-1])
    assert summary["episodes"] == 4 and summary["success_rate"] == 1.0
    assert summary["ci95"][1] == 1.0 and 0.4 < summary["ci95"][0] < 0.6
    assert summary["metrics"]["ticks"] == {"mean": 18.0, "median": 18.0, "p95": 18.0, "sum": 72.0}
    rows = (out / "episodes.csv").read_text().splitlines()
    assert rows[0].startswith("episode,seed,status,ticks,sim_time_s,wall_s,reason")
    assert [row.split(",")[1] for row in rows[1:]] == ["10", "11", "12", "13"]
    assert json.loads((out / "summary.json").read_text())["episodes"] == 4


def test_campaign_counts_failure_reasons(write_tree):
    tree = write_tree("tree: t\nroot:\n  sequence: [succeed: {}, fail: {}]\n")
    summary = json.loads(harvest_bt("campaign", str(tree), "--episodes", "3", "--json").stdout.splitlines()[-1])
    assert summary["success_rate"] == 0.0
    assert summary["failures"] == {"FAILURE: sequence/fail failed": 3}


def test_bench_ticks_reports_its_figures():
    done = harvest_bt("bench", "ticks", "--quick", "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    assert result["nodes"] == 100 and result["load_nodes"] == 1000
    assert set(result) >= {"us_per_tick", "baseline_us_per_tick", "ratio", "load_1000_ms"}
    assert harvest_bt("bench", "nonsense").returncode == 2


def test_examples_run():
    for tree in (FIRST_TREE, REPO / "examples" / "custom_leaf" / "count_to_three.yaml"):
        done = harvest_bt("run", str(tree))
        assert done.returncode == 0, (tree, done.stdout, done.stderr)
        assert done.stdout.startswith("SUCCESS")


def test_unknown_tree_name_is_an_error():
    done = harvest_bt("run", "strawbery")
    assert done.returncode == 2
    assert "no tree 'strawbery'" in done.stderr and "Traceback" not in done.stderr


def test_the_wheel_ships_trees_profiles_and_scenarios_under_namespaced_names(tmp_path):
    # without compiling the step modules: what this checks is the files and their names
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps",
                           "-q", "-w", str(tmp_path)], capture_output=True, text=True,
                          env={**os.environ, "HARVEST_BT_PURE_PYTHON": "1"})
    assert done.returncode == 0, done.stderr
    (wheel,) = tmp_path.glob("harvest_bt-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert {"harvest_bt/trees/strawberry.yaml", "harvest_bt/robots/sim_strawberry.yaml",
            "harvest_bt/sim/scenarios/strawberry_standard.yaml", "harvest_bt/behaviours/detect/detect.py"} <= set(names)
    assert {name.split("/")[0] for name in names} == {"harvest_bt", "-".join(wheel.name.split("-")[:2]) + ".dist-info"}
