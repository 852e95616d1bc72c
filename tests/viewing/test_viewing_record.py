"""``harvest-bt run --record``: frames on the simulated clock, and the same trace with or without it."""

from __future__ import annotations

import json
import math

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image, ImageSequence

from harvest_bt.record import frame_interval
from harvest_bt.runtime import RealTimePacer, Runtime
from harvest_bt.loader import load_mission
from tests.viewing.conftest import harvest_bt


def _run(tree, *args) -> dict:
    done = harvest_bt("run", str(tree), "--json", *args)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_recorded_run_has_the_same_trace_and_a_frame_every_k_ticks(swing_tree, tmp_path):
    plain, recorded, gif = tmp_path / "plain.jsonl", tmp_path / "recorded.jsonl", tmp_path / "run.gif"
    summary = _run(swing_tree, "--trace", str(plain))
    assert _run(swing_tree, "--trace", str(recorded), "--record", str(gif), "--record-fps", "12.5")["ticks"] \
        == summary["ticks"]
    assert plain.read_bytes() == recorded.read_bytes()
    assert summary["ticks"] > 15  # detect, then two motions: the arm did move
    with Image.open(gif) as image:
        frames = [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(image)]
        assert image.info["duration"] == 80 and image.size == (640, 480)
    assert len(frames) == math.ceil(summary["ticks"] / 2)  # 25 Hz ticks, 12.5 fps: ticks 0, 2, 4, ...
    moved = np.abs(frames[0].astype(int) - frames[len(frames) // 2].astype(int)).sum(axis=2) > 30
    assert moved[60:].sum() > 1000  # below the time stamp, the arm is somewhere else mid-swing


def test_an_mp4_from_the_hand_camera(swing_tree, tmp_path):
    plain, recorded, mp4 = tmp_path / "plain.jsonl", tmp_path / "recorded.jsonl", tmp_path / "hand.mp4"
    summary = _run(swing_tree, "--trace", str(plain))
    _run(swing_tree, "--trace", str(recorded), "--record", str(mp4), "--record-camera", "hand", "--record-fps", "25")
    assert plain.read_bytes() == recorded.read_bytes()
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    assert frames == summary["ticks"] and seconds == pytest.approx(summary["ticks"] / 25.0, abs=0.05)


@pytest.mark.parametrize("tick_hz, fps, every", [(25, 10, 2), (25, 12.5, 2), (25, 25, 1), (25, 100, 1), (25, 5, 5),
                                                  (30, 10, 3)])
def test_frame_interval(tick_hz, fps, every):
    assert frame_interval(tick_hz, fps) == every


def test_record_input_errors(swing_tree, tmp_path):
    done = harvest_bt("run", str(swing_tree), "--record", str(tmp_path / "run.avi"), "--record-camera", "wrist",
                      "--record-fps", "0")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"--record: '{tmp_path / 'run.avi'}': the file must end in .gif or .mp4",
        "--record-camera: no camera 'wrist' (choose view, side, top, far, hand, far_camera, hand_camera)",
        "--record-fps: must be positive, got 0"]
    done = harvest_bt("run", str(swing_tree), "--record-camera", "far")
    assert done.returncode == 2 and done.stderr.strip() == "--record-camera: needs --record FILE"
    utility = tmp_path / "utility.yaml"
    utility.write_text("tree: u\nroot: {succeed: {}}\n", encoding="utf-8")
    done = harvest_bt("run", str(utility), "--record", str(tmp_path / "u.gif"))
    assert done.returncode == 2
    assert done.stderr.strip() == "--record: recording needs a simulated robot (a profile with 'simulation:')"


class Observer:
    def __init__(self) -> None:
        self.seen: list[tuple[int, float]] = []

    def on_tick(self, tick: int, t: float) -> None:
        self.seen.append((tick, t))


def test_the_runtime_calls_each_observer_after_every_tick(write_tree):
    mission = load_mission(write_tree("tree: t\nroot: {running: {ticks: 3}}\n"))
    first, second = Observer(), Observer()
    result = Runtime(mission, tick_hz=10.0, observers=[first, second]).run()
    assert result.ticks == 4
    assert first.seen == second.seen == [(0, 0.0), (1, 0.1), (2, 0.2), (3, pytest.approx(0.3))]


def test_the_real_time_pacer_sleeps_until_the_wall_clock_catches_up(monkeypatch):
    wall, sleeps = [100.0], []
    monkeypatch.setattr("harvest_bt.runtime.time.monotonic", lambda: wall[0])

    def sleep(seconds: float) -> None:
        sleeps.append(round(seconds, 6))
        wall[0] += seconds

    monkeypatch.setattr("harvest_bt.runtime.time.sleep", sleep)
    pacer = RealTimePacer(rate=2.0)
    pacer.on_tick(0, 0.0)      # starts the wall clock: no wait
    wall[0] += 0.01            # the tick took 10 ms of wall time
    pacer.on_tick(1, 0.04)     # due 20 ms after the start at twice real time
    wall[0] += 0.05            # a slow tick: 40 ms late
    pacer.on_tick(2, 0.08)     # due at 40 ms, it is 70 ms: no wait
    assert sleeps == [0.01]


class StateHashes:
    """A tick observer that keeps the world's state hash after every tick."""

    def __init__(self, world) -> None:
        self.world, self.hashes = world, []

    def on_tick(self, tick: int, t: float) -> None:
        self.hashes.append(self.world.state_hash())


def test_recording_leaves_the_physics_bit_identical_tick_by_tick(write_tree, tmp_path):
    """The gripper is driven over a fruit (contacts) while the hand camera records every other tick."""
    from harvest_bt.bench.sim import choose_swing
    from harvest_bt.episode import EpisodeConfig, prepare
    from harvest_bt.record import Recorder
    from harvest_bt.robot import Robot

    prepared = prepare(EpisodeConfig(tree=str(write_tree(SWING_TREE_HEAD + "root: {succeed: {}}\n"))))
    robot = Robot(prepared.profile, prepared.scenario, 0)
    try:
        goal = choose_swing(robot).goal
    finally:
        robot.close()
    mission = load_mission(write_tree(SWING_TREE_HEAD + f"""root:
  sequence:
    - set: {{key: there, value: [{goal}]}}
    - move_to: {{trajectory: "{{there}}"}}
    - approach: {{distance_m: 0.08, speed_m_s: 0.08}}
""", "poke.yaml"))
    runs = []
    for record in (False, True):
        robot = Robot(prepared.profile, prepared.scenario, 0)
        try:
            hashes = StateHashes(robot.backend.scene.world)
            recorder = Recorder(robot, str(tmp_path / "poke.gif"), "hand", 12.5, 25.0) if record else None
            observers = [recorder, hashes] if record else [hashes]
            result = Runtime(mission, robot, tick_hz=25.0, observers=observers, max_ticks=90).run()
            if recorder is not None:
                recorder.close()
                assert recorder.frames == math.ceil(result.ticks / 2)
            runs.append((result.status, hashes.hashes))
        finally:
            robot.close()
    assert runs[0] == runs[1] and runs[0][0] == "SUCCESS"
    assert len(set(runs[0][1])) == len(runs[0][1])  # the world moved on every tick


SWING_TREE_HEAD = "tree: poke\nrobot: sim_strawberry\nscenario: strawberry_standard\n"
