"""``--gui`` without a display is a clean one-line error; ``bench sim`` has its documented shape."""

from __future__ import annotations

import json
import os

import pytest

from harvest_bt.bench import BENCHMARKS
from harvest_bt.bench import sim as bench_sim
from harvest_bt.sim.world import SimWorld, gui_unavailable
from harvest_bt.errors import HarvestBTError
from tests.viewing.conftest import harvest_bt


@pytest.mark.parametrize("display", [None, ":4242"])
def test_gui_without_a_display_exits_2_with_one_line(swing_tree, tmp_path, display):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    if display is not None:
        env["DISPLAY"] = display  # set, but no X server answers there
    trace = tmp_path / "trace.jsonl"
    done = harvest_bt("run", str(swing_tree), "--gui", "--trace", str(trace), env=env)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("--gui: cannot open the pybullet GUI: ")
    assert ("DISPLAY is not set" if display is None else f"cannot open the display '{display}'") in lines[0]
    assert "Traceback" not in done.stderr and done.stdout == "" and not trace.exists()


def test_gui_needs_a_simulated_robot(write_tree):
    done = harvest_bt("run", str(write_tree("tree: u\nroot: {succeed: {}}\n")), "--gui")
    assert done.returncode == 2
    assert done.stderr.strip() == "--gui: the GUI needs a simulated robot (a profile with 'simulation:')"


def test_the_world_refuses_a_gui_it_cannot_open_instead_of_letting_pybullet_exit(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    assert gui_unavailable() == "no display (DISPLAY is not set)"
    with pytest.raises(HarvestBTError, match="cannot open the pybullet GUI: no display"):
        SimWorld(gui=True)


def test_bench_sim_quick_json_shape():
    assert BENCHMARKS["sim"] == "harvest_bt.bench.sim"
    done = harvest_bt("bench", "sim", "--quick", "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    available = {crop for crop, _, _ in bench_sim.available_crops()}
    assert "strawberry" in available
    assert set(result["crops"]) | set(result["not_measured"]) == set(bench_sim.CROPS)
    assert set(result["crops"]) <= available
    assert "strawberry" in result["crops"], result["not_measured"]
    for figures in result["crops"].values():
        assert {"rtf", "bare_rtf", "overhead", "bare_moving_rtf", "model_overhead"} <= set(figures)
        assert figures["rtf"] > 0 and figures["bare_rtf"] > 0 and figures["arm_motions"] >= 2
        assert figures["overhead"] == pytest.approx(figures["bare_rtf"] / figures["rtf"] - 1, abs=0.01)
        assert figures["model_overhead"] == pytest.approx(figures["bare_moving_rtf"] / figures["rtf"] - 1, abs=0.01)
    assert result["crops"]["strawberry"]["near"].startswith("fruit ")


def test_bench_sim_measures_a_crop_only_once_its_profile_and_scenario_exist(monkeypatch):
    monkeypatch.setattr(bench_sim, "CROPS", {**bench_sim.CROPS, "kiwi": ("sim_kiwi", "kiwi_standard"),
                                             "half": ("sim_strawberry", "half_standard")})
    crops = {crop for crop, _, _ in bench_sim.available_crops()}
    assert "strawberry" in crops and not {"kiwi", "half"} & crops


def test_the_bare_baseline_keeps_the_pepper_jaws_on_their_slides():
    """Without the servo's hook the jaws are free; the baseline holds them where they start, so a swing of
    the arm stepped bare leaves them open on the gripper (unheld they flew off along their slides)."""
    import numpy as np
    import pybullet as p

    from harvest_bt.robot import Robot, load_profile, packaged
    from harvest_bt.sim import ur5

    profile_name, scenario = bench_sim.CROPS["sweet_pepper"]
    robot = Robot(load_profile(packaged("harvest_bt.robots", profile_name)), scenario, bench_sim.SEED)
    try:
        world, arm = robot.backend.scene.world, robot.drivers["arm"]
        jaws = robot.drivers["gripper"].model
        bench_sim._hold_free_tool_joints(robot)
        home = arm.home
        goal = home + np.array([-1.5, 0.6, 0.6, -0.8, 0.3, -1.5])
        for k in range(480):  # one swing there and back in 2 s, as _bare drives it
            q = home + (goal - home) * (0.5 - 0.5 * np.cos(2.0 * np.pi * k / 480))
            p.setJointMotorControlArray(arm.body, list(arm.model.joints), p.POSITION_CONTROL, targetPositions=q.tolist(),
                                        forces=ur5.MAX_TORQUE.tolist(), physicsClientId=world.client)
            p.stepSimulation(physicsClientId=world.client)
        q_jaws, _ = jaws.joint_state()
        assert np.all(np.abs(q_jaws) < 1e-3), q_jaws
    finally:
        robot.close()
