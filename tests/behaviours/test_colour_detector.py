"""The colour-segmentation detector on rendered pybullet scenes (the sim camera, no ground truth)."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from harvest_bt.behaviours.detect.colour import PRESETS, ColourDetector
from harvest_bt.behaviours.detect.detection import fit_sphere
from harvest_bt.sim.crops.strawberry import LEAF_RGBA, RIPE_RGBA, STEM_RGBA, UNRIPE_RGBA
from harvest_bt.sim.drivers.camera import Optics, SimCamera
from harvest_bt.sim.world import SimWorld


def _sphere(world: SimWorld, position, radius, rgba) -> None:
    visual = p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=rgba, physicsClientId=world.client)
    p.createMultiBody(0, -1, visual, position, physicsClientId=world.client)


def _box(world: SimWorld, position, half, rgba) -> None:
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=world.client)
    p.createMultiBody(0, -1, visual, position, physicsClientId=world.client)


def _looking_along_x(height: float):
    """A camera at (0, 0, height) looking along +x, image right = -y, image down = -z."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = (0, -1, 0), (0, 0, -1), (1, 0, 0)
    pose[:3, 3] = (0, 0, height)
    return lambda: pose


@pytest.fixture
def scene():
    world = SimWorld(seed=0)
    ripe = [(0.5, 0.0, 0.5), (0.45, 0.08, 0.45), (0.35, -0.05, 0.42)]
    unripe = [(0.5, -0.07, 0.52)]
    for position in ripe:
        _sphere(world, position, 0.015, RIPE_RGBA)
    for position in unripe:
        _sphere(world, position, 0.014, UNRIPE_RGBA)
    _box(world, (0.40, 0.03, 0.5), (0.01, 0.03, 0.02), LEAF_RGBA)  # hides half of the first ripe fruit
    _box(world, (0.45, 0.12, 0.5), (0.002, 0.002, 0.08), STEM_RGBA)
    yield world, ripe, unripe
    world.close()


def test_finds_ripe_and_unripe_fruit_in_3d_including_a_half_hidden_one(scene):
    world, ripe, unripe = scene
    frame = SimCamera(world, Optics(), _looking_along_x(0.5)).capture()
    found = ColourDetector(PRESETS["strawberry"]).detect(frame)
    assert sorted(d.label for d in found) == ["ripe"] * 3 + ["unripe"]
    for truth, label in [(t, "ripe") for t in ripe] + [(t, "unripe") for t in unripe]:
        nearest = min((d for d in found if d.label == label),
                      key=lambda d: np.linalg.norm(np.subtract(d.position, truth)))
        assert np.linalg.norm(np.subtract(nearest.position, truth)) < 0.003
        assert 0.010 < nearest.radius < 0.017


def test_leaves_and_stems_are_not_fruit(scene):
    world, _, _ = scene
    frame = SimCamera(world, Optics(), _looking_along_x(0.5)).capture()
    found = ColourDetector(PRESETS["strawberry"]).detect(frame)
    assert all(d.position[0] > 0.3 for d in found)
    assert len(found) == 4  # the leaf and the stem add nothing


def test_depth_noise_is_tolerated(scene):
    world, ripe, _ = scene
    frame = SimCamera(world, Optics(depth_noise_m=0.001), _looking_along_x(0.5)).capture()
    found = [d for d in ColourDetector(PRESETS["strawberry"]).detect(frame) if d.label == "ripe"]
    errors = [min(np.linalg.norm(np.subtract(d.position, t)) for d in found) for t in ripe]
    assert len(found) == 3 and max(errors) < 0.006


def test_sphere_fit_recovers_the_centre_from_a_cap():
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    cap = directions[directions[:, 2] < -0.5]  # the third of the sphere facing the camera
    centre, radius = fit_sphere(np.array([0.1, -0.05, 0.6]) + 0.02 * cap)
    assert np.allclose(centre, [0.1, -0.05, 0.6], atol=1e-9) and abs(radius - 0.02) < 1e-9
    assert fit_sphere(np.zeros((5, 3))) is None
