"""Grasp criteria, the strawberry paper's two experiments (section 4, Table IV): correct, offset and uneven grasps.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 4: 42 correct grasps (max F_eq 6.45 N, SD 0.19,
never above 7 N; a criterion fired needlessly in 35 %), 12 offset grasps (eq. 1 detected 100 %,
max F_eq 1.28 N) and 12 uneven grasps (eq. 2 detected 75 %, wrong criterion 17 %, missed 8 %, max
F_eq 2.09 N).

Set-up, as the paper's operator does: on each ripe fruit of the experiment scenarios
(``sim/scenarios/strawberry_correct.yaml``, ``strawberry_offset.yaml``, ``strawberry_uneven.yaml``:
the plant yields by ``approach_offset_mm`` / ``lateral_offset_mm`` as the gripper arrives) the
bench puts the tool on the fruit's rest position (ground truth, the experimenter's), then ticks one
grasp of Algorithm 1 on the sim robot: pre-close, then ``evaluate_criteria`` beside
``fuzzy_regulate`` until a criterion fires or the grasp is secure (12 s at most). The leaves see only
the PPS, the stepper and the target's radius. A fruit is skipped when the arm cannot reach it from
the elbow-up pose, or when the bench's unplanned swing there knocked it off or away from the grasp
centre (it would be a grasp on air, not a correct grasp).

Per set: ``n``; for correct grasps the mean and SD of max F_eq and the false-positive rate (any
criterion fired); for offset and uneven grasps the detected rate (the expected criterion fired
first), wrong rate (the other one), missed rate (none: secure or timed out) and the mean max F_eq
up to the decision.
"""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

SETS = {"correct": ("strawberry_correct", 42, None), "offset": ("strawberry_offset", 12, "offset"),
        "uneven": ("strawberry_uneven", 12, "uneven")}
"""set -> (scenario, grasps, the criterion that should fire)."""
STANDOFF_M = 0.08
GRASP_TREE = """tree: bench_grasp
root:
  sequence:
    - set: {key: target, value: {radius: %(radius)f}}
    - preshape: {target: "{target}", gap_m: 0.0, centring: "{centring}"}
    - timeout:
        parallel:
          - evaluate_criteria: {secure: "{secure}", force_ref: "{force_ref}", criterion: "{criterion}",
                                reposition: "{reposition}", centring: "{centring}"}
          - fuzzy_regulate: {force_ref: "{force_ref}", secure: "{secure}"}
        policy: all
      seconds: 12.0
"""


class _Shifted:
    """The robot seen by a runtime started now: its clock's t = 0 is the world's present time."""

    def __init__(self, robot: Any) -> None:
        self._robot, self._t0 = robot, robot.backend.scene.world.time

    def __getattr__(self, name: str) -> Any:
        return getattr(self._robot, name)

    def advance_to(self, t: float) -> None:
        self._robot.advance_to(self._t0 + t)


def _wait_arm(robot: Any, limit_s: float = 10.0) -> None:
    arm, world = robot.drivers["arm"], robot.backend.scene.world
    end = world.time + limit_s
    while not arm.status().done and world.time < end:
        world.step()
    if arm.status().state.value != "succeeded":
        raise RuntimeError(f"the arm could not reach the fruit: {arm.status()}")


def _tool_on_fruit(robot: Any, fruit: Any) -> None:
    """Pre-grasp pose (elbow up, tool x up), then straight onto the fruit's rest position (ground truth)."""
    from harvest_bt.behaviours.common.poses import backed_off, facing, horizontal_from

    arm = robot.drivers["arm"]
    centre = np.asarray(fruit.truth.extra["rest_position"], dtype=float)
    pose = backed_off(facing(centre, horizontal_from(arm.base[:3, 3], centre)), STANDOFF_M)
    q = next(q for q in arm.ik(pose) if -np.pi < q[1] < 0 and 0 < q[2] < np.pi)
    via = arm.joint_positions().copy()
    via[0] = q[0]
    arm.follow_trajectory([via, q])
    _wait_arm(robot)
    arm.move_linear((0.0, 0.0, 1.0), STANDOFF_M, 0.05, frame="tool")
    _wait_arm(robot)
    world = robot.backend.scene.world
    world.advance_to(world.time + 0.5)


def _between_the_fingers(robot: Any, fruit: Any, within_m: float = 0.02) -> bool:
    """Is the fruit still on its stem and within ``within_m`` of the grasp centre (ground truth)?"""
    import pybullet as p

    world = robot.backend.scene.world
    centre = np.asarray(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0])
    return fruit.truth.attached and float(np.linalg.norm(centre - robot.drivers["gripper"].model.tcp())) < within_m


def grasp_once(scenario: str, seed: int, fruit_index: int) -> dict[str, Any] | None:
    """One grasp of Algorithm 1 on ripe fruit ``fruit_index`` of the scenario; None if there is no such fruit."""
    from harvest_bt.loader import load_mission
    from harvest_bt.robot import Robot, load_profile, resolve
    from harvest_bt.runtime import Runtime
    from harvest_bt.testing import Trace
    from harvest_bt.trace import TraceWriter

    profile = load_profile(resolve("sim_strawberry", "harvest_bt.robots", "robot profile"))
    robot = Robot(profile, scenario, seed, {})
    try:
        ripe = [f for f in robot.backend.scene.crop.fruits if f.truth.ripe]
        if fruit_index >= len(ripe):
            return None
        fruit = ripe[fruit_index]
        try:
            _tool_on_fruit(robot, fruit)
        except (RuntimeError, StopIteration):          # no elbow-up pose, or the arm hit the plant on the way
            return {"seed": seed, "fruit": fruit.truth.fruit_id, "unreachable": True}
        if not _between_the_fingers(robot, fruit):     # the unplanned swing knocked it off on the way
            return {"seed": seed, "fruit": fruit.truth.fruit_id, "unreachable": True}
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "grasp.yaml"
            path.write_text(GRASP_TREE % {"radius": fruit.radius}, encoding="utf-8")
            mission = load_mission(path)
        writer = TraceWriter(None, keep=True)
        Runtime(mission, _Shifted(robot), tick_hz=25.0, seed=seed, trace=writer, max_ticks=600).run()
        writer.close()
        trace = Trace(writer.records)
        criteria = trace.events("criteria")
        fired = next((e["fired"] for e in criteria if e["fired"] is not None), None)
        f_eq = [e["F_eq"] for e in trace.events("force")]
        return {"seed": seed, "fruit": fruit.truth.fruit_id, "fired": fired,
                "secure": any(e["fired"] is None for e in criteria), "max_feq_n": max(f_eq, default=0.0),
                "damaged": bool(fruit.truth.damaged)}
    finally:
        robot.close()


def _grasps(scenario: str, n: int) -> list[dict[str, Any]]:
    rows, seed = [], 0
    while len(rows) < n:
        for index in range(4):
            row = grasp_once(scenario, seed, index)
            if row is None:
                break
            if row.get("unreachable"):
                continue
            rows.append(row)
            if len(rows) == n:
                break
        seed += 1
    return rows


def _rate(rows: list[dict[str, Any]], test) -> float:
    return round(sum(1 for r in rows if test(r)) / len(rows), 3)


def summarise(name: str, rows: list[dict[str, Any]], expected: str | None) -> dict[str, Any]:
    peaks = [r["max_feq_n"] for r in rows]
    out: dict[str, Any] = {"n": len(rows), "max_feq_mean": round(statistics.fmean(peaks), 3),
                           "max_feq_sd": round(statistics.stdev(peaks), 3) if len(rows) > 1 else 0.0,
                           "max_feq_max": round(max(peaks), 3), "damaged": sum(r["damaged"] for r in rows)}
    if expected is None:
        out["false_positive_rate"] = _rate(rows, lambda r: r["fired"] is not None)
        out["fired"] = {c: sum(r["fired"] == c for r in rows) for c in ("offset", "uneven")}
    else:
        out["detected_rate"] = _rate(rows, lambda r: r["fired"] == expected)
        out["wrong_rate"] = _rate(rows, lambda r: r["fired"] not in (None, expected))
        out["missed_rate"] = _rate(rows, lambda r: r["fired"] is None)
    return out


def run(quick: bool = False) -> dict:
    result: dict[str, Any] = {}
    for name, (scenario, n, expected) in SETS.items():
        rows = _grasps(scenario, 2 if quick else n)
        result[name] = summarise(name, rows, expected)
    return result
