"""Simulated RGB-D cameras: a fixed far camera and an eye-in-hand camera on the arm's flange.

Both render with pybullet's ER_TINY_RENDERER (CPU, deterministic) through a pinhole model whose
intrinsics follow from the vertical field of view: fy = fx = (H / 2) / tan(fov / 2). The principal
point, in the pixel-index convention of ``Frame`` (pixel (u, v) is ``rgb[v, u]``), is at
(W / 2, H / 2 - 1): the tiny renderer samples each pixel at its corner and flips the rows
(H - 1 - row), which was measured as a constant 1.0 px shift in v and none in u. The z-buffer is
turned into metric depth along the optical axis, ``far * near / (far - (far - near) * d)``;
optional Gaussian depth noise is drawn from a generator spawned from the world's seeded ``rng``. The segmentation buffer of the same render is kept for
``truth_segmentation()`` (tests and benchmarks only).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.robots.interfaces.camera import Camera, Frame, Intrinsics, SegmentationTruth
from harvest_bt.sim import ur5
from harvest_bt.sim.world import SimWorld


@dataclass(frozen=True)
class Optics:
    """Image size, vertical field of view and clipping planes of a simulated camera."""

    width: int = 320
    height: int = 240
    fov_deg: float = 60.0
    near_m: float = 0.02
    far_m: float = 3.0
    depth_noise_m: float = 0.0

    def intrinsics(self) -> Intrinsics:
        focal = (self.height / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)
        return Intrinsics(focal, focal, self.width / 2.0, self.height / 2.0 - 1.0, self.width, self.height)


class SimCamera(Camera, SegmentationTruth):
    """A pinhole RGB-D camera whose pose (optical frame to world) comes from ``pose_source()``."""

    def __init__(self, world: SimWorld, optics: Optics, pose_source: Callable[[], np.ndarray]) -> None:
        self.world = world
        self.optics = optics
        self._pose_source = pose_source
        self._intrinsics = optics.intrinsics()
        self._projection = p.computeProjectionMatrixFOV(
            optics.fov_deg, optics.width / optics.height, optics.near_m, optics.far_m)
        self._noise = np.random.default_rng(int(world.rng.integers(2**63))) if optics.depth_noise_m else None
        self._segmentation: np.ndarray | None = None

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    def pose(self) -> np.ndarray:
        """Optical frame (x right, y down, z forward) to world, now."""
        return self._pose_source()

    def capture(self) -> Frame:
        pose = self.pose()
        o = self.optics
        eye, forward, down = pose[:3, 3], pose[:3, 2], pose[:3, 1]
        view = p.computeViewMatrix(eye.tolist(), (eye + forward).tolist(), (-down).tolist())
        _, _, rgba, zbuffer, seg = p.getCameraImage(
            o.width, o.height, view, self._projection, renderer=p.ER_TINY_RENDERER,
            physicsClientId=self.world.client)
        rgb = np.reshape(np.asarray(rgba, dtype=np.uint8), (o.height, o.width, 4))[:, :, :3].copy()
        z = np.reshape(np.asarray(zbuffer, dtype=np.float64), (o.height, o.width))
        depth = o.far_m * o.near_m / (o.far_m - (o.far_m - o.near_m) * z)
        if self._noise is not None:
            depth = depth + self._noise.normal(0.0, o.depth_noise_m, depth.shape)
        self._segmentation = np.reshape(np.asarray(seg, dtype=np.int64), (o.height, o.width))
        return Frame(rgb, depth.astype(np.float32), self._intrinsics, pose, self.world.time)

    def truth_segmentation(self) -> np.ndarray:
        if self._segmentation is None:
            raise RuntimeError("truth_segmentation() needs a capture() first")
        return self._segmentation.copy()


def look_at(position: tuple[float, float, float] | np.ndarray,
            target: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """Optical-frame pose at ``position`` looking at ``target`` with image 'up' towards world +z.

    Looking straight up or down, image 'up' is world +y instead.
    """
    eye = np.asarray(position, dtype=float)
    forward = np.asarray(target, dtype=float) - eye
    forward /= np.linalg.norm(forward)
    up = np.array([0.0, 0.0, 1.0]) if abs(forward[2]) < 0.999 else np.array([0.0, 1.0, 0.0])
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, eye
    return pose


def fixed_camera(world: SimWorld, position: tuple[float, float, float], target: tuple[float, float, float],
                 optics: Optics) -> SimCamera:
    """A camera fixed in the world, looking from ``position`` at ``target``."""
    pose = look_at(position, target)
    return SimCamera(world, optics, lambda: pose.copy())


def hand_camera(arm: Any, offset: tuple[float, float, float], optics: Optics) -> SimCamera:
    """A camera on the flange, ``offset`` metres away in the flange frame, looking along the tool axis.

    ``arm`` is a ``SimArm`` (anything with ``world`` and ``flange_pose()``).
    """
    mount = ur5.translation(offset)
    return SimCamera(arm.world, optics, lambda: arm.flange_pose() @ mount)


@dataclass(frozen=True)
class SimCameraParams:
    """Profile parameters of a simulated camera (placement, size and field of view come from the scenario)."""

    near_m: float = 0.02
    far_m: float = 3.0
    depth_noise_m: float = 0.0


def _optics(spec: Any, params: SimCameraParams) -> Optics:
    return Optics(spec.width, spec.height, spec.fov_deg, params.near_m, params.far_m, params.depth_noise_m)


class SimFarCameraDriver(SimCamera):
    """The ``sim.far_camera`` driver: the scenario's ``cameras.far`` camera.

    Built as ``SimFarCameraDriver(params, robot)``; ``robot.backend.scene`` is the episode's Scene.
    """

    capability = "far_camera"
    Params = SimCameraParams

    def __init__(self, params: SimCameraParams, robot: Any) -> None:
        scene = robot.backend.scene
        spec = scene.scenario.cameras.far
        pose = look_at(spec.position, spec.target)
        super().__init__(scene.world, _optics(spec, params), lambda: pose.copy())


class SimHandCameraDriver(SimCamera):
    """The ``sim.hand_camera`` driver: the scenario's ``cameras.hand`` camera on the arm's flange.

    Needs the ``arm`` driver to be built first (listed before it in the profile).
    """

    capability = "hand_camera"
    Params = SimCameraParams

    def __init__(self, params: SimCameraParams, robot: Any) -> None:
        scene = robot.backend.scene
        spec = scene.scenario.cameras.hand
        arm = robot.drivers["arm"]
        mount = ur5.translation(spec.offset)
        super().__init__(scene.world, _optics(spec, params), lambda: arm.flange_pose() @ mount)
