"""Detection quality: the colour detector on seeded scenes of each crop, scored against ground truth.

For every seed the crop's standard scene is built and the far camera renders it; the detector
sees only the image, the depth and the intrinsics. Scoring (ground truth is used here only):

* a fruit is *in view* when at least ``MIN_VISIBLE_PX`` pixels of it are visible (the renderer's
  segmentation), so a partly hidden fruit counts and a fully hidden one does not;
* a detection matches the nearest in-view fruit whose centre is within ``MATCH_M``;
* recall: in-view ripe fruit matched by a ripe detection; precision: ripe detections that match a
  ripe fruit; unripe rejection: in-view unripe fruit that no ripe detection matches;
* position error: distance between a matched ripe detection and the fruit's true centre.
"""

from __future__ import annotations

import numpy as np
import harvest_bt.sim  # noqa: F401  (imports pybullet without its banner)
import pybullet as p

from harvest_bt.behaviours.detect.colour import PRESETS, ColourDetector
from harvest_bt.bench.worlds import available

MIN_VISIBLE_PX = 20
MATCH_M = 0.03


def _scene_scores(world, camera, detector) -> dict[str, list]:
    frame = camera.capture()
    segmentation = camera.truth_segmentation()
    detections = detector.detect(frame)
    truth = []
    for fruit in world.fruits:
        visible = int(np.count_nonzero(segmentation == fruit.body))
        centre = np.array(p.getBasePositionAndOrientation(fruit.body, physicsClientId=world.client)[0])
        truth.append((fruit.ripe, centre, visible >= MIN_VISIBLE_PX, float(np.linalg.norm(centre - frame.pose[:3, 3]))))
    ripe_hits, errors, false_ripe, matched_unripe = set(), [], 0, set()
    for d in (d for d in detections if d.label == "ripe"):
        distances = [np.linalg.norm(np.subtract(d.position, c)) if seen else np.inf for _, c, seen, _ in truth]
        k = int(np.argmin(distances)) if distances else -1
        if k < 0 or distances[k] > MATCH_M:
            false_ripe += 1
        elif truth[k][0]:
            ripe_hits.add(k)
            errors.append(distances[k])
        else:
            matched_unripe.add(k)
            false_ripe += 1
    in_view_ripe = [k for k, (ripe, _, seen, _) in enumerate(truth) if ripe and seen]
    in_view_unripe = [k for k, (ripe, _, seen, _) in enumerate(truth) if not ripe and seen]
    return {"ripe": in_view_ripe, "hits": sorted(ripe_hits & set(in_view_ripe)), "errors": errors,
            "false": [false_ripe], "unripe": in_view_unripe, "unripe_hit": sorted(matched_unripe),
            "range": [truth[k][3] for k in in_view_ripe]}


def run(quick: bool = False) -> dict:
    seeds = 3 if quick else 40
    crops: dict[str, dict] = {}
    for world_spec in available():
        if world_spec.crop not in PRESETS:
            crops[world_spec.crop] = {"skipped": "the colour detector has no thresholds for this crop yet"}
            continue
        detector = ColourDetector(PRESETS[world_spec.crop])
        totals: dict[str, list] = {}
        for seed in range(seeds):
            robot = world_spec.robot(seed)
            try:
                scores = _scene_scores(robot.backend.scene.world, robot.drivers["far_camera"], detector)
            finally:
                robot.close()
            for key, values in scores.items():
                totals.setdefault(key, []).extend(values)
        crops[world_spec.crop] = _summary(totals, seeds)
    return {"crops": crops, "camera": "far", "min_visible_px": MIN_VISIBLE_PX}


def _summary(totals: dict[str, list], scenes: int) -> dict:
    ripe, hits, false = len(totals["ripe"]), len(totals["hits"]), sum(totals["false"])
    errors = np.array(totals["errors"]) * 1000.0
    unripe = len(totals["unripe"])
    return {
        "scenes": scenes, "ripe_in_view": ripe, "unripe_in_view": unripe,
        "recall": round(hits / ripe, 4) if ripe else None,
        "precision": round(hits / (hits + false), 4) if hits + false else None,
        "unripe_rejection": round(1 - len(totals["unripe_hit"]) / unripe, 4) if unripe else None,
        "pos_err_median_mm": round(float(np.median(errors)), 3) if errors.size else None,
        "pos_err_p95_mm": round(float(np.percentile(errors, 95)), 3) if errors.size else None,
        "range_m": [round(min(totals["range"]), 3), round(max(totals["range"]), 3)] if totals["range"] else None,
    }
