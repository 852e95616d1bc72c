"""Seeded episodes in separate processes, and the statistics over them.

Episode i runs with seed ``seed_start + i``; each runs in its own process (pybullet state and the
py_trees blackboard are per process), so results do not depend on the number of workers.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from harvest_bt.episode import EpisodeConfig, prepare, run_prepared

BASE_COLUMNS = ("episode", "seed", "status", "ticks", "sim_time_s", "wall_s", "reason")


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate (sensible at 0 % and 100 % too)."""
    if n == 0:
        return (0.0, 1.0)
    rate = successes / n
    centre = (rate + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (round(max(0.0, centre - half), 4), round(min(1.0, centre + half), 4))


def run_one(args: tuple[int, EpisodeConfig]) -> dict[str, Any]:
    """One episode in a worker process; returns its row (no trace is kept)."""
    episode, config = args
    result, _ = run_prepared(prepare(config))
    row = {"episode": episode, "seed": config.seed, **result.summary()}
    row["reason"] = result.reason or ""
    return row


def summarise(rows: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    n = len(rows)
    successes = sum(1 for row in rows if row["status"] == "SUCCESS")
    failures: Counter = Counter()
    for row in rows:
        failures.update(row.get("failures", {}))
        if row["status"] != "SUCCESS":
            failures[f"{row['status']}: {row['reason']}" if row["reason"] else row["status"]] += 1
    metrics = {}
    for key in sorted({k for row in rows for k, v in row.items() if _numeric(v)} - {"episode", "seed", "wall_s"}):
        values = np.array([row[key] for row in rows if _numeric(row.get(key))], dtype=float)
        metrics[key] = {"mean": round(float(values.mean()), 6), "median": round(float(np.median(values)), 6),
                        "p95": round(float(np.percentile(values, 95)), 6), "sum": round(float(values.sum()), 6)}
    return {"episodes": n, "success_rate": round(successes / n, 4) if n else 0.0,
            "ci95": list(wilson_interval(successes, n)), "metrics": metrics,
            "failures": dict(sorted(failures.items())), "wall_s": round(wall_s, 3)}


def _numeric(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _progress(done: int, total: int, successes: int) -> None:
    if not sys.stderr.isatty():
        return
    width = 30
    filled = width * done // total
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} episodes, "
                     f"{successes} succeeded")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def run_campaign(config: EpisodeConfig, episodes: int, workers: int = 1, seed_start: int = 0,
                 out: str | None = None) -> dict[str, Any]:
    """Run ``episodes`` seeded episodes on ``workers`` processes; write rows to ``out`` if given."""
    prepare(config)  # bad input fails here, once, before any worker starts
    jobs = [(i, config.with_seed(seed_start + i)) for i in range(episodes)]
    start = time.perf_counter()
    rows: list[dict[str, Any]] = []
    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(max_workers=max(1, workers), mp_context=context) as pool:
        for row in pool.map(run_one, jobs):
            rows.append(row)
            _progress(len(rows), episodes, sum(r["status"] == "SUCCESS" for r in rows))
    summary = summarise(rows, time.perf_counter() - start)
    if out:
        _write(Path(out), rows, summary)
    return summary


def _write(folder: Path, rows: list[dict[str, Any]], summary: dict[str, Any]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    extra = sorted({k for row in rows for k in row} - set(BASE_COLUMNS) - {"failures"})
    with open(folder / "episodes.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=[*BASE_COLUMNS, *extra, "failures"])
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, "failures": json.dumps(row.get("failures", {}), sort_keys=True)})
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
