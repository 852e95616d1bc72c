"""Pictures of a simulated episode for people: viewpoints, off-screen rendering and the GUI's camera.

A ``Viewpoint`` is a pose source and a set of optics. It renders the world with pybullet's tiny
renderer (CPU, deterministic) without touching the episode: it never calls a camera driver's
``capture()`` (that would draw depth noise from the driver's generator and replace its segmentation,
changing what the perception leaves see next), it only reads the driver's pose and optics. Rendering
reads state only, so recording an episode does not change its physics or its trace.

Viewpoints by name (``viewpoint(robot_or_scene, name)``):

* ``view`` (the default): a three-quarter view from behind and beside the robot, looking at the
  midpoint between the arm's shoulder and the fruit, far enough back to show both;
* ``side``: from the side, square to the line from the robot to the plant;
* ``top``: from above;
* ``far`` / ``hand``: the robot's far and eye-in-hand cameras (the profile's ``far_camera`` and
  ``hand_camera``), as the robot sees; any other camera capability of the profile by its name.

The third-person views are placed from the scene (the arm's base and the fruit's positions), so
they frame any crop's world without a setting; they render at 640 x 480 with a 50 deg field of view.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.sim.drivers.camera import Optics, look_at
from harvest_bt.sim.scene import Scene

VIEW_OPTICS = Optics(width=640, height=480, fov_deg=50.0, near_m=0.05, far_m=10.0)
THIRD_PERSON = ("view", "side", "top")
ROBOT_CAMERAS = {"far": "far_camera", "hand": "hand_camera"}
SHOULDER_HEIGHT_M = 0.4
"""How far above the arm's base the views aim (about the UR5's shoulder and elbow)."""


@dataclass
class Viewpoint:
    """Where to look from (``pose()``: optical frame x right, y down, z forward, to world) and how."""

    name: str
    pose: Callable[[], np.ndarray]
    optics: Optics

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.optics.width, self.optics.height


def render(client: int, view: Viewpoint) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of the world from ``view``, with shadows."""
    o = view.optics
    pose = view.pose()
    eye, forward, down = pose[:3, 3], pose[:3, 2], pose[:3, 1]
    matrix = p.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), (-down).tolist())
    projection = p.computeProjectionMatrixFOV(o.fov_deg, o.width / o.height, o.near_m, o.far_m)
    _, _, rgba, _, _ = p.getCameraImage(o.width, o.height, matrix, projection, shadow=1,
                                        lightDirection=[0.4, -0.3, 1.0], renderer=p.ER_TINY_RENDERER,
                                        flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (o.height, o.width, 4))[:, :, :3].copy()


def scene_focus(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(shoulder, plant): a point above the arm's base and the centroid of the fruit now."""
    shoulder = scene.robot_base[:3, 3] + np.array([0.0, 0.0, SHOULDER_HEIGHT_M])
    client = scene.world.client
    fruit = [p.getBasePositionAndOrientation(f.body, physicsClientId=client)[0] for f in scene.world.fruits]
    plant = np.mean(fruit, axis=0) if fruit else shoulder + scene.robot_base[:3, 0]
    return shoulder, plant


def _eye_and_target(scene: Scene, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Where a third-person view (``view``, ``side`` or ``top``) stands and what it looks at."""
    shoulder, plant = scene_focus(scene)
    target = (shoulder + plant) / 2.0
    reach = plant - shoulder
    reach[2] = 0.0
    span = max(float(np.linalg.norm(reach)), 0.3)
    ahead = reach / np.linalg.norm(reach) if np.linalg.norm(reach) > 1e-6 else np.array([0.0, 1.0, 0.0])
    beside = np.cross([0.0, 0.0, 1.0], ahead)  # to the robot's left, looking at the plant
    up = np.array([0.0, 0.0, 1.0])
    directions = {"view": -0.75 * ahead - 0.65 * beside + 0.55 * up, "side": -beside + 0.25 * up,
                  "top": -0.15 * ahead + up}
    if name not in directions:
        raise ValueError(f"unknown third-person view '{name}' (views: {', '.join(THIRD_PERSON)})")
    direction = directions[name]
    return target + (0.8 + 1.5 * span) * direction / np.linalg.norm(direction), target


def third_person_pose(scene: Scene, name: str = "view") -> np.ndarray:
    """The optical-frame pose of a third-person view (``view``, ``side`` or ``top``) of the scene."""
    return look_at(*_eye_and_target(scene, name))


def viewpoint(scene: Scene, name: str, drivers: dict[str, Any] | None = None) -> Viewpoint:
    """The named viewpoint: a third-person view, or a camera driver's pose and optics (see the module doc).

    Raises KeyError, naming the choices, for a name that is neither.
    """
    if name in THIRD_PERSON:
        pose = third_person_pose(scene, name)
        return Viewpoint(name, lambda: pose.copy(), VIEW_OPTICS)
    drivers = drivers or {}
    camera = drivers.get(ROBOT_CAMERAS.get(name, name))
    if camera is None and name == "far":  # no robot: the scenario's far camera still stands there
        spec = scene.scenario.cameras.far
        pose = look_at(spec.position, spec.target)
        return Viewpoint(name, lambda: pose.copy(), Optics(spec.width, spec.height, spec.fov_deg))
    if camera is None or not hasattr(camera, "pose") or not hasattr(camera, "optics"):
        choices = viewpoint_names(camera_capabilities(drivers))
        raise KeyError(f"no camera '{name}' (choose {', '.join(choices)})")
    optics = camera.optics
    return Viewpoint(name, camera.pose, Optics(optics.width, optics.height, optics.fov_deg, optics.near_m,
                                               optics.far_m))


def camera_capabilities(drivers: dict[str, Any]) -> list[str]:
    """The capabilities whose drivers are simulated cameras (they have a pose and optics)."""
    return [cap for cap, driver in drivers.items() if hasattr(driver, "pose") and hasattr(driver, "optics")]


def viewpoint_names(cameras: list[str]) -> list[str]:
    """Every name ``viewpoint`` accepts for a robot with these camera capabilities (``far`` even without one)."""
    short = [alias for alias, cap in ROBOT_CAMERAS.items() if cap in cameras or alias == "far"]
    return [*THIRD_PERSON, *short, *cameras]


def aim_gui(scene: Scene) -> None:
    """Point the GUI's camera as the ``view`` viewpoint looks, and hide the GUI's side panels."""
    eye, target = _eye_and_target(scene, "view")
    offset = eye - target
    distance = float(np.linalg.norm(offset))
    pitch = -math.degrees(math.asin(offset[2] / distance))
    yaw = math.degrees(math.atan2(offset[0], -offset[1]))  # pybullet: eye = target + d (sin y cos p, -cos y cos p, -sin p)
    client = scene.world.client
    p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=client)
    p.resetDebugVisualizerCamera(distance, yaw, pitch, target.tolist(), physicsClientId=client)
