"""A UR5 built from its published DH parameters: kinematics in numpy and a generated URDF for pybullet.

Frames. The base frame is DH frame 0 (z up along the shoulder-pan axis; at q = 0 the arm stretches
along -x). The flange frame is DH frame 6: its z axis points out of the flange, the direction the
tool approaches along. The tool centre point (TCP) is the flange frame moved ``tool_offset`` metres
along that z axis (the gripper's length).

URDF. Each URDF link frame sits on its joint's axis (z along the axis), so link k of the model is
``T_0^{k-1} Rz(q_k)`` in DH terms; the two extra fixed links ``flange`` and ``tcp`` carry the
flange and tool frames. Visual shapes are cylinders and capsules where the real arm's housings and
tubes are; each link collides as one shape, mostly capsules (bullet's cheapest pair test). The
lateral shoulder and elbow offsets that DH folds into d4 are kept, so the elbow folds until the
wrist meets the upper arm, as on the real arm. Masses are those of Universal Robots'
ur_description model (16.99 kg of moving links). Limits are the UR5's: +-360 deg on every joint,
180 deg/s, 150 N m on the base, shoulder and elbow and 28 N m on the wrists.

The inverse kinematics is the closed-form solution for the UR family (Hawkins 2013, "Analytic
inverse kinematics for the Universal Robots UR-5/UR-10 arms"): up to 8 solutions (shoulder left
or right, wrist up or down, elbow up or down), each wrapped into the joint limits as close to a
seed configuration as possible, sorted by their distance to the seed.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
A = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
LINK_NAMES = ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")
LINK_MASSES = (3.7, 8.393, 2.275, 1.219, 1.219, 0.1879)
BASE_MASS = 4.0
JOINT_RANGE = np.array([2.0, 2.0, 1.0, 2.0, 2.0, 2.0]) * math.pi
"""+-2 pi on every joint but the elbow, +-pi there (as Universal Robots' description gives it): the
forearm folds onto the upper arm at +-pi, so an elbow 'a whole turn away' is on the other side of
that wall and a planner must not be handed it as the same configuration."""
LOWER = -JOINT_RANGE
UPPER = JOINT_RANGE.copy()
MAX_SPEED = np.full(6, math.pi)  # 180 deg/s
MAX_TORQUE = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])

FLANGE_LINK = 6  # pybullet link index of the fixed ``flange`` link
TCP_LINK = 7  # pybullet link index of the fixed ``tcp`` link

_SINGULAR = 1e-6


# --------------------------------------------------------------------------------------------------
# Kinematics


def dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """The standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def rot_z(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def translation(xyz: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = xyz
    return out


def invert(transform: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform (R^T, -R^T t), cheaper and exacter than a general inverse."""
    out = np.eye(4)
    rot_t = transform[:3, :3].T
    out[:3, :3] = rot_t
    out[:3, 3] = -rot_t @ transform[:3, 3]
    return out


def base_transform(position: tuple[float, float, float], yaw_deg: float) -> np.ndarray:
    """World pose of the arm base: a translation and a rotation about the world z axis."""
    out = rot_z(math.radians(yaw_deg))
    out[:3, 3] = position
    return out


def flange_fk(q: np.ndarray | list[float]) -> np.ndarray:
    """Flange pose (DH frame 6) in the base frame."""
    out = np.eye(4)
    for i in range(6):
        out = out @ dh(q[i], D[i], A[i], ALPHA[i])
    return out


def link_frames(q: np.ndarray | list[float]) -> list[np.ndarray]:
    """Base-frame poses of the six moving URDF links (``T_0^{k-1} Rz(q_k)``) and of the flange."""
    frames = []
    parent = np.eye(4)
    for i in range(6):
        frames.append(parent @ rot_z(q[i]))
        parent = parent @ dh(q[i], D[i], A[i], ALPHA[i])
    frames.append(parent)
    return frames


def wrap_to_limits(
    q: np.ndarray, seed: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray | None:
    """Each joint of ``q`` moved by whole turns into its limits, nearest the seed; None if impossible.

    The representation nearest the seed is tried first; if it lies beyond a limit, the only other
    candidate is one turn back towards the range.
    """
    turn = 2.0 * math.pi
    out = []
    # per joint in plain floats, the array expressions' arithmetic (round is numpy's half-to-even too):
    # IK wraps every solution for every seed, and numpy's per-call cost was most of an IK
    for v, s, lo, hi in zip(q.tolist(), np.asarray(seed, dtype=float).tolist(), np.asarray(lower, dtype=float).tolist(),
                            np.asarray(upper, dtype=float).tolist()):
        if math.isnan(v) or math.isnan(s):
            return None
        near = v + turn * round((s - v) / turn)
        if near > hi + 1e-9:
            near -= turn
        if near < lo - 1e-9:
            near += turn
        if near > hi + 1e-9 or near < lo - 1e-9:
            return None
        out.append(min(max(near, lo), hi))
    return np.array(out)


def flange_ik(target: np.ndarray, q6_hint: float = 0.0) -> tuple[list[np.ndarray], bool]:
    """All closed-form solutions (angles in (-pi, pi]) for a flange pose in the base frame, and whether
    ``q6_hint`` was used.

    ``q6_hint`` is used for the last joint at the wrist singularity (sin q5 = 0), where only
    q4 + q6 is determined.
    """
    d1, _, _, d4, _, d6 = D
    a2, a3 = A[1], A[2]
    p05 = target @ np.array([0.0, 0.0, -d6, 1.0])
    radius = math.hypot(p05[0], p05[1])
    if radius < d4 - 1e-12:
        return [], False
    phi = math.acos(min(1.0, d4 / radius))
    psi = math.atan2(p05[1], p05[0])
    inverse = invert(target)
    solutions, hinted = [], False
    for q1 in (psi + phi + math.pi / 2, psi - phi + math.pi / 2):
        s1, c1 = math.sin(q1), math.cos(q1)
        c5 = (target[0, 3] * s1 - target[1, 3] * c1 - d4) / d6
        if abs(c5) > 1.0 + 1e-9:
            continue
        for q5 in (math.acos(min(1.0, max(-1.0, c5))), -math.acos(min(1.0, max(-1.0, c5)))):
            s5 = math.sin(q5)
            if abs(s5) < _SINGULAR:
                q6, hinted = q6_hint, True
            else:
                x60, y60 = inverse[:3, 0], inverse[:3, 1]
                q6 = math.atan2((-x60[1] * s1 + y60[1] * c1) / s5, (x60[0] * s1 - y60[0] * c1) / s5)
            t14 = invert(dh(q1, d1, 0.0, ALPHA[0])) @ target @ invert(
                dh(q5, D[4], 0.0, ALPHA[4]) @ dh(q6, d6, 0.0, 0.0)
            )
            p13 = t14 @ np.array([0.0, -d4, 0.0, 1.0])
            c3 = (p13[0] ** 2 + p13[1] ** 2 - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
            if abs(c3) > 1.0 + 1e-9:
                continue
            for q3 in (math.acos(min(1.0, max(-1.0, c3))), -math.acos(min(1.0, max(-1.0, c3)))):
                q2 = math.atan2(p13[1], p13[0]) - math.atan2(a3 * math.sin(q3), a2 + a3 * math.cos(q3))
                t13 = dh(q2, 0.0, a2, 0.0) @ dh(q3, 0.0, a3, 0.0)
                t34 = invert(t13) @ t14
                q4 = math.atan2(t34[1, 0], t34[0, 0])
                solutions.append(np.array([q1, q2, q3, q4, q5, q6]))
    return [np.array([math.remainder(v, 2.0 * math.pi) for v in s]) for s in solutions], hinted


class UR5Kinematics:
    """Forward and inverse kinematics of a UR5 standing at ``base`` with a tool of ``tool_offset``.

    All poses are 4x4 homogeneous matrices in the world frame; the TCP is ``tool_offset`` metres
    along the flange's z axis. ``lower`` and ``upper`` (radians) bound the IK solutions.
    """

    def __init__(
        self,
        base: np.ndarray | None = None,
        tool_offset: float = 0.0,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> None:
        self.base = np.eye(4) if base is None else np.asarray(base, dtype=float)
        self.tool_offset = float(tool_offset)
        self.lower = LOWER.copy() if lower is None else np.asarray(lower, dtype=float)
        self.upper = UPPER.copy() if upper is None else np.asarray(upper, dtype=float)
        self._base_inv = invert(self.base)
        self._tool_inv = translation((0.0, 0.0, -self.tool_offset))
        self._last: tuple[bytes, list[np.ndarray]] | None = None

    @property
    def tool(self) -> np.ndarray:
        """The fixed flange-to-TCP transform."""
        return translation((0.0, 0.0, self.tool_offset))

    def fk(self, q: np.ndarray | list[float]) -> np.ndarray:
        """World pose of the TCP for joint angles ``q`` (radians)."""
        return self.base @ flange_fk(q) @ self.tool

    def flange(self, q: np.ndarray | list[float]) -> np.ndarray:
        """World pose of the flange for joint angles ``q``."""
        return self.base @ flange_fk(q)

    def link_frames(self, q: np.ndarray | list[float]) -> list[np.ndarray]:
        """World poses of the 6 moving URDF links, the flange and the TCP (matches pybullet)."""
        frames = [self.base @ f for f in link_frames(q)]
        return frames + [frames[-1] @ self.tool]

    def ik_raw(self, pose: np.ndarray, q6_hint: float = 0.0) -> list[np.ndarray]:
        """Every closed-form solution for a TCP pose, angles in (-pi, pi], limits not applied.

        The last pose's solutions are kept when no hint was needed: a planning leaf asks for the same
        pose once per seed (every pre-grasp configuration's approach line)."""
        pose = np.asarray(pose, dtype=float)
        key = pose.tobytes()
        if self._last is not None and self._last[0] == key:
            return [q.copy() for q in self._last[1]]
        solutions, hinted = flange_ik(self._base_inv @ pose @ self._tool_inv, q6_hint)
        self._last = None if hinted else (key, [q.copy() for q in solutions])
        return solutions

    def ik(self, pose: np.ndarray, seed: np.ndarray | list[float] | None = None) -> list[np.ndarray]:
        """Solutions for a TCP pose inside the joint limits, nearest the seed first (at most 8)."""
        seed_q = np.zeros(6) if seed is None else np.asarray(seed, dtype=float)
        wrapped: list[np.ndarray] = []
        seen: list[list[float]] = []                      # the same values as plain floats, to compare
        for raw in self.ik_raw(pose, q6_hint=float(seed_q[5])):
            q = wrap_to_limits(raw, seed_q, self.lower, self.upper)
            if q is None:
                continue
            values = q.tolist()
            if all(max(abs(a - b) for a, b in zip(values, other)) > 1e-7 for other in seen):
                wrapped.append(q)
                seen.append(values)
        wrapped.sort(key=lambda q: float(np.dot(q - seed_q, q - seed_q)))
        return wrapped


# --------------------------------------------------------------------------------------------------
# URDF


@dataclass(frozen=True)
class Shape:
    """A cylinder or capsule of a link, in the link frame (rpy rotates the shape's z axis)."""

    kind: str
    radius: float
    length: float
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.75, 0.77, 0.8, 1.0)


@dataclass(frozen=True)
class ToolEnvelope:
    """A cylinder from the flange along the tool axis standing in for the gripper in collision checks."""

    radius: float = 0.05
    length: float = 0.12


DEFAULT_ENVELOPE = ToolEnvelope()

_DARK = (0.15, 0.2, 0.3, 1.0)
_UP = (0.0, math.pi / 2, 0.0)  # turns a shape's z axis onto the link's x axis


def _visual_shapes() -> list[list[Shape]]:
    """What the cameras see, base link first: the UR5's joint housings and tubes."""
    a2, a3, d4, d5, d6 = A[1], A[2], D[3], D[4], D[5]
    return [
        [Shape("cylinder", 0.075, 0.086, (0.0, 0.0, 0.043), rgba=_DARK)],
        [
            Shape("cylinder", 0.06, 0.12, (0.0, 0.0, 0.09), rgba=_DARK),
            Shape("cylinder", 0.06, 0.10, (0.0, -0.05, D[0]), (math.pi / 2, 0.0, 0.0), rgba=_DARK),
        ],
        [
            Shape("cylinder", 0.06, 0.11, (0.0, 0.0, 0.135), rgba=_DARK),
            Shape("capsule", 0.045, -a2 - 0.10, (a2 / 2, 0.0, 0.136), _UP),
            Shape("cylinder", 0.05, 0.11, (a2, 0.0, 0.136), rgba=_DARK),
        ],
        [
            Shape("cylinder", 0.05, 0.11, (0.0, 0.0, 0.02), rgba=_DARK),
            Shape("capsule", 0.038, -a3 - 0.09, ((a3 - 0.01) / 2, 0.0, 0.016), _UP),
        ],
        [Shape("cylinder", 0.045, d4 + 0.045 - 0.055, (0.0, 0.0, (0.055 + d4 + 0.045) / 2), rgba=_DARK)],
        [Shape("cylinder", 0.045, d5 + 0.085, (0.0, 0.0, (d5 - 0.005) / 2), rgba=_DARK)],
        [Shape("cylinder", 0.0375, d6 - 0.045, (0.0, 0.0, (d6 + 0.045) / 2))],
    ]


def _capsule_x(radius: float, x0: float, x1: float, z: float) -> Shape:
    """A capsule whose axis runs along the link's x axis from x0 to x1 at height z (caps included)."""
    return Shape("capsule", radius, abs(x1 - x0) - 2 * radius, ((x0 + x1) / 2, 0.0, z), _UP)


def _capsule_z(radius: float, z0: float, z1: float) -> Shape:
    """A capsule on the link's z axis spanning z0..z1 (caps included)."""
    return Shape("capsule", radius, max(1e-4, z1 - z0 - 2 * radius), (0.0, 0.0, (z0 + z1) / 2))


def _collision_shapes() -> list[Shape]:
    """One shape per link, base link first: capsules (bullet's cheapest pair tests) around the housings.

    Clearances kept on purpose: the upper-arm tube (offset 0.136 along the shoulder axis) and the
    forearm (offset 0.016) pass each other, so the elbow folds until the wrist meets the upper arm,
    as on the real arm; the wrist-2 housing stays 3 mm clear of the forearm at any wrist-1 angle.
    """
    a2, a3, d4, d5, d6 = A[1], A[2], D[3], D[4], D[5]
    return [
        Shape("cylinder", 0.075, 0.086, (0.0, 0.0, 0.043)),
        _capsule_z(0.06, 0.01, 0.18),
        _capsule_x(0.055, 0.055, a2 - 0.055, 0.136),
        _capsule_x(0.045, 0.045, a3 - 0.045, 0.016),
        _capsule_z(0.045, 0.055, d4 + 0.045),
        _capsule_z(0.045, -0.045, d5 + 0.045),
        Shape("cylinder", 0.0375, d6 - 0.045, (0.0, 0.0, (d6 + 0.045) / 2)),
    ]


def _fmt(values: tuple[float, ...]) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _geometry(shape: Shape) -> str:
    return f'<{shape.kind} radius="{shape.radius:.9g}" length="{shape.length:.9g}"/>'


def _visual_xml(shapes: list[Shape], name: str) -> str:
    parts = []
    for i, s in enumerate(shapes):
        parts.append(
            f'  <visual><origin xyz="{_fmt(s.xyz)}" rpy="{_fmt(s.rpy)}"/><geometry>{_geometry(s)}</geometry>'
            f'<material name="{name}_{i}"><color rgba="{_fmt(s.rgba)}"/></material></visual>\n'
        )
    return "".join(parts)


def _collision_xml(shapes: list[Shape]) -> str:
    return "".join(
        f'  <collision><origin xyz="{_fmt(s.xyz)}" rpy="{_fmt(s.rpy)}"/>'
        f"<geometry>{_geometry(s)}</geometry></collision>\n"
        for s in shapes
    )


def _inertial_xml(mass: float, main: Shape) -> str:
    """Inertia of a solid cylinder the size of the link's main shape, at that shape's centre."""
    r, h = main.radius, main.length
    ixx = mass * (3 * r * r + h * h) / 12.0
    izz = mass * r * r / 2.0
    return (
        f'  <inertial><origin xyz="{_fmt(main.xyz)}" rpy="{_fmt(main.rpy)}"/><mass value="{mass:.9g}"/>'
        f'<inertia ixx="{ixx:.9g}" iyy="{ixx:.9g}" izz="{izz:.9g}" ixy="0" ixz="0" iyz="0"/></inertial>\n'
    )


def _joint_xml(i: int, parent: str, child: str) -> str:
    """Joint i+1 sits where DH frame i is: Tz(d_i) Tx(a_i) Rx(alpha_i) from the parent link frame."""
    xyz = (A[i - 1], 0.0, D[i - 1]) if i else (0.0, 0.0, 0.0)
    rpy = (ALPHA[i - 1], 0.0, 0.0) if i else (0.0, 0.0, 0.0)
    return (
        f'<joint name="{JOINT_NAMES[i]}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/><axis xyz="0 0 1"/>'
        f'<limit lower="{LOWER[i]:.9g}" upper="{UPPER[i]:.9g}" effort="{MAX_TORQUE[i]:.9g}" '
        f'velocity="{MAX_SPEED[i]:.9g}"/><dynamics damping="0.5" friction="0.0"/></joint>\n'
    )


def _fixed_xml(name: str, parent: str, child: str, z: float) -> str:
    return (
        f'<joint name="{name}_joint" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 {z:.9g}" rpy="0 0 0"/></joint>\n'
    )


def _massless_link(name: str) -> str:
    return (
        f'<link name="{name}"><inertial><mass value="0.001"/>'
        f'<inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
    )


def ur5_urdf(tool_offset: float = 0.0, envelope: ToolEnvelope | None = None) -> str:
    """The URDF text of the UR5 (with an optional gripper envelope on the wrist-3 link)."""
    visuals = _visual_shapes()
    collisions = [[shape] for shape in _collision_shapes()]
    inertia = [shapes[0] for shapes in collisions]
    inertia[0] = Shape("cylinder", 0.075, 0.086, (0.0, 0.0, 0.0))  # fixed base: keep its COM on the link frame
    if envelope is not None:
        tool = Shape("cylinder", envelope.radius, envelope.length, (0.0, 0.0, D[5] + envelope.length / 2.0),
                     rgba=(0.3, 0.3, 0.3, 1.0))
        visuals[6] = visuals[6] + [tool]
        collisions[6] = collisions[6] + [tool]
    names = ("base_link",) + LINK_NAMES
    masses = (BASE_MASS,) + LINK_MASSES
    xml = ['<?xml version="1.0"?>\n<robot name="ur5">\n']
    for k, name in enumerate(names):
        body = _inertial_xml(masses[k], inertia[k]) + _visual_xml(visuals[k], name) + _collision_xml(collisions[k])
        xml.append(f'<link name="{name}">\n{body}</link>\n')
    for i in range(6):
        xml.append(_joint_xml(i, names[i], names[i + 1]))
    xml.append(_massless_link("flange") + _fixed_xml("flange", "wrist_3_link", "flange", D[5]))
    xml.append(_massless_link("tcp") + _fixed_xml("tcp", "flange", "tcp", tool_offset))
    xml.append("</robot>\n")
    return "".join(xml)


def urdf_path(tool_offset: float = 0.0, envelope: ToolEnvelope | None = None) -> Path:
    """Write the URDF to a cache file named by its content hash (safe across processes) and return it."""
    text = ur5_urdf(tool_offset, envelope)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "harvest_bt_urdf"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"ur5_{digest}.urdf"
    if not path.exists():
        scratch = folder / f".{digest}.{os.getpid()}.tmp"
        scratch.write_text(text, encoding="utf-8")
        os.replace(scratch, path)
    return path


@dataclass(frozen=True)
class UR5Body:
    """A UR5 loaded into one pybullet client: body id, revolute joint indices and key link indices."""

    client: int
    body: int
    joints: tuple[int, ...] = tuple(range(6))
    flange_link: int = FLANGE_LINK
    tcp_link: int = TCP_LINK


def load_ur5(
    client: int,
    base: np.ndarray,
    tool_offset: float = 0.0,
    envelope: ToolEnvelope | None = None,
    self_collision: bool = False,
    q: np.ndarray | list[float] | None = None,
) -> UR5Body:
    """Load the UR5 with a fixed base at the world pose ``base`` and set its joints to ``q``."""
    flags = p.URDF_USE_INERTIA_FROM_FILE | (p.URDF_USE_SELF_COLLISION if self_collision else 0)
    orn = quaternion(base[:3, :3])
    body = p.loadURDF(
        str(urdf_path(tool_offset, envelope)),
        basePosition=base[:3, 3].tolist(),
        baseOrientation=orn,
        useFixedBase=True,
        flags=flags,
        physicsClientId=client,
    )
    ur5 = UR5Body(client, body)
    for j, value in zip(ur5.joints, np.zeros(6) if q is None else q):
        p.resetJointState(body, j, float(value), physicsClientId=client)
    return ur5


def quaternion(rotation: np.ndarray) -> list[float]:
    """pybullet quaternion (x, y, z, w) of a 3x3 rotation matrix (Shepperd's method: stable for any angle)."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        quat = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4.0]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        quat = [s / 4.0, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        quat = [(m[0, 1] + m[1, 0]) / s, s / 4.0, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        quat = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4.0, (m[1, 0] - m[0, 1]) / s]
    return [float(v) for v in quat]


def pose_matrix(position: tuple[float, ...] | list[float], orientation: tuple[float, ...] | list[float]) -> np.ndarray:
    """4x4 pose from a pybullet position and quaternion."""
    out = np.eye(4)
    out[:3, :3] = np.reshape(p.getMatrixFromQuaternion(orientation), (3, 3))
    out[:3, 3] = position
    return out
