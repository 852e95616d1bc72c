"""Test harness for the grasp leaves: a sim_strawberry robot with its tool on a fruit, and a runner
that ticks a small YAML tree on it with the real runtime (sim clock, trace, events).

Only the harness reads ground truth (to put the tool on the fruit, as a lab operator guides the
gripper in the paper's experiments); the leaves under test never do.
"""

from __future__ import annotations

import tempfile
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.behaviours.common.poses import backed_off, facing, horizontal_from
from harvest_bt.loader import load_mission
from harvest_bt.robot import Robot, load_profile
from harvest_bt.runtime import Runtime
from harvest_bt.testing import Trace
from harvest_bt.trace import TraceWriter

REPO = Path(__file__).resolve().parents[2]
PROFILE = REPO / "robots" / "sim_strawberry.yaml"
STANDOFF_M = 0.08


def settle(robot: Robot, seconds: float) -> None:
    world = robot.backend.scene.world
    world.advance_to(world.time + seconds)


def wait_arm(robot: Robot, limit_s: float = 10.0) -> None:
    arm, world = robot.drivers["arm"], robot.backend.scene.world
    end = world.time + limit_s
    while not arm.status().done and world.time < end:
        world.step()
    assert arm.status().state.value == "succeeded", arm.status()


def pre_grasp_joints(arm: Any, centre: np.ndarray, standoff: float) -> np.ndarray:
    """The elbow-up IK solution of the pre-grasp pose (tool x up, approach horizontal from the base)."""
    pose = backed_off(facing(centre, horizontal_from(arm.base[:3, 3], centre)), standoff)
    return next(q for q in arm.ik(pose) if -np.pi < q[1] < 0 and 0 < q[2] < np.pi)


def robot_at_fruit(seed: int = 1, disturbances: dict[str, Any] | None = None, fruit_index: int = 0,
                   lateral_mm: float = 0.0, depth_mm: float = 0.0, lateral_axis: str = "y",
                   model: dict[str, Any] | None = None) -> tuple[Robot, Any]:
    """The standard scene with the tool moved onto ripe fruit ``fruit_index`` (ground truth).

    ``disturbances`` override the scenario's (``approach_offset_mm: [8, 12]`` ...); ``depth_mm``
    and ``lateral_mm`` misplace the tool itself (+ deeper / along the tool's ``lateral_axis``: y is
    horizontal, x points up, at finger 1) for exact cases;
    ``model`` overrides the plant model's parameters (``{"pedicel_segments": 1}``).
    """
    overrides = {f"disturbances.{k}": str(v) for k, v in {"approach_offset_mm": [0, 0], "lateral_offset_mm": [0, 0],
                                                          **(disturbances or {})}.items()}
    overrides.update({f"model.{k}": str(v) for k, v in (model or {}).items()})
    robot = Robot(load_profile(PROFILE), "strawberry_standard", seed, overrides)
    arm = robot.drivers["arm"]
    fruit = [f for f in robot.backend.scene.crop.fruits if f.truth.ripe][fruit_index]
    centre = np.asarray(fruit.truth.extra["rest_position"], dtype=float)
    q = pre_grasp_joints(arm, centre, STANDOFF_M)
    via = arm.joint_positions().copy()
    via[0] = q[0]
    arm.follow_trajectory([via, q])
    wait_arm(robot)
    if lateral_mm:
        axis = np.eye(3)["xy".index(lateral_axis)] * np.sign(lateral_mm)
        arm.move_linear(axis, abs(lateral_mm) / 1000.0, 0.05, frame="tool")
        wait_arm(robot)
    arm.move_linear((0.0, 0.0, 1.0), STANDOFF_M + depth_mm / 1000.0, 0.05, frame="tool")
    wait_arm(robot)
    settle(robot, 0.5)
    return robot, fruit


class ShiftedRobot:
    """The robot seen by a runtime started now: its clock's t = 0 is the world's present time."""

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self._t0 = robot.backend.scene.world.time

    def __getattr__(self, name: str) -> Any:
        return getattr(self._robot, name)

    def advance_to(self, t: float) -> None:
        self._robot.advance_to(self._t0 + t)


def run_on(robot: Robot, root_yaml: str, max_ticks: int = 500) -> Trace:
    """Tick a tree (the YAML of its ``root:`` node) on ``robot`` from where it is now."""
    text = "tree: grasp_test\nroot:\n" + textwrap.indent(textwrap.dedent(root_yaml).strip() + "\n", "  ")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "tree.yaml"
        path.write_text(text, encoding="utf-8")
        mission = load_mission(path)
    writer = TraceWriter(None, keep=True)
    runtime = Runtime(mission, ShiftedRobot(robot), tick_hz=25.0, seed=robot.seed, trace=writer,
                      max_ticks=max_ticks)
    runtime.run()
    writer.close()
    return Trace(writer.records)


def fruit_position(robot: Robot, fruit: Any) -> np.ndarray:
    world = robot.backend.scene.world
    return np.array(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=world.client)[0])


def tcp_in_tool(robot: Robot, point: np.ndarray) -> np.ndarray:
    """``point`` in the tool frame (m): where the fruit sits relative to the grasp centre."""
    pose = robot.drivers["arm"].tool_pose()
    return pose[:3, :3].T @ (np.asarray(point) - pose[:3, 3])
