"""Simulated RGB-D cameras: image shapes, pinhole intrinsics, metric depth and the eye-in-hand pose."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from harvest_bt.robots.interfaces.camera import Camera, SegmentationTruth
from harvest_bt.sim import ur5
from harvest_bt.sim.drivers.camera import Optics, fixed_camera, hand_camera
from harvest_bt.sim.world import SimWorld

from tests.sim.conftest import run_until_done

EYE, TARGET = (0.0, 0.0, 1.0), (1.0, 0.0, 1.0)


def add_sphere(world: SimWorld, centre, radius: float) -> int:
    client = world.client
    return p.createMultiBody(
        0, p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=client),
        p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=[1, 0, 0, 1], physicsClientId=client),
        list(centre), physicsClientId=client)


def ray_sphere_depth(frame, u: float, v: float, centre: np.ndarray, radius: float) -> float:
    """Optical-axis depth of the first hit of pixel (u, v)'s ray with a sphere."""
    k = frame.intrinsics
    ray_cam = np.array([(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0])
    ray = frame.pose[:3, :3] @ ray_cam
    origin = frame.pose[:3, 3]
    oc = origin - centre
    a, b, c = ray @ ray, 2 * ray @ oc, oc @ oc - radius**2
    t = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return t  # ray_cam has z = 1, so t is the z depth


def test_frame_shapes_and_intrinsics(world):
    camera = fixed_camera(world, EYE, TARGET, Optics(160, 120, 60.0))
    frame = camera.capture()
    assert frame.rgb.shape == (120, 160, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (120, 160) and frame.depth.dtype == np.float32
    k = frame.intrinsics
    assert k.fx == k.fy == pytest.approx(60.0 / math.tan(math.radians(30.0)))
    assert (k.cx, k.cy, k.width, k.height) == (80.0, 59.0, 160, 120)
    np.testing.assert_allclose(frame.pose[:3, 2], [1, 0, 0], atol=1e-12)  # looks at the target
    np.testing.assert_allclose(frame.pose[:3, 1], [0, 0, -1], atol=1e-12)  # image down is world down
    assert frame.stamp == world.time
    assert np.allclose(frame.depth, 3.0, atol=1e-3)  # nothing in view: the far plane


def test_projection_matches_where_objects_appear(world):
    camera = fixed_camera(world, EYE, TARGET, Optics(320, 240, 60.0))
    ball = add_sphere(world, (0.5, 0.0, 1.0), 0.008)
    for centre in [(0.5, 0.1, 1.05), (0.6, -0.15, 0.9), (0.45, 0.12, 0.92)]:
        p.resetBasePositionAndOrientation(ball, centre, [0, 0, 0, 1], physicsClientId=world.client)
        frame = camera.capture()
        rows, cols = np.nonzero(camera.truth_segmentation() == ball)
        u, v, _ = frame.world_to_pixel(np.array(centre))
        assert cols.mean() == pytest.approx(u, abs=0.35)
        assert rows.mean() == pytest.approx(v, abs=0.35)


def test_depth_is_metric_along_the_optical_axis(world):
    """A wall facing the camera reads its distance at every pixel; points fall back onto it."""
    camera = fixed_camera(world, EYE, TARGET, Optics(320, 240, 60.0))
    half = [0.01, 0.1, 0.08]
    wall = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=world.client),
                             p.createVisualShape(p.GEOM_BOX, halfExtents=half, physicsClientId=world.client),
                             [0.61, 0.05, 1.02], physicsClientId=world.client)
    frame = camera.capture()
    rows, cols = np.nonzero(camera.truth_segmentation() == wall)
    assert len(rows) > 1000
    np.testing.assert_allclose(frame.depth[rows, cols], 0.6, atol=5e-4)
    points = np.array([frame.pixel_to_world(c, r) for r, c in zip(rows[::40], cols[::40])])
    np.testing.assert_allclose(points[:, 0], 0.6, atol=5e-4)
    assert points[:, 1].min() >= 0.05 - 0.1 - 0.004 and points[:, 1].max() <= 0.05 + 0.1 + 0.004


def test_depth_of_a_sphere(world):
    """Sphere pixels back-project onto the sphere (within the renderer's tessellation, ~2.5 mm at r = 5 cm)."""
    centre, radius = np.array([0.55, 0.08, 0.95]), 0.05
    camera = fixed_camera(world, EYE, TARGET, Optics(320, 240, 60.0))
    ball = add_sphere(world, centre, radius)
    frame = camera.capture()
    u, v, z_centre = frame.world_to_pixel(centre)
    u, v = round(u), round(v)
    assert frame.depth[v, u] == pytest.approx(ray_sphere_depth(frame, u, v, centre, radius), abs=3e-3)
    rows, cols = np.nonzero(camera.truth_segmentation() == ball)
    points = np.array([frame.pixel_to_world(c, r) for r, c in zip(rows, cols)])
    on_surface = np.abs(np.linalg.norm(points - centre, axis=1) - radius)
    assert np.median(on_surface) < 3e-3


def test_depth_noise_is_seeded():
    def noisy_capture(seed: int) -> np.ndarray:
        world = SimWorld(seed=seed)
        try:
            camera = fixed_camera(world, EYE, TARGET, Optics(64, 48, 60.0, depth_noise_m=0.002))
            add_sphere(world, (0.5, 0.0, 1.0), 0.1)
            return camera.capture().depth
        finally:
            world.close()

    first, again, other = noisy_capture(4), noisy_capture(4), noisy_capture(5)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    assert np.std(first - other) == pytest.approx(0.002 * math.sqrt(2), rel=0.15)


def test_hand_camera_rides_on_the_flange(world, arm):
    offset = (0.0, 0.07, 0.03)
    camera = hand_camera(arm, offset, Optics(160, 120, 70.0))
    expected = arm.flange_pose() @ ur5.translation(offset)
    frame = camera.capture()
    np.testing.assert_allclose(frame.pose, expected, atol=1e-9)
    # a ball 0.3 m ahead of the camera on its optical axis appears at the principal point
    centre = expected[:3, 3] + 0.3 * expected[:3, 2]
    ball = add_sphere(world, centre, 0.02)
    frame = camera.capture()
    rows, cols = np.nonzero(camera.truth_segmentation() == ball)
    assert (cols.mean(), rows.mean()) == pytest.approx((frame.intrinsics.cx, frame.intrinsics.cy), abs=0.5)
    k = frame.intrinsics
    assert frame.depth[round(k.cy), round(k.cx)] == pytest.approx(0.28, abs=2e-3)
    arm.follow_trajectory([arm.joint_positions() + np.array([0.3, 0, 0, 0, 0, 0])])
    run_until_done(world, arm)
    moved = camera.capture().pose
    np.testing.assert_allclose(moved, arm.flange_pose() @ ur5.translation(offset), atol=1e-9)
    assert np.linalg.norm(moved[:3, 3] - expected[:3, 3]) > 0.05


def test_ground_truth_is_not_part_of_the_camera_interface(world):
    assert not hasattr(Camera, "truth_segmentation")
    camera = fixed_camera(world, EYE, TARGET, Optics(32, 24))
    assert isinstance(camera, Camera) and isinstance(camera, SegmentationTruth)
    with pytest.raises(RuntimeError, match="needs a capture"):
        camera.truth_segmentation()
