"""``harvest-bt snapshot``: the initial scene to a PNG of the camera's size, with something in it."""

from __future__ import annotations

import numpy as np
from PIL import Image

from tests.viewing.conftest import harvest_bt


def _image(path) -> np.ndarray:
    with Image.open(path) as image:
        assert image.format == "PNG"
        return np.asarray(image.convert("RGB"))


def _not_blank(rgb: np.ndarray) -> None:
    colours = np.unique(rgb.reshape(-1, 3), axis=0)
    assert len(colours) > 50 and rgb.std() > 10.0
    red = (rgb[:, :, 0] > 150) & (rgb[:, :, 1] < 60) & (rgb[:, :, 2] < 60)
    assert red.sum() > 10  # the ripe strawberries are in the picture


def test_snapshot_of_the_scene_without_a_robot(tmp_path):
    out = tmp_path / "scene.png"
    done = harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(out))
    assert done.returncode == 0, done.stderr
    rgb = _image(out)
    assert rgb.shape == (480, 640, 3)
    _not_blank(rgb)


def test_snapshot_with_the_robot_from_its_far_camera_sized_by_the_scenario(tmp_path):
    out = tmp_path / "far.png"
    done = harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(out), "--robot", "sim_strawberry",
                      "--camera", "far", "--set", "scenario.cameras.far.width=200",
                      "--set", "scenario.cameras.far.height=150", "--seed", "3")
    assert done.returncode == 0, done.stderr
    rgb = _image(out)
    assert rgb.shape == (150, 200, 3)
    _not_blank(rgb)


def test_the_robot_changes_the_picture(tmp_path):
    bare, robot = tmp_path / "bare.png", tmp_path / "robot.png"
    assert harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(bare)).returncode == 0
    assert harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(robot),
                      "--robot", "sim_strawberry").returncode == 0
    assert (np.abs(_image(bare).astype(int) - _image(robot).astype(int)).sum(axis=2) > 30).sum() > 2000


def test_snapshot_input_errors_are_one_located_line_each(tmp_path):
    done = harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(tmp_path / "x.png"),
                      "--camera", "hand")
    assert done.returncode == 2 and done.stderr.strip().splitlines() == [
        "--camera: the hand camera needs a robot: add --robot PROFILE"]
    done = harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(tmp_path / "x.jpg"),
                      "--set", "speed=2")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["--out: '%s': the file must end in .png" % (tmp_path / "x.jpg"),
                                                "--set: 'speed': snapshot takes only scenario.KEY=VALUE"]
    done = harvest_bt("snapshot", "--scenario", "strawberry_standard", "--out", str(tmp_path / "x.png"),
                      "--robot", "sim_strawberry", "--camera", "wrist")
    assert done.returncode == 2 and done.stderr.startswith("--camera: no camera 'wrist' (choose view, side, top, far")
    assert not (tmp_path / "x.png").exists()
