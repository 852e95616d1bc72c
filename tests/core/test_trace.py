"""The tick trace: record shapes, determinism, faults and crash safety."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest
from py_trees.common import Status

from harvest_bt.leaf import Leaf
from harvest_bt.loader import load_mission
from harvest_bt.registry import REGISTRY
from harvest_bt.runtime import Runtime
from harvest_bt.testing import run_tree
from harvest_bt.trace import TraceWriter, read_trace

TREE = """
tree: traced
params: {n: 2}
root:
  sequence:
    - log: {message: start}
    - retry:
        sequence:
          - running: {ticks: $n}
          - fail: {}
      attempts: 2
    - succeed: {}
"""


class Explode(Leaf):
    """Raises a RuntimeFault on its third tick (a driver that lost its connection)."""

    def initialise(self) -> None:
        self.ticks = 0

    def update(self) -> Status:
        self.ticks += 1
        if self.ticks == 3:
            raise self.fault("gripper driver lost its connection")
        return Status.RUNNING


REGISTRY.register("test_explode", Explode)


class RecordingRobot:
    """A stand-in robot that records safe stops."""

    name, scenario, simulated = "recorder", None, True

    def __init__(self) -> None:
        self.drivers, self.stops, self.t = {}, [], []

    def advance_to(self, t: float) -> None:
        self.t.append(t)

    def drain_events(self) -> list:
        return []

    def metrics(self) -> dict:
        return {"harvested": 0}

    def settle(self) -> None:
        return None

    def safe_stop(self, reason: str) -> None:
        self.stops.append(reason)


def test_record_shapes(write_tree):
    trace = run_tree(write_tree(TREE), seed=7)
    header, first, result = trace.records[0], trace.records[1], trace.records[-1]
    assert header["record"] == "header" and header["tree"] == "traced" and header["seed"] == 7
    assert header["params"] == {"n": 2} and "py_trees" in header["versions"]
    assert first == {"tick": 0, "t": 0.0,
                     "nodes": [["sequence/log", "SUCCESS"], ["sequence/retry/sequence/running", "RUNNING"],
                               ["sequence/retry/sequence", "RUNNING"], ["sequence/retry", "RUNNING"],
                               ["sequence", "RUNNING"]],
                     "halted": [], "events": [{"node": "sequence/log", "event": "log", "message": "start"}]}
    assert result == {"record": "result", "status": "FAILURE", "ticks": 6, "sim_time_s": 0.2, "failures": {},
                      "reason": "sequence/retry/sequence/fail failed"}
    assert [r["t"] for r in trace.ticks] == [0.0, 0.04, 0.08, 0.12, 0.16, 0.2]


def test_same_inputs_give_a_byte_identical_trace(write_tree, tmp_path):
    tree = write_tree(TREE)
    for name in ("a.jsonl", "b.jsonl"):
        run_tree(tree, seed=3, trace_file=tmp_path / name)
    assert (tmp_path / "a.jsonl").read_bytes() == (tmp_path / "b.jsonl").read_bytes()


def test_fault_stops_the_robot_safely_and_keeps_the_ticks_before_it(write_tree, tmp_path):
    mission = load_mission(write_tree("tree: t\nroot:\n  sequence: [succeed: {}, test_explode: {}]\n"))
    robot = RecordingRobot()
    writer = TraceWriter(tmp_path / "fault.jsonl")
    result = Runtime(mission, robot, trace=writer).run()
    writer.close()
    assert result.status == "FAULT"
    assert result.reason == "sequence/test_explode: gripper driver lost its connection"
    assert robot.stops == [result.reason]
    records = read_trace(tmp_path / "fault.jsonl")
    assert [r["tick"] for r in records if "tick" in r] == [0, 1]
    assert records[-1]["status"] == "FAULT" and records[-1]["harvested"] == 0
    assert robot.t == [0.0, 0.04, 0.08]  # the simulation advanced to each tick's time first


def test_cli_fault_exits_3_with_one_line(write_tree):
    tree = write_tree("tree: t\nroot:\n  test_explode: {}\n")
    script = textwrap.dedent(f"""
        import sys
        from py_trees.common import Status
        from harvest_bt.leaf import Leaf
        from harvest_bt.registry import REGISTRY
        from harvest_bt.cli import main
        class Explode(Leaf):
            def update(self):
                raise self.fault("tactile sensor stopped sending frames")
        REGISTRY.register("test_explode", Explode)
        sys.exit(main(["run", {str(tree)!r}]))
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 3
    assert done.stderr.strip().splitlines() == [
        "harvest-bt: fault: test_explode: tactile sensor stopped sending frames; the robot was stopped safely"]


def test_a_killed_run_keeps_every_tick_before_the_kill(write_tree, tmp_path):
    tree = write_tree("tree: t\nroot:\n  test_die: {}\n")
    trace = tmp_path / "killed.jsonl"
    script = textwrap.dedent(f"""
        import os, signal
        from py_trees.common import Status
        from harvest_bt.leaf import Leaf
        from harvest_bt.registry import REGISTRY
        from harvest_bt.episode import EpisodeConfig, run_episode
        class Die(Leaf):
            count = 0
            def update(self):
                Die.count += 1
                if Die.count == 6:
                    os.kill(os.getpid(), signal.SIGKILL)   # no cleanup, no flush at exit
                return Status.RUNNING
        REGISTRY.register("test_die", Die)
        run_episode(EpisodeConfig(tree={str(tree)!r}, trace={str(trace)!r}))
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == -9
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    assert records[0]["record"] == "header"
    assert [r["tick"] for r in records[1:]] == [0, 1, 2, 3, 4]


def test_trace_rejects_values_it_cannot_write():
    writer = TraceWriter(keep=True)
    with pytest.raises(TypeError, match="cannot write object to a trace"):
        writer.write({"tick": 0, "events": [object()]})


def test_real_robot_ticks_on_the_wall_clock(write_tree):
    class RealRobot(RecordingRobot):
        simulated = False

    mission = load_mission(write_tree("tree: t\nroot: {running: {ticks: 3}}\n"))
    robot = RealRobot()
    result = Runtime(mission, robot, tick_hz=200.0).run()
    assert result.status == "SUCCESS" and result.ticks == 4
    # Tick k is not taken before k periods of wall time have passed since the first tick.
    assert all(t >= k / 200.0 for k, t in enumerate(robot.t))
    assert result.sim_time_s >= 3 / 200.0
