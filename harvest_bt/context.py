"""What a running leaf may use: the runtime's clock, the robot's drivers, events and metrics.

The runtime builds one ``RunContext`` per run and hands it to every leaf at setup. Leaves never look
drivers up globally and never read the wall clock: ``ctx.clock.now`` is simulated time with a
simulated robot and the wall clock (since the first tick) with a real one.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from harvest_bt.errors import HarvestBTError

if TYPE_CHECKING:
    from harvest_bt.robot import Robot


class SimClock:
    """Tick k happens at t = k * period: time advances only when the runtime says so."""

    def __init__(self, period: float) -> None:
        self.period = period
        self.now = 0.0

    def start(self) -> None:
        self.now = 0.0

    def wait_for_tick(self, tick: int) -> None:
        self.now = tick * self.period


class WallClock:
    """For real robots: tick k is due k * period after the first tick; the runtime waits for it."""

    def __init__(self, period: float) -> None:
        self.period = period
        self.now = 0.0
        self._start = 0.0

    def start(self) -> None:
        self._start = time.monotonic()
        self.now = 0.0

    def wait_for_tick(self, tick: int) -> None:
        due = self._start + tick * self.period
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        self.now = time.monotonic() - self._start


Clock = SimClock | WallClock


@dataclass
class RunContext:
    """Per-run services for leaves. ``events`` collects the current tick's domain events."""

    clock: Clock
    robot: Robot | None = None
    seed: int = 0
    params: dict[str, Any] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    metrics: Counter = field(default_factory=Counter)
    failures: Counter = field(default_factory=Counter)
    last_failure: str | None = None

    def emit(self, node: str, event: str, fields: dict[str, Any]) -> None:
        self.events.append({"node": node, "event": event, **fields})

    def driver(self, capability: str) -> Any:
        """The robot's driver for a capability (``"arm"``, ``"gripper"``...)."""
        if self.robot is None or capability not in self.robot.drivers:
            have = sorted(self.robot.drivers) if self.robot else []
            raise HarvestBTError(f"the robot has no '{capability}' capability (it has: {', '.join(have) or 'none'})")
        return self.robot.drivers[capability]

    def count(self, metric: str, amount: float = 1) -> None:
        """Add to a mission metric (``attempted``, ``repositions``...) reported in the result."""
        self.metrics[metric] += amount

    def failure(self, reason: str) -> None:
        """Count a failure reason (``"skipped: not graspable after 3 repositions"``)."""
        self.failures[reason] += 1
