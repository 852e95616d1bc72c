"""The detection and planning benchmarks run and report their documented figures (no speed asserted)."""

from __future__ import annotations

import json
import subprocess
import sys


def bench(name: str) -> dict:
    done = subprocess.run([sys.executable, "-m", "harvest_bt.cli", "bench", name, "--quick", "--json"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_bench_detect_scores_every_crop():
    crops = bench("detect")["crops"]
    assert set(crops) == {"strawberry", "apple", "sweet_pepper"}
    for crop, scores in crops.items():
        assert set(scores) >= {"recall", "precision", "unripe_rejection", "pos_err_median_mm", "pos_err_p95_mm"}
        assert scores["recall"] >= 0.95 and scores["precision"] >= 0.95, crop  # the quality target
        assert scores["unripe_rejection"] >= 0.95 and scores["pos_err_median_mm"] <= 5.0, crop


def test_bench_plan_reports_success_time_and_overhead_per_crop():
    crops = bench("plan")["crops"]
    assert set(crops) == {"strawberry", "apple", "sweet_pepper"}
    for crop, figures in crops.items():
        assert set(figures) >= {"success_rate", "median_ms", "p95_ms", "bare_median_ms", "overhead"}
        assert figures["queries"] > 0 and figures["success_rate"] == 1.0, crop


def test_validate_checks_the_scenario_too(tmp_path):
    scenario = tmp_path / "bad.yaml"
    scenario.write_text("scenario: bad\ncrop: strawbery\n")
    tree = tmp_path / "t.yaml"
    tree.write_text(f"tree: t\nrobot: sim_strawberry\nscenario: {scenario.name}\nroot: {{succeed: {{}}}}\n")
    done = subprocess.run([sys.executable, "-m", "harvest_bt.cli", "validate", str(tree)], capture_output=True,
                          text=True)
    assert done.returncode == 2
    assert f"{scenario}:2:7: " in done.stderr and "strawbery" in done.stderr
    assert "Traceback" not in done.stderr and "pybullet build time" not in done.stderr
