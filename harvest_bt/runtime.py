"""Run a mission: one tick per control period on the runtime's clock, traced tick by tick.

Tick k happens at t = k * period (t = 0 first). With a simulated robot the clock is simulated time
and the simulation advances by one period between ticks; with a real robot it is the wall clock. A
run ends when the root returns SUCCESS or FAILURE, or after ``max_ticks`` (UNFINISHED). A fault (a
driver, sensor or leaf raising) halts the tree, stops the robot safely and ends the run with FAULT
and a one-line reason; the trace keeps every tick before it.

Tick observers (``observers=``) watch a run without taking part in it: after every tick the runtime
calls ``observer.on_tick(tick, t)``; an observer must not change the world or the tree (the
recorder of ``--record`` renders the world, ``RealTimePacer`` paces a ``--gui`` run to the wall
clock), so a run gives the same trace with or without them.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, Protocol

import py_trees
from py_trees.common import Status

from harvest_bt.build import Substitute, build
from harvest_bt.context import RunContext, SimClock, WallClock
from harvest_bt.errors import RuntimeFault
from harvest_bt.loader import Mission
from harvest_bt.trace import TraceWriter

DEFAULT_TICK_HZ = 25.0
DEFAULT_MAX_TICKS = 15_000


@dataclass
class RunResult:
    """How a run ended. ``summary()`` is what ``harvest-bt run --json`` prints."""

    status: str  # SUCCESS, FAILURE, UNFINISHED or FAULT
    ticks: int
    sim_time_s: float
    wall_s: float
    metrics: dict[str, Any] = field(default_factory=dict)
    failures: dict[str, int] = field(default_factory=dict)
    reason: str | None = None

    def summary(self) -> dict[str, Any]:
        out = {"status": self.status, "ticks": self.ticks, "sim_time_s": self.sim_time_s,
               "wall_s": round(self.wall_s, 4), **self.metrics, "failures": self.failures}
        if self.reason:
            out["reason"] = self.reason
        return out


class TickObserver(Protocol):
    """Called after every tick with the tick's number and its time on the runtime's clock."""

    def on_tick(self, tick: int, t: float) -> None: ...


class RealTimePacer:
    """A tick observer that holds a simulated run back to real time (``rate`` times it), for watching.

    It sleeps until the wall clock since the first tick has caught up with ``t / rate``; a run
    slower than that is not held back. It reads no state and changes none.
    """

    def __init__(self, rate: float = 1.0) -> None:
        self.rate = rate
        self._start: float | None = None

    def on_tick(self, tick: int, t: float) -> None:
        now = time.monotonic()
        if self._start is None:
            self._start = now - t / self.rate
        delay = self._start + t / self.rate - now
        if delay > 0:
            time.sleep(delay)


def versions() -> dict[str, str]:
    found = {"python": platform.python_version()}
    for package in ("harvest-bt", "py_trees", "pybullet", "ompl"):
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            continue
    return found


class Runtime:
    """Ticks one mission on one robot (or none, for trees of utility leaves)."""

    def __init__(self, mission: Mission, robot: Any = None, *, tick_hz: float = DEFAULT_TICK_HZ,
                 seed: int = 0, trace: TraceWriter | None = None, substitute: Substitute | None = None,
                 max_ticks: int = DEFAULT_MAX_TICKS, observers: Sequence[TickObserver] = ()) -> None:
        self.mission = mission
        self.robot = robot
        self.period = 1.0 / tick_hz
        self.tick_hz = tick_hz
        self.seed = seed
        self.max_ticks = max_ticks
        self.trace = trace or TraceWriter()
        self.observers = tuple(observers)
        simulated = robot is None or robot.simulated
        clock = SimClock(self.period) if simulated else WallClock(self.period)
        self.ctx = RunContext(clock=clock, robot=robot, seed=seed, params=dict(mission.params))
        py_trees.blackboard.Blackboard.clear()  # py_trees keeps one blackboard per process
        self.root = build(mission.root, substitute)
        py_trees.trees.setup(self.root, ctx=self.ctx)
        self._ticked: list[py_trees.behaviour.Behaviour] = []

    def header(self) -> dict[str, Any]:
        return {"record": "header", "tree": self.mission.name, "file": self.mission.file,
                "robot": getattr(self.robot, "name", None), "scenario": getattr(self.robot, "scenario", None),
                "seed": self.seed, "tick_hz": self.tick_hz, "params": self.mission.params,
                "versions": versions()}

    def run(self) -> RunResult:
        tracing = self.trace.active
        if tracing:
            self.trace.write(self.header())
        clock, robot, root, observers = self.ctx.clock, self.robot, self.root, self.observers
        running: list[py_trees.behaviour.Behaviour] = []
        status, reason, tick = "UNFINISHED", None, 0
        clock.start()
        wall_start = time.perf_counter()
        try:
            for tick in range(self.max_ticks):
                clock.wait_for_tick(tick)
                if robot is not None:
                    robot.advance_to(clock.now)
                running = self._tick(tick, running, tracing)
                for observer in observers:
                    observer.on_tick(tick, clock.now)
                if root.status in (Status.SUCCESS, Status.FAILURE):
                    status = root.status.value
                    reason = self._failed_leaf() if root.status is Status.FAILURE else None
                    break
            else:
                tick = self.max_ticks - 1
                reason = f"no result after {self.max_ticks} ticks"
        except Exception as exc:  # any fault at run time stops the robot, whatever raised it
            status, reason = "FAULT", _one_line(exc)
            self._stop_safely(reason)
        wall = time.perf_counter() - wall_start
        self._settle(clock.now, tracing)
        result = RunResult(status, tick + 1, round(clock.now, 6), wall, self._metrics(),
                           dict(sorted(self.ctx.failures.items())), reason)
        if tracing:
            record = {"record": "result", **result.summary()}
            del record["wall_s"]  # no wall-clock values: the same inputs give the same trace
            self.trace.write(record)
        return result

    def _tick(self, tick: int, running: list, tracing: bool) -> list:
        """Tick the tree once; return the nodes RUNNING afterwards (to find the next tick's halts)."""
        ctx = self.ctx
        ctx.events = self.robot.drain_events() if self.robot is not None else []
        ticked = self._ticked = []
        if tracing:
            nodes = []
            for node in self.root.tick():
                ticked.append(node)
                nodes.append([node.trace_path, node.status.value])
            was_running = running + [n for n, (_, s) in zip(ticked, nodes) if s == "RUNNING" and n not in running]
            halted = [n.trace_path for n in was_running if n.status is Status.INVALID]
            self.trace.write({"tick": tick, "t": round(ctx.clock.now, 6), "nodes": nodes, "halted": halted,
                              "events": ctx.events})
        else:
            for node in self.root.tick():
                ticked.append(node)
        return [n for n in dict.fromkeys(running + ticked) if n.status is Status.RUNNING]

    def _failed_leaf(self) -> str | None:
        """Why the root failed: the last leaf that returned FAILURE on the last tick (earlier ones
        were handled, by a selector say; the last is the one the root's failure came from)."""
        for node in reversed(self._ticked):
            if not node.children and node.status is Status.FAILURE:
                detail = f": {node.feedback_message}" if node.feedback_message else ""
                return f"{node.trace_path} failed{detail}"
        return None

    def _settle(self, now: float, tracing: bool) -> None:
        """Let the simulation bring released fruits to rest, so the result counts them; its world
        events go into a ``settle`` record (not a tick: the tree no longer runs)."""
        events = self.robot.settle() if self.robot is not None else None
        if events is not None and tracing:
            self.trace.write({"record": "settle", "t": round(now, 6), "events": events})

    def _metrics(self) -> dict[str, Any]:
        metrics = dict(self.ctx.metrics)
        if self.robot is not None:
            metrics.update(self.robot.metrics())
        return dict(sorted(metrics.items()))

    def _stop_safely(self, reason: str) -> None:
        try:
            self.root.stop(Status.INVALID)
        finally:
            if self.robot is not None:
                self.robot.safe_stop(reason)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    message = text[0] if text else ""
    if isinstance(exc, RuntimeFault):
        return message
    return f"{type(exc).__name__}: {message}" if message else type(exc).__name__
