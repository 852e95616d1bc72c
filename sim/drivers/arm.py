"""SimArm: the ``Arm`` interface on the pybullet UR5, moving in simulated time.

Every motion is turned into a timed joint path (``trajectory.TimedPath``) when it is commanded;
a world step hook then sets the position-control targets (and feed-forward velocities) after
every physics step where they change (sampled in plain floats, bit for bit as ``TimedPath.sample``),
so the arm moves with simulated time whatever the tick rate. Cartesian lines and tool rotations
are solved with the analytic IK every 2 mm / 1 deg along the way, nearest the previous solution,
and timed so that neither the TCP speed nor any joint speed limit is exceeded.

A motion fails, with a reason naming what happened, when:

* a waypoint lies beyond a joint limit, or a Cartesian pose needs a joint beyond its limit;
* a Cartesian pose is out of reach, or the IK branch would jump (a singularity on the line);
* an arm link presses on anything but its mounted tool (the gripper's own contacts with the fruit
  and leaves are the gripper's business, not the arm's); the arm then holds where it is. ``retreat``
  then backs out along the commanded joint path of the last moves (kept for ``TRAIL_S``), and the
  bodies it is touching when it starts do not stop it until it has left them;
* the arm has not settled on the goal ``settle_timeout`` seconds after the path's end.

A command that fails at once (a bad waypoint, an unreachable line) leaves the arm holding where it
is. Joint speeds are also capped physically at 180 deg/s (``maxJointVelocity``), as the UR5's
motors are, so the position controller cannot overshoot the limit at a sharp corner of a path.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.robots.interfaces.arm import Arm, Frame, MotionState, MotionStatus
from harvest_bt.sim import ur5
from harvest_bt.sim.collision import CollisionWorld
from harvest_bt.sim.drivers.trajectory import TimedPath, segment_durations
from harvest_bt.sim.world import SimWorld

HOME = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)
LINE_STEP_M = 0.002
TURN_STEP_RAD = math.radians(1.0)
MAX_IK_JUMP_RAD = 0.25
MOTOR_POSITION_GAIN, MOTOR_VELOCITY_GAIN = 0.1, 1.0
"""pybullet's default gains of a position-control motor (given explicitly to pass its arguments positionally)."""
TRAIL_S = 10.0
"""How much of the arm's recent motion ``retreat`` can go back along (s of motion)."""
TRAIL_DT_S = 0.04
"""Spacing of the kept commanded positions along it."""


@dataclass(frozen=True)
class SimArmParams:
    """Parameters of the simulated UR5 (the robot profile's ``arm:`` block).

    Args:
        tool_offset_m: flange-to-TCP distance along the tool axis (the gripper's length).
        home_deg: joint positions at the start of an episode, in degrees.
        speed_fraction: fraction of the 180 deg/s joint limit that motions are timed for.
        ramp_s: time to reach full speed from rest (and to stop) along a path.
        settle_tolerance_rad: largest joint error at which a motion counts as arrived.
        settle_timeout_s: how long after the path's end the arm may take to settle.
        envelope_radius_m, envelope_length_m: the gripper's stand-in (a cylinder from the flange) in
            the planning collision copy; length 0 leaves the flange bare.
        approach_envelope_radius_m: the stand-in's radius at the fruit (``is_valid(..., approach=True)``:
            the final approach with the pads pre-closed, the bend with them closed on the fruit);
            0: the same as ``envelope_radius_m``.
        contact_force_n: normal force above which an arm link's contact is a collision.
        contact_tolerance_m: penetration depth above which a contact is a collision whatever its force.
    """

    tool_offset_m: float = 0.0
    home_deg: tuple[float, ...] = tuple(math.degrees(v) for v in HOME)
    speed_fraction: float = 1.0
    ramp_s: float = 0.2
    settle_tolerance_rad: float = 0.005
    settle_timeout_s: float = 1.0
    envelope_radius_m: float = 0.05
    envelope_length_m: float = 0.0
    approach_envelope_radius_m: float = 0.0
    contact_force_n: float = 0.5
    contact_tolerance_m: float = 0.0005

    def __post_init__(self) -> None:
        if len(self.home_deg) != 6:
            raise ValueError(f"home_deg needs 6 joint angles, got {len(self.home_deg)}")
        if not 0.0 < self.speed_fraction <= 1.0:
            raise ValueError(f"speed_fraction must be in (0, 1], got {self.speed_fraction}")
        if min(self.tool_offset_m, self.envelope_length_m, self.approach_envelope_radius_m) < 0.0 \
                or min(self.ramp_s, self.settle_timeout_s) <= 0.0:
            raise ValueError("tool_offset_m, envelope_length_m and approach_envelope_radius_m must be >= 0, "
                             "ramp_s and settle_timeout_s > 0")


class _Sampler:
    """``TimedPath.sample`` in plain Python floats, for the per-step hook: no numpy allocations.

    It evaluates the same expressions in the same order on the same doubles (the knots, the waypoint
    differences and their rates are computed once, elementwise, as numpy would per call), so every
    sample equals ``TimedPath.sample``'s bit for bit.
    """

    __slots__ = ("knots", "points", "deltas", "rates", "last", "nominal", "ramp", "accel", "duration",
                 "peak_t", "end_t", "rest", "fixed")

    def __init__(self, path: TimedPath) -> None:
        self.knots = path.knots.tolist()
        self.points = path.waypoints.tolist()
        self.nominal, self.ramp, self.duration = path.nominal, path.ramp, path.duration
        self.accel = 1.0 / self.ramp
        self.peak_t = min(self.ramp, self.duration / 2.0)
        self.end_t = self.duration - self.peak_t
        self.last = len(self.knots) - 2
        self.deltas, self.rates = [], []
        for k in range(max(self.last + 1, 0)):
            span = self.knots[k + 1] - self.knots[k]
            delta = [b - a for a, b in zip(self.points[k], self.points[k + 1])]
            self.deltas.append(delta)
            self.rates.append([d / span for d in delta])
        self.rest = [0.0] * len(self.points[-1])
        self.fixed = self.last < 0        # a single waypoint: hold it

    def sample(self, t: float) -> tuple[list[float], list[float], float]:
        """Joint positions, joint velocities and progress at real time t (as ``TimedPath.sample``)."""
        if self.fixed:
            return self.points[-1], self.rest, 1.0
        accel = self.accel
        if t >= self.duration:
            s, rate = self.nominal, 0.0
        elif t <= 0.0:
            s, rate = 0.0, 0.0
        elif t < self.peak_t:
            s, rate = 0.5 * accel * t * t, accel * t
        elif t > self.end_t:
            left = self.duration - t
            s, rate = self.nominal - 0.5 * accel * left * left, accel * left
        else:
            s, rate = 0.5 * self.ramp + (t - self.ramp), 1.0
        knots = self.knots
        k = min(bisect_right(knots, s) - 1, self.last)
        frac = (s - knots[k]) / (knots[k + 1] - knots[k])
        q = [a + frac * d for a, d in zip(self.points[k], self.deltas[k])]
        qd = [v * rate for v in self.rates[k]]
        return q, qd, s / self.nominal if self.nominal > 0 else 1.0


@dataclass
class _Motion:
    motion_id: int
    path: TimedPath
    start: float
    goal: np.ndarray
    progress: float = 0.0
    sampler: _Sampler | None = None
    goal_list: list[float] | None = None
    retreat: bool = False
    """A way back (``retreat``): not recorded as a way to go back along."""
    escape: set[int] = field(default_factory=set)
    """Bodies touched when a retreat started: not collisions until the arm has left them."""

    def __post_init__(self) -> None:
        self.sampler = _Sampler(self.path)
        self.goal_list = self.goal.tolist()


class SimArm(Arm):
    """A pybullet UR5 with a fixed base at the world pose ``base`` (see ``ur5.base_transform``).

    Args:
        world: the episode; the arm registers a step hook on it.
        base: 4x4 world pose of the arm's base frame.
        params: tool offset, home pose, timing and tolerances.
        supports: bodies the base stands on (floor, pedestal); contacts with them are not collisions.
    """

    def __init__(self, world: SimWorld, base: np.ndarray, params: SimArmParams | None = None,
                 supports: Sequence[int] = ()) -> None:
        self.world = world
        self.params = params or SimArmParams()
        self.kinematics = ur5.UR5Kinematics(base, self.params.tool_offset_m)
        self._home = np.radians(self.params.home_deg)
        self.model = ur5.load_ur5(world.client, self.kinematics.base, self.params.tool_offset_m, q=self._home)
        self.body = self.model.body
        self._joints = list(self.model.joints)
        for j in self._joints:  # the motors' top speed: no joint ever exceeds 180 deg/s
            p.changeDynamics(self.body, j, maxJointVelocity=float(ur5.MAX_SPEED[j]), physicsClientId=world.client)
        self._velocity = ur5.MAX_SPEED * self.params.speed_fraction
        self._allowed: set[int] = set()
        self._supports = tuple(supports)
        self._planning: CollisionWorld | None = None
        self._link_names = {-1: "base_link", **{i: n for i, n in enumerate(ur5.LINK_NAMES)}}
        for body in supports:
            p.setCollisionFilterPair(self.body, body, -1, -1, 0, physicsClientId=world.client)
        self._motion: _Motion | None = None
        self._status = MotionStatus(MotionState.IDLE)
        self._next_id = 0
        self._torques = ur5.MAX_TORQUE.tolist()
        self._gains = ([MOTOR_POSITION_GAIN] * len(self._joints), [MOTOR_VELOCITY_GAIN] * len(self._joints))
        self._target: tuple[list[float], list[float]] | None = None   # the motors' targets now
        self._trail: deque[list[float]] = deque(maxlen=int(TRAIL_S / TRAIL_DT_S))   # commanded q, oldest first
        self._trail_next = 0.0
        self._command(self._home, np.zeros(6))
        world.add_step_hook(self._on_step)

    # ---------------------------------------------------------------------------------------------
    # Arm interface: description and kinematics

    @property
    def joint_names(self) -> tuple[str, ...]:
        return ur5.JOINT_NAMES

    @property
    def lower_limits(self) -> np.ndarray:
        return self.kinematics.lower.copy()

    @property
    def upper_limits(self) -> np.ndarray:
        return self.kinematics.upper.copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        return ur5.MAX_SPEED.copy()

    @property
    def base(self) -> np.ndarray:
        """World pose of the base frame."""
        return self.kinematics.base.copy()

    @property
    def home(self) -> np.ndarray:
        """The joint positions the episode started in."""
        return self._home.copy()

    def joint_positions(self) -> np.ndarray:
        states = p.getJointStates(self.body, self._joints, physicsClientId=self.world.client)
        return np.array([s[0] for s in states])

    def joint_velocities(self) -> np.ndarray:
        states = p.getJointStates(self.body, self._joints, physicsClientId=self.world.client)
        return np.array([s[1] for s in states])

    def fk(self, q: Sequence[float] | np.ndarray) -> np.ndarray:
        return self.kinematics.fk(np.asarray(q, dtype=float))

    def ik(self, pose: np.ndarray, seed: Sequence[float] | np.ndarray | None = None) -> list[np.ndarray]:
        return self.kinematics.ik(pose, self.joint_positions() if seed is None else seed)

    def flange_pose(self) -> np.ndarray:
        """World pose of the flange as pybullet has it now (mounted tools and cameras hang on it)."""
        state = p.getLinkState(self.body, self.model.flange_link, computeForwardKinematics=True,
                               physicsClientId=self.world.client)
        return ur5.pose_matrix(state[4], state[5])

    # ---------------------------------------------------------------------------------------------
    # Arm interface: motions

    def follow_trajectory(self, waypoints: Sequence[Sequence[float]] | np.ndarray) -> int:
        points = np.asarray(waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != 6 or len(points) == 0 or not np.isfinite(points).all():
            return self._fail_now(f"a trajectory needs finite waypoints of 6 joints, got shape {points.shape}")
        reason = self._limit_violation(points)
        if reason:
            return self._fail_now(reason)
        path = np.vstack([self.joint_positions(), points])
        return self._start(path, segment_durations(path, self._velocity))

    def move_linear(self, direction: Sequence[float] | np.ndarray, distance: float, speed: float,
                    frame: Frame = "world") -> int:
        axis = np.asarray(direction, dtype=float)
        norm = float(np.linalg.norm(axis))
        if norm < 1e-9 or distance < 0.0 or speed <= 0.0:
            return self._fail_now("move_linear needs a non-zero direction, distance >= 0 and speed > 0")
        q0 = self.joint_positions()
        start = self.fk(q0)
        if frame == "tool":
            axis = start[:3, :3] @ axis
        axis = axis / norm
        n = max(1, math.ceil(distance / LINE_STEP_M))
        poses = []
        for k in range(1, n + 1):
            pose = start.copy()
            pose[:3, 3] += axis * distance * k / n
            poses.append(pose)
        return self._start_cartesian(q0, poses, np.full(n, distance / n / speed), "line")

    def rotate_tool(self, axis: Sequence[float] | np.ndarray, angle: float, speed: float) -> int:
        unit = np.asarray(axis, dtype=float)
        norm = float(np.linalg.norm(unit))
        if norm < 1e-9 or speed <= 0.0:
            return self._fail_now("rotate_tool needs a non-zero axis and speed > 0")
        unit = unit / norm
        q0 = self.joint_positions()
        start = self.fk(q0)
        n = max(1, math.ceil(abs(angle) / TURN_STEP_RAD))
        poses = [start @ _rotation(unit, angle * k / n) for k in range(1, n + 1)]
        return self._start_cartesian(q0, poses, np.full(n, abs(angle) / n / speed), "rotation")

    def retreat(self, seconds: float) -> int:
        if seconds <= 0.0:
            return self._fail_now("retreat needs seconds > 0")
        back = min(len(self._trail), int(round(seconds / TRAIL_DT_S)))
        if back == 0:
            return self._fail_now("retreat: the arm has not moved")
        points = [self._trail.pop() for _ in range(back)]       # newest first: the way back
        escape = {c[2] for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.world.client)} - {self.body}
        path = np.vstack([self.joint_positions(), np.asarray(points)])
        motion_id = self._start(path, segment_durations(path, self._velocity))
        self._motion.retreat, self._motion.escape = True, escape
        return motion_id

    def status(self) -> MotionStatus:
        return self._status

    def progress(self) -> float:
        if self._motion is not None:
            return self._motion.progress
        return 1.0 if self._status.state is MotionState.SUCCEEDED else 0.0

    def stop(self) -> None:
        if self._motion is not None:
            done = self._motion.progress
            self._status = MotionStatus(MotionState.IDLE, f"stopped at {done:.0%}", self._motion.motion_id)
            self._motion = None
        self._command(self.joint_positions(), np.zeros(6))

    def safe_stop(self) -> None:
        """Runtime hook: halt the arm (the driver contract's safe stop)."""
        self.stop()

    # ---------------------------------------------------------------------------------------------
    # Tools

    def mount(self, body: int, offset: np.ndarray | None = None, max_force: float = 2000.0) -> int:
        """Fix ``body`` (a gripper) to the flange at ``offset`` (flange frame); return the constraint id.

        The body's base is moved onto the flange first; its collisions with the arm are switched off
        and its contacts never count as arm collisions.
        """
        client = self.world.client
        local = np.eye(4) if offset is None else np.asarray(offset, dtype=float)
        pose = self.flange_pose() @ local
        p.resetBasePositionAndOrientation(body, pose[:3, 3].tolist(), ur5.quaternion(pose[:3, :3]),
                                          physicsClientId=client)
        constraint = p.createConstraint(
            self.body, self.model.flange_link, body, -1, p.JOINT_FIXED, [0, 0, 0],
            parentFramePosition=local[:3, 3].tolist(), childFramePosition=[0, 0, 0],
            parentFrameOrientation=ur5.quaternion(local[:3, :3]), physicsClientId=client)
        p.changeConstraint(constraint, maxForce=max_force, physicsClientId=client)
        self.allow_contact(body)
        for link in range(-1, p.getNumJoints(self.body, physicsClientId=client)):
            for other in range(-1, p.getNumJoints(body, physicsClientId=client)):
                p.setCollisionFilterPair(self.body, body, link, other, 0, physicsClientId=client)
        return constraint

    def collision_world(self) -> CollisionWorld:
        """The planning collision copy of this arm's world, built on first use and synced on every call.

        Mounted tools are left out (the envelope stands in for the gripper) and the base's supports
        are filtered; build it after the crop and the gripper exist.
        """
        if self._planning is None:
            prm, envelope, approach = self.params, None, None
            if prm.envelope_length_m > 0.0:
                envelope = ur5.ToolEnvelope(prm.envelope_radius_m, prm.envelope_length_m)
                if prm.approach_envelope_radius_m > 0.0:
                    approach = ur5.ToolEnvelope(prm.approach_envelope_radius_m, prm.envelope_length_m)
            self._planning = CollisionWorld.for_arm(self, envelope, exclude=self._allowed, supports=self._supports,
                                                    approach_envelope=approach)
        else:
            self._planning.sync()
        return self._planning

    def allow_contact(self, body: int) -> None:
        """Contacts of the arm with ``body`` (a mounted tool, a held fruit) are not collisions."""
        self._allowed.add(body)

    # ---------------------------------------------------------------------------------------------
    # Internals

    def _limit_violation(self, points: np.ndarray) -> str:
        low, high = self.kinematics.lower, self.kinematics.upper
        bad = np.argwhere((points < low - 1e-9) | (points > high + 1e-9))
        if len(bad) == 0:
            return ""
        k, j = (int(v) for v in bad[0])
        return (f"joint limit: waypoint {k} has {ur5.JOINT_NAMES[j]} = {points[k, j]:.3f} rad, "
                f"outside [{low[j]:.3f}, {high[j]:.3f}]")

    def _start_cartesian(self, q0: np.ndarray, poses: list[np.ndarray], tcp_durations: np.ndarray,
                         what: str) -> int:
        path = [q0]
        for k, pose in enumerate(poses):
            where = f"at {k / len(poses):.0%} of its length ({np.round(pose[:3, 3], 3).tolist()})"
            q, reason = self._continue(pose, path[-1])
            if reason:
                return self._fail_now(reason.format(what=what, where=where))
            path.append(q)
        points = np.array(path)
        return self._start(points, segment_durations(points, self._velocity, tcp_durations))

    def _continue(self, pose: np.ndarray, previous: np.ndarray) -> tuple[np.ndarray, str]:
        """The IK solution that continues the path from ``previous`` (whole turns unwrapped), or why not."""
        unbounded = np.full(6, np.inf)
        candidates = [ur5.wrap_to_limits(raw, previous, -unbounded, unbounded)
                      for raw in self.kinematics.ik_raw(pose, q6_hint=float(previous[5]))]
        if not candidates:
            return previous, "unreachable: the {what} leaves the workspace {where}"
        q = min(candidates, key=lambda c: float(np.abs(c - previous).max()))
        jump = float(np.abs(q - previous).max())
        if jump > MAX_IK_JUMP_RAD:
            return previous, f"singularity: the {{what}} needs a {jump:.2f} rad joint jump {{where}}"
        if self._limit_violation(q[None, :]):
            return previous, "joint limit: the {what} leaves the joint limits {where}"
        return q, ""

    def _start(self, points: np.ndarray, durations: np.ndarray) -> int:
        motion_id = self._new_id()
        path = TimedPath.build(points, durations, self.params.ramp_s)
        self._motion = _Motion(motion_id, path, self.world.time, path.waypoints[-1].copy())
        self._status = MotionStatus(MotionState.MOVING, "", motion_id)
        return motion_id

    def _fail_now(self, reason: str) -> int:
        if self._motion is not None:
            self.stop()
        motion_id = self._new_id()
        self._status = MotionStatus(MotionState.FAILED, reason, motion_id)
        return motion_id

    def _new_id(self) -> int:
        self._next_id += 1
        return self._next_id

    def _command(self, q: np.ndarray | list[float], qd: np.ndarray | list[float]) -> None:
        """Set the position-control targets (and feed-forward velocities); a repeat of the targets the
        motors already hold is skipped (pybullet would store the same values again)."""
        target = (q.tolist() if isinstance(q, np.ndarray) else q, qd.tolist() if isinstance(qd, np.ndarray) else qd)
        if target == self._target:
            return
        self._target = target
        # positional (pybullet looks keywords up by name on every call), so the gains are given: its defaults
        p.setJointMotorControlArray(self.body, self._joints, p.POSITION_CONTROL, target[0], target[1], self._torques,
                                    *self._gains, self.world.client)

    def _on_step(self, world: SimWorld) -> None:
        motion = self._motion
        if motion is None:
            return
        elapsed = world.time - motion.start
        sampler = motion.sampler
        q, qd, motion.progress = sampler.sample(elapsed)
        self._command(q, qd)
        if not motion.retreat and world.time >= self._trail_next:
            self._trail.append(list(q))
            self._trail_next = world.time + TRAIL_DT_S
        collision = self._arm_contact()
        if collision:
            self._finish(MotionState.FAILED, collision)
            self._command(self.joint_positions(), np.zeros(6))
            return
        if elapsed >= sampler.duration:
            self._check_settled(elapsed - sampler.duration)

    def _check_settled(self, waited: float) -> None:
        motion = self._motion
        states = p.getJointStates(self.body, self._joints, physicsClientId=self.world.client)
        tolerance = self.params.settle_tolerance_rad
        if all(abs(st[0] - g) <= tolerance for st, g in zip(states, motion.goal_list)):   # (a NaN never settles)
            self._finish(MotionState.SUCCEEDED, "")
        elif waited >= self.params.settle_timeout_s:
            error = np.abs(np.array([st[0] for st in states]) - motion.goal)
            j = int(error.argmax())
            self._finish(MotionState.FAILED, f"did not settle: {ur5.JOINT_NAMES[j]} is {error[j]:.3f} rad "
                                             f"from the goal {waited:.2f} s after the path's end")

    def _finish(self, state: MotionState, reason: str) -> None:
        self._status = MotionStatus(state, reason, self._motion.motion_id)
        self._motion = None

    def _arm_contact(self) -> str:
        """A reason if an arm link is touching anything but its allowed bodies, else ''."""
        client = self.world.client
        contacts = p.getContactPoints(self.body, -1, -2, -2, client)    # bodyA only; positional: faster
        escape = self._motion.escape if self._motion is not None else set()
        if escape:                                         # re-armed once the arm has left them
            escape &= {contact[2] for contact in contacts}
        for contact in contacts:
            other = contact[2]
            pressing = contact[9] > self.params.contact_force_n or contact[8] < -self.params.contact_tolerance_m
            if other == self.body or other in self._allowed or other in escape or not pressing:
                continue
            return (f"collision: arm link '{self._link_names.get(contact[3], contact[3])}' hit "
                    f"{body_label(self.world, other)} at {np.round(contact[5], 3).tolist()}")
        return ""


def body_label(world: SimWorld, body: int) -> str:
    """A readable name for a body: 'fruit 3' for fruits, else its pybullet name and id."""
    for fruit in world.fruits:
        if fruit.body == body:
            return f"fruit {fruit.fruit_id}"
    name = p.getBodyInfo(body, physicsClientId=world.client)[1].decode(errors="replace")
    return f"'{name}' (body {body})" if name else f"body {body}"


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """4x4 rotation about a unit axis (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)
    return out


class SimUR5Driver(SimArm):
    """The ``sim.ur5`` robot-profile driver: a SimArm placed at the scenario's ``robot_base``.

    Built by the runtime as ``SimUR5Driver(params, robot)``; ``robot.backend.scene`` must be the
    episode's ``harvest_bt.sim.scene.Scene``.
    """

    capability = "arm"
    Params = SimArmParams

    def __init__(self, params: SimArmParams, robot: Any) -> None:
        scene = robot.backend.scene
        super().__init__(scene.world, scene.robot_base, params, supports=scene.supports)
