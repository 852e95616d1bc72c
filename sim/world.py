"""One simulated episode: a pybullet physics client stepped at a fixed rate, plus a collision client.

The world owns the clocks of the physics (``time``), the seeded random generator every model draws
from, the fruit ground truth (for metrics and tests only, never for perception leaves) and a queue of
domain events (detach, damage, lost, ...) that the runtime drains into the tick trace.

Models that must act every physics step (detachment checks, damage checks, sensor sampling) register
a step hook; they run in registration order after each ``stepSimulation``, so the order is
deterministic.

Bodies at rest may sleep (``allow_sleeping``): bullet then leaves them out of the solver until an awake
body touches them, which is where most of a crop world's step goes otherwise (each dormant fruit's
constraints are solved with 50 iterations every step, to keep it where it is). A sleeping body ignores
applied forces and velocity resets (measured), and bullet puts it to sleep with whatever velocity it
has (``btMultiBody::goToSleep`` only clears a flag). So a model allows sleeping only for a body it has
stopped and holds still, and ``keep_awake``s what it moves or loads itself; a script that pushes a
body should keep it awake first. Bullet waits 2 s of stillness before a body sleeps, and the solver
works on it meanwhile; a body a model has just stopped and holds can be ``put_to_sleep`` at once.

Bullet wakes a sleeping body's island whenever an awake body's bounding box overlaps it (an arm
passing near), and in that step the island's constraints report no force: they were not solved. The
crops' holds read that as a load change and wake their fruit, which is what they want: whatever comes
that near then finds the fruit hanging free, not held rigid.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import hashlib
import math
import os
import struct
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.errors import HarvestBTError


@dataclass
class FruitTruth:
    """Ground truth of one fruit. Metrics and tests read it; perception leaves never do."""

    fruit_id: int
    body: int
    crop: str
    ripe: bool
    attached: bool = True
    damaged: bool = False
    deposited: bool = False
    lost: bool = False
    extra: dict[str, Any] = field(default_factory=dict)


StepHook = Callable[["SimWorld"], None]


def gui_unavailable() -> str | None:
    """Why the pybullet GUI cannot open here, or None if it can.

    On Linux pybullet's GUI needs an X display; without one it ends the whole process (exit 1, from
    C) rather than raise, so this is checked before connecting: DISPLAY must be set and the X
    server must accept a connection.
    """
    if sys.platform in ("darwin", "win32"):
        return None
    display = os.environ.get("DISPLAY")
    if not display:
        return "no display (DISPLAY is not set)"
    library = ctypes.util.find_library("X11")
    try:
        x11 = ctypes.CDLL(library or "libX11.so.6")
    except OSError:
        return "libX11 is not installed"
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = x11.XOpenDisplay(display.encode())
    if not handle:
        return f"cannot open the display '{display}'"
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay(handle)
    return None


SLEEP_MOTION = 1e-4
"""A sleep-enabled body falls asleep once v^2 + omega^2 + its joint rates^2 (SI units) stayed below this
for 2 s (bullet's timeout): about 1 cm/s. Bullet's default, 0.05 (22 cm/s), would freeze a fruit
mid-swing."""
HOLD_FORCE_N = 1e4
"""``hold_still``'s force limit: far above any load a fruit's hold reads (its weight, a push)."""


class SimWorld:
    """A pybullet episode in DIRECT mode (GUI on request) with a fixed physics step.

    Args:
        physics_hz: physics steps per second of simulated time.
        seed: fixes every random choice of the world and its models.
        gui: open the pybullet GUI instead of DIRECT (needs a display: see ``gui_unavailable``).
    """

    def __init__(self, physics_hz: float = 240.0, seed: int = 0, gui: bool = False) -> None:
        self.physics_hz = float(physics_hz)
        self.dt = 1.0 / self.physics_hz
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        if gui:
            reason = gui_unavailable()
            if reason:  # pybullet would end the process from C: refuse first, in one line
                raise HarvestBTError(f"cannot open the pybullet GUI: {reason}")
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        self.collision_client = p.connect(p.DIRECT)
        for cid in (self.client, self.collision_client):
            p.resetSimulation(physicsClientId=cid)
            p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=self.client)
        self.steps = 0
        self.fruits: list[FruitTruth] = []
        self._hooks: list[StepHook] = []
        self._events: list[dict[str, Any]] = []

    @property
    def time(self) -> float:
        """Simulated time in seconds (steps * dt, so it never drifts)."""
        return self.steps * self.dt

    def add_step_hook(self, hook: StepHook) -> None:
        """Call ``hook(world)`` after every physics step, in registration order."""
        self._hooks.append(hook)

    def allow_sleeping(self, body: int) -> None:
        """Let bullet put ``body`` to sleep once it rests (``SLEEP_MOTION``); contact with an awake body
        wakes it. For a body its model holds still (see the module docstring)."""
        p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, sleepThreshold=SLEEP_MOTION,
                         physicsClientId=self.client)

    def put_to_sleep(self, body: int) -> None:
        """``allow_sleeping``, and sleep now: for a body its model stopped and holds (without it bullet
        waits 2 s of stillness, and a fruit near a passing arm was dormant for less than that). Call it
        once the hold has been solved, a step after it was made: a fruit put to sleep in the same step
        kept a hold that was never solved, read no load, and woke the fruit again."""
        p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING | p.ACTIVATION_STATE_SLEEP,
                         sleepThreshold=SLEEP_MOTION, physicsClientId=self.client)

    def hold_still(self, body: int) -> int:
        """Stop ``body`` and hold it where it is with a fixed constraint (up to ``HOLD_FORCE_N``); return
        the constraint. A crop's dormant fruit is held so, until a load on the hold wakes it."""
        pos, orn = p.getBasePositionAndOrientation(body, self.client)
        p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        hold = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0), pos,
                                  childFrameOrientation=orn, physicsClientId=self.client)
        p.changeConstraint(hold, maxForce=HOLD_FORCE_N, physicsClientId=self.client)
        return hold

    def keep_awake(self, body: int) -> None:
        """Wake ``body`` and keep it awake: for a body its model moves or loads itself (a reset pose, a
        spring force), which a sleeping body would ignore."""
        p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_WAKE_UP | p.ACTIVATION_STATE_DISABLE_SLEEPING,
                         physicsClientId=self.client)

    def step(self, n: int = 1) -> None:
        client, hooks = self.client, self._hooks
        for _ in range(n):
            p.stepSimulation(client)             # positional: pybullet looks keywords up by name on every call
            self.steps += 1
            for hook in hooks:
                hook(self)

    def advance_to(self, t: float) -> None:
        """Step until the physics time reaches at least ``t``, so a sensor sampled at ``t`` has its
        frame ready for the tick at ``t`` (rounding to the nearest step left 2 of 5 ticks of a 25 Hz loop
        over 240 Hz physics a step short of their frame)."""
        target = math.ceil(t * self.physics_hz - 1e-6)
        if target > self.steps:
            self.step(target - self.steps)

    def emit(self, event: str, **fields: Any) -> None:
        """Queue a world event (detach, damage, lost, ...) for the tick trace, as node ``world``."""
        self._events.append({"node": "world", "event": event, "t": round(self.time, 6), **fields})

    def drain_events(self) -> list[dict[str, Any]]:
        events, self._events = self._events, []
        return events

    def state_hash(self) -> str:
        """SHA-256 over every body's pose and velocity and every joint state: equal worlds, equal hash."""
        digest = hashlib.sha256()
        for i in range(p.getNumBodies(physicsClientId=self.client)):
            body = p.getBodyUniqueId(i, physicsClientId=self.client)
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
            lin, ang = p.getBaseVelocity(body, physicsClientId=self.client)
            digest.update(struct.pack("<13d", *pos, *orn, *lin, *ang))
            for j in range(p.getNumJoints(body, physicsClientId=self.client)):
                q, qd = p.getJointState(body, j, physicsClientId=self.client)[:2]
                digest.update(struct.pack("<2d", q, qd))
        return digest.hexdigest()

    def close(self) -> None:
        for cid in (self.client, self.collision_client):
            if p.isConnected(cid):
                p.disconnect(cid)
