"""Fuzzy force loop, the strawberry paper's Fig. 10: F_ref stepped to 6 N on a correctly placed fruit.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 4, Fig. 10 and Table IV (rise time 2 s, overshoot
10 %, secure at +-3 %, max F_eq 6.45 N over 42 correct grasps, never 7 N). The set-up is
``harvest_bt.sim.calibrate_strawberry_gripper.step_response``: one fruit of 30 mm on the plant, the
gripper fixed in the world with its grasp centre on the fruit, the pads pre-positioned 1 mm short of
contact, then the paper's fuzzy P controller at 25 Hz on F_eq (eq. 4) of the PPS frames.

Figures: rise time (10-90 % of F_ref), overshoot, time to secure (within +-3 % for 0.5 s, from the
10 % crossing), max F_eq, each the median over the seeds (the JSON also lists every run and whether
any fruit was damaged); ``plot`` is a PNG of F_eq(t) and d_phi(t) of the first seed, like Fig. 10.
"""

from __future__ import annotations

import os
import statistics
import tempfile
from pathlib import Path

import numpy as np

F_REF = 6.0
SEEDS = (1, 2, 3, 4, 5)


def plot(log, path: Path, f_ref: float = F_REF) -> None:
    """F_eq(t) with the reference and the +-3 % band above, d_phi(t) below (Fig. 10)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(log.t)
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 4.8))
    top.plot(t, log.f_eq, label="F_eq (eq. 4)")
    top.axhline(f_ref, color="k", linestyle="--", linewidth=0.8, label="F_ref")
    top.axhspan(f_ref * 0.97, f_ref * 1.03, color="g", alpha=0.15, label="+-3 %")
    top.set_ylabel("force (N)")
    top.legend(loc="lower right")
    bottom.step(t, log.d_phi, where="post")
    bottom.set_ylabel("d_phi (steps)")
    bottom.set_xlabel("t (s)")
    fig.suptitle("Fuzzy P force loop, step to 6 N (sim; paper Fig. 10)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(quick: bool = False) -> dict:
    from harvest_bt.sim.calibrate_strawberry_gripper import step_response

    runs, first_log, damaged = [], None, 0
    for seed in SEEDS[:1] if quick else SEEDS:
        metrics, scene, log = step_response(seed=seed, diameter_mm=30.0, duration_s=8.0)
        damaged += bool(scene.fruit.truth.damaged)
        scene.world.close()
        runs.append({k: round(float(v), 3) for k, v in metrics.items()})
        first_log = first_log or log
    out_dir = Path(os.environ.get("HARVEST_BT_BENCH_DIR", tempfile.gettempdir()))
    out_dir.mkdir(parents=True, exist_ok=True)
    png = out_dir / "bench_fuzzy.png"
    plot(first_log, png)

    def median(key: str) -> float:
        return round(statistics.median(r[key] for r in runs), 3)

    return {"rise_s": median("rise_s"), "overshoot_pct": median("overshoot_pct"), "secure_s": median("secure_s"),
            "max_feq_n": round(max(r["max_feq_n"] for r in runs), 3), "plot": str(png),
            "runs": runs, "damaged": damaged, "f_ref_n": F_REF}
