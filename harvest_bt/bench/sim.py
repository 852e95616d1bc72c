"""Simulation speed: real-time factor of an episode per crop, against bare pybullet stepping of its world.

For each crop whose robot profile and standard scenario exist (``sim_strawberry`` +
``strawberry_standard``, ``sim_apple`` + ``apple_standard``, ``sim_pepper`` +
``sweet_pepper_standard``), copies of the same world are built from the same seed:

* **episode**: the robot built from its profile (every driver and every step hook active: the
  arm's trajectory follower and collision check, the gripper, the tactile model and the crop's
  detachment and damage checks) runs a tree through the runtime at the profile's tick rate,
  untraced. The tree moves the arm back and forth, with ``move_to``, between home and a pre-grasp
  pose 6-12 cm in front of a fruit (the first whose straight joint path from home is collision
  free), so the crop's per-fruit checks run for the fruit the gripper comes near;
* **bare** (the baseline): the same bodies and constraints stepped with ``stepSimulation``, the
  arm's position targets moved along the same swing (a cosine between home and the goal, with the
  episode's period: simulated time over half its number of motions), set with one
  ``setJointMotorControlArray`` before each step, and tool joints that only a step hook holds (the
  pepper jaws) held by pybullet position motors where they start; no step hooks, no drivers'
  logic, no runtime;
* **bare at rest**: the same world stepped with ``stepSimulation`` only, the arm holding home.

``rtf`` and ``bare_rtf`` are simulated seconds per wall-clock second (the tick loop only, not the
world's construction); ``overhead = bare_rtf / rtf - 1`` is the extra wall time per simulated
second of the episode over bare stepping, as a fraction (0.25 = 25 %).

Why the moving baseline: the issue asks for the episode "with the arm moving, against bare pybullet
stepping of the same world". A moving arm costs the solver more than one at rest (about 125 against
100 us per step in the strawberry world), and that is physics the episode must pay whatever its
models cost; comparing with the world at rest would charge the models for it. Driving the joints
along the same swing and doing nothing else is the bare stepping of the same world with the arm
moving, so ``overhead`` is what the Python models, drivers and runtime add. The swing is the
same, its time profile is not exactly (cosine against the episode's trapezoidal paths with
feed-forward velocities and settling): the two physics costs are comparable, not identical.

Also reported: ``bare_rest_rtf`` and ``rest_overhead = bare_rest_rtf / rtf - 1``, the figure against
the world at rest (``overhead``'s definition before), and, for readers of earlier results, the same
baseline under its earlier names: ``bare_moving_rtf`` (= ``bare_rtf``) and ``model_overhead``
(= ``overhead``).

``step_modules_compiled``: whether the per-step modules ran compiled (``harvest_bt.compiled``); from
their source (an edit since the build, or ``HARVEST_BT_PURE_PYTHON=1``) the episode is slower.

Rounds alternate episode and the baselines in one process (so all see the same machine load) and
medians are reported. Everything runs in one process on one core (pybullet steps on the calling
thread).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.compiled import compiled_modules, recorded_sources
from harvest_bt.errors import ConfigError
from harvest_bt.loader import load_mission
from harvest_bt.robot import Profile, Robot, load_profile, packaged
from harvest_bt.runtime import DEFAULT_TICK_HZ, Runtime
from harvest_bt.sim import ur5
from harvest_bt.trace import TraceWriter

# crop -> (robot profile, scenario); a crop is measured once both exist.
CROPS: dict[str, tuple[str, str]] = {
    "strawberry": ("sim_strawberry", "strawberry_standard"),
    "apple": ("sim_apple", "apple_standard"),
    "sweet_pepper": ("sim_pepper", "sweet_pepper_standard"),
}
STANDOFFS_M = (0.06, 0.08, 0.10, 0.12)
PATH_CHECKS = 60
SEED = 0


def available_crops() -> Iterator[tuple[str, Path, str]]:
    """(crop, profile file, scenario name) of every crop whose profile and scenario are there now."""
    from harvest_bt.sim.scenario import scenario_names

    scenarios = set(scenario_names())
    for crop, (profile, scenario) in CROPS.items():
        path = packaged("harvest_bt.robots", profile)
        if path is not None and scenario in scenarios:
            yield crop, path, scenario


@dataclass
class Swing:
    """The benchmark's arm motion: home to ``goal`` and back, and what the goal is near."""

    home: list[float]
    goal: list[float]
    near: str


def _fruit_position(world: Any, fruit: Any) -> np.ndarray:
    return np.array(p.getBasePositionAndOrientation(fruit.body, physicsClientId=world.client)[0])


def _facing(target: np.ndarray, base: np.ndarray, standoff: float) -> np.ndarray:
    """Tool pose ``standoff`` metres in front of ``target``, approaching horizontally from the base."""
    z = target - base
    z[2] = 0.0
    z /= np.linalg.norm(z)
    x = np.array([0.0, 0.0, 1.0])
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = x, np.cross(z, x), z
    pose[:3, 3] = target - standoff * z
    return pose


def choose_swing(robot: Robot) -> Swing:
    """Home and a collision-free pre-grasp near a fruit (straight joint path), else a plain joint swing."""
    arm = robot.drivers["arm"]
    world = robot.backend.scene.world
    home = arm.home
    checker = arm.collision_world()
    base = arm.base[:3, 3]
    for fruit in world.fruits:
        target = _fruit_position(world, fruit)
        for standoff in STANDOFFS_M:
            for q in arm.ik(_facing(target, base, standoff), seed=home):
                path = (home + (q - home) * s for s in np.linspace(0.0, 1.0, PATH_CHECKS))
                if all(checker.is_valid(x) for x in path):
                    return Swing(home.tolist(), q.tolist(), f"fruit {fruit.fruit_id} at {standoff:.2f} m")
    goal = home.copy()
    goal[0] += 0.4  # no pre-grasp found: swing the base joint
    return Swing(home.tolist(), goal.tolist(), "none (base-joint swing)")


def swing_tree(swing: Swing) -> str:
    """A tree that moves the arm there and back forever."""
    return (
        "tree: bench_sim\nroot:\n  repeat:\n    sequence:\n"
        f"      - set: {{key: there, value: [{swing.goal}]}}\n"
        "      - move_to: {trajectory: '{there}'}\n"
        f"      - set: {{key: back, value: [{swing.home}]}}\n"
        "      - move_to: {trajectory: '{back}'}\n"
        "        name: move_back\n"
        "  count: forever\n"
    )


def _episode(profile: Profile, scenario: str, tree: Path, ticks: int) -> tuple[float, dict[str, Any]]:
    """Real-time factor of the swing tree on a freshly built robot, and what the run did."""
    robot = Robot(profile, scenario, SEED)
    try:
        tick_hz = profile.tick_hz or DEFAULT_TICK_HZ
        runtime = Runtime(load_mission(tree), robot, tick_hz=tick_hz, seed=SEED, trace=TraceWriter(),
                          max_ticks=ticks)
        result = runtime.run()
        if result.status == "FAULT" or result.status == "FAILURE":
            raise RuntimeError(f"the benchmark episode stopped: {result.reason}")
        motions = robot.drivers["arm"].status().motion_id
        return result.sim_time_s / result.wall_s, {"motions": motions, "sim_s": result.sim_time_s}
    finally:
        robot.close()


def _bare(profile: Profile, scenario: str, seconds: float, swing: Swing | None = None,
          period: float = 2.0) -> float:
    """Real-time factor of stepping the same world (same seed, same bodies) with stepSimulation only.

    With ``swing``, the arm's position targets also follow the swing (a cosine between home and the
    goal, ``period`` seconds there and back), set with one call before each step: the physics of the
    moving arm, without any model, driver logic or runtime.
    """
    robot = Robot(profile, scenario, SEED)
    try:
        world = robot.backend.scene.world
        steps = int(round(seconds * world.physics_hz))
        client = world.client
        targets = None
        if swing is not None:
            arm = robot.drivers["arm"]
            phase = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(steps) * world.dt / period)
            home, goal = np.array(swing.home), np.array(swing.goal)
            targets = (home + (goal - home) * phase[:, None]).tolist()
            joints, forces = list(arm.model.joints), ur5.MAX_TORQUE.tolist()
        _hold_free_tool_joints(robot)
        start = time.perf_counter()
        if targets is None:
            for _ in range(steps):
                p.stepSimulation(physicsClientId=client)
        else:
            for q in targets:
                p.setJointMotorControlArray(arm.body, joints, p.POSITION_CONTROL, targetPositions=q, forces=forces,
                                            physicsClientId=client)
                p.stepSimulation(physicsClientId=client)
        return steps * world.dt / (time.perf_counter() - start)
    finally:
        robot.close()


def _hold_free_tool_joints(robot: Robot) -> None:
    """Hold, with a pybullet position motor where they start, the tool joints that only a step hook holds
    (the pepper jaws: their motors are off and their servo is an explicit force law), at that servo's force.

    Without the hook nothing holds them: in the bare baseline the arm's swing threw the pepper jaws
    off their slides (15 m along them within 4 s) onto the floor, and their contacts there cost the
    solver more than the episode's models, so the baseline was a different world.
    """
    client = robot.backend.scene.world.client
    for driver in robot.drivers.values():
        model = getattr(driver, "model", None)
        held = getattr(model, "held_only_by_hook", None)
        if held is None:
            continue
        joints, force = held
        q = [s[0] for s in p.getJointStates(model.body, joints, physicsClientId=client)]
        p.setJointMotorControlArray(model.body, joints, p.POSITION_CONTROL, targetPositions=q,
                                    forces=[force] * len(joints), physicsClientId=client)


def measure(crop: str, profile_path: Path, scenario: str, ticks: int, rounds: int) -> dict[str, Any]:
    """rtf, bare_rtf (the arm moving) and overhead of one crop, and the figures against the world at rest;
    medians of ``rounds`` alternating rounds."""
    profile = load_profile(profile_path)
    robot = Robot(profile, scenario, SEED)
    try:
        swing = choose_swing(robot)
    finally:
        robot.close()
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "bench_sim.yaml"
        tree.write_text(swing_tree(swing), encoding="utf-8")
        episode, bare, moving, info = [], [], [], {}
        for _ in range(rounds):
            rtf, info = _episode(profile, scenario, tree, ticks)
            episode.append(rtf)
            bare.append(_bare(profile, scenario, info["sim_s"]))
            period = 2.0 * info["sim_s"] / max(info["motions"], 1)
            moving.append(_bare(profile, scenario, info["sim_s"], swing, period))
    rtf, rest_rtf, moving_rtf = (statistics.median(x) for x in (episode, bare, moving))
    overhead = round(moving_rtf / rtf - 1.0, 3)
    return {"rtf": round(rtf, 2), "bare_rtf": round(moving_rtf, 2), "overhead": overhead,
            "bare_rest_rtf": round(rest_rtf, 2), "rest_overhead": round(rest_rtf / rtf - 1.0, 3),
            "bare_moving_rtf": round(moving_rtf, 2), "model_overhead": overhead,
            "sim_s": info["sim_s"], "arm_motions": info["motions"], "near": swing.near,
            "profile": profile.name, "scenario": scenario}


def run(quick: bool = False) -> dict:
    ticks, rounds = (50, 1) if quick else (1500, 5)
    crops, skipped = {}, {}
    for crop, (profile, scenario) in CROPS.items():
        skipped[crop] = f"needs robots/{profile}.yaml and sim/scenarios/{scenario}.yaml"
    for crop, profile_path, scenario in available_crops():
        try:
            crops[crop] = measure(crop, profile_path, scenario, ticks, rounds)
            skipped.pop(crop)
        except ConfigError as exc:  # a crop being built: its files exist but do not load yet
            skipped[crop] = f"does not load: {exc.problems[0]}"
        except Exception as exc:  # noqa: BLE001 - reported, so a half-built crop does not hide the others
            skipped[crop] = f"failed: {type(exc).__name__}: {exc}"
    return {"crops": crops, "not_measured": skipped, "ticks": ticks, "rounds": rounds,
            "step_modules_compiled": all(compiled_modules().values()) and bool(recorded_sources()),
            "targets": {"rtf_min": 30.0, "overhead_max": 0.25}}
