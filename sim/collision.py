"""A collision copy of the world for planning: ``is_valid(q)`` in tens of microseconds.

The copy lives in the world's separate ``collision_client`` so that checks never disturb the
simulated arm. It holds a UR5 loaded with self-collision and a cylinder envelope for the gripper
on its wrist-3 link (and, optionally, a second UR5 with a narrower one for checks at the fruit,
parked out of the way when not in use), and a static mirror of every other body's collision shapes (plant stems,
leaves, peduncles, fruits, crate, floor, pedestal): one static body per collision shape of every
source link, at the same offset from the link's centre of mass. ``sync()`` moves the mirrors to where
their sources are now (fruits sway, fall or are carried); ``refresh()`` rebuilds them when bodies
were added or removed.

A check follows the pattern measured in TECH_NOTES section 2: ``resetJointStatesMultiDof``, one
``performCollisionDetection`` and ``getContactPoints`` of the arm, keeping only penetrating
contacts (distance < 0; pybullet also reports pairs up to ~4 mm apart). Adjacent arm links never
collide (bullet skips parent-child pairs); the base's own supports (floor, pedestal) are filtered
out for the base link only.

Meshes are copied from their vertices (``getMeshData``, which pybullet gives in the link's
centre-of-mass frame) as convex hulls, which is how bullet collides a mesh of a moving body.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.sim import ur5
from harvest_bt.sim.world import SimWorld

_PROBE_PARKING = (0.0, 0.0, -100.0)
_ARM_PARKING = (0.0, 0.0, -200.0)


@dataclass(frozen=True)
class Mirror:
    """The collision-client copy of one shape of one link (``-1``: the base) of a physics body."""

    source: int
    link: int
    shape: int
    body: int


@dataclass(frozen=True)
class Hit:
    """One penetrating contact of the collision arm: its link and what it touched."""

    arm_link: str
    body: int  # physics-client body id; -1 when the arm touches itself
    other_link: str
    depth: float


class CollisionWorld:
    """The planning copy of a world with one UR5 at ``base``.

    Args:
        world: the episode whose ``collision_client`` is filled.
        base: 4x4 world pose of the arm's base.
        tool_offset: flange-to-TCP distance (only used for the copy's TCP link).
        envelope: the gripper's stand-in on the wrist-3 link, or None for a bare flange.
        exclude: physics bodies not to mirror (the arm itself, its gripper, a held fruit's body
            if it should never count).
        supports: physics bodies the base stands on; base-to-support contacts are ignored.
        approach_envelope: the gripper's stand-in at the fruit (the final approach with the pads
            pre-closed, or the pads closed on a fruit), for ``is_valid(..., approach=True)``: a second
            copy of the arm with it, parked far away (so it costs the other checks nothing) except
            while such a check runs.
    """

    def __init__(self, world: SimWorld, base: np.ndarray, tool_offset: float = 0.0,
                 envelope: ur5.ToolEnvelope | None = ur5.DEFAULT_ENVELOPE, exclude: Iterable[int] = (),
                 supports: Iterable[int] = (), approach_envelope: ur5.ToolEnvelope | None = None) -> None:
        self.world = world
        self.client = world.collision_client
        base = np.asarray(base, dtype=float)
        self._base_pose = (base[:3, 3].tolist(), ur5.quaternion(base[:3, :3]))
        self.arm = ur5.load_ur5(self.client, base, tool_offset, envelope, self_collision=True)
        self._approach = None if approach_envelope is None else self._parked_copy(base, tool_offset, approach_envelope)
        self._joints = list(self.arm.joints)
        self._exclude = set(exclude)
        self._supports = set(supports)
        self._mirrors: list[Mirror] = []
        self._by_source: dict[int, list[int]] = {}
        self._source_of: dict[int, int] = {}
        self._ignore_cache: dict[tuple[int, ...], frozenset[int]] = {}
        self._source_count = -1
        self._link_names = {-1: "base_link", **{i: n for i, n in enumerate(ur5.LINK_NAMES)}}
        self._probe = p.createMultiBody(0.0, p.createCollisionShape(p.GEOM_SPHERE, radius=1e-3,
                                        physicsClientId=self.client), -1, _PROBE_PARKING,
                                        physicsClientId=self.client)
        self.refresh()

    @classmethod
    def for_arm(cls, arm: Any, envelope: ur5.ToolEnvelope | None = ur5.DEFAULT_ENVELOPE,
                exclude: Iterable[int] = (), supports: Iterable[int] = (),
                approach_envelope: ur5.ToolEnvelope | None = None) -> CollisionWorld:
        """The collision copy for a ``SimArm`` (its body and ``exclude`` are not mirrored)."""
        return cls(arm.world, arm.base, arm.kinematics.tool_offset, envelope,
                   exclude={arm.body, *exclude}, supports=supports, approach_envelope=approach_envelope)

    def _parked_copy(self, base: np.ndarray, tool_offset: float, envelope: ur5.ToolEnvelope) -> ur5.UR5Body:
        """A second arm with another envelope, never colliding with the first, parked out of the way."""
        copy = ur5.load_ur5(self.client, base, tool_offset, envelope, self_collision=True)
        links = range(-1, p.getNumJoints(copy.body, physicsClientId=self.client))
        for a in links:
            for b in links:
                p.setCollisionFilterPair(self.arm.body, copy.body, a, b, 0, physicsClientId=self.client)
        p.resetBasePositionAndOrientation(copy.body, _ARM_PARKING, [0, 0, 0, 1], physicsClientId=self.client)
        return copy

    # ---------------------------------------------------------------------------------------------

    def is_valid(self, q: Sequence[float] | np.ndarray, ignore_bodies: Sequence[int] = (),
                 approach: bool = False) -> bool:
        """True if the arm at ``q`` penetrates nothing (itself included) except ``ignore_bodies``.

        ``ignore_bodies`` are physics-client body ids (a target fruit for the last approach segment).
        ``approach``: with the tool's shape at the fruit (``approach_envelope``), if this copy has one.
        """
        if approach and self._approach is not None:
            return self.path_is_valid((q,), ignore_bodies, approach=True)
        return self._valid(self.arm.body, q, ignore_bodies)

    def _valid(self, arm: int, q: Sequence[float] | np.ndarray, ignore_bodies: Sequence[int]) -> bool:
        p.resetJointStatesMultiDof(arm, self._joints, [[v] for v in q], physicsClientId=self.client)
        p.performCollisionDetection(physicsClientId=self.client)
        ignored = self._ignored(ignore_bodies)
        for contact in p.getContactPoints(bodyA=arm, physicsClientId=self.client):
            if contact[8] < 0.0 and contact[2] not in ignored:
                return False
        return True

    def path_is_valid(self, path: Iterable[Sequence[float] | np.ndarray], ignore_bodies: Sequence[int] = (),
                      approach: bool = False) -> bool:
        """``is_valid`` for every configuration of ``path``, in order, up to the first invalid one; with
        ``approach``, the approach copy is put in the arm's place once for the whole path (moving a
        whole arm costs more than a check)."""
        if approach and self._approach is not None:
            with self._approach_in_place():
                return all(self._valid(self._approach.body, q, ignore_bodies) for q in path)
        return all(self._valid(self.arm.body, q, ignore_bodies) for q in path)

    @contextlib.contextmanager
    def _approach_in_place(self) -> Iterator[None]:
        """The approach copy in the arm's place, the arm parked meanwhile."""
        main, copy, client = self.arm.body, self._approach.body, self.client
        p.resetBasePositionAndOrientation(main, _ARM_PARKING, [0, 0, 0, 1], physicsClientId=client)
        p.resetBasePositionAndOrientation(copy, *self._base_pose, physicsClientId=client)
        try:
            yield
        finally:
            p.resetBasePositionAndOrientation(copy, _ARM_PARKING, [0, 0, 0, 1], physicsClientId=client)
            p.resetBasePositionAndOrientation(main, *self._base_pose, physicsClientId=client)

    def hits(self, q: Sequence[float] | np.ndarray, ignore_bodies: Sequence[int] = ()) -> list[Hit]:
        """The penetrating contacts at ``q``, deepest first: what a planner's failure reason names."""
        p.resetJointStatesMultiDof(self.arm.body, self._joints, [[v] for v in q], physicsClientId=self.client)
        p.performCollisionDetection(physicsClientId=self.client)
        ignored = self._ignored(ignore_bodies)
        out = []
        for contact in p.getContactPoints(bodyA=self.arm.body, physicsClientId=self.client):
            if contact[8] >= 0.0 or contact[2] in ignored:
                continue
            own = contact[2] == self.arm.body
            source = -1 if own else self._source_of.get(contact[2], -1)
            other = self._link_names.get(contact[4], str(contact[4])) if own else str(contact[4])
            out.append(Hit(self._link_names.get(contact[3], str(contact[3])), source, other, contact[8]))
        return sorted(out, key=lambda hit: hit.depth)

    def bodies_near(self, point: Sequence[float] | np.ndarray, radius: float) -> list[int]:
        """Physics bodies with a mirrored shape within ``radius`` of ``point`` (e.g. the fruit at a target)."""
        p.resetBasePositionAndOrientation(self._probe, list(point), [0, 0, 0, 1], physicsClientId=self.client)
        found = {m.source for m in self._mirrors
                 if p.getClosestPoints(self._probe, m.body, radius, physicsClientId=self.client)}
        p.resetBasePositionAndOrientation(self._probe, _PROBE_PARKING, [0, 0, 0, 1], physicsClientId=self.client)
        return sorted(found)

    def mirrors_of(self, source: int) -> list[int]:
        """Collision-client body ids mirroring a physics body."""
        return list(self._by_source.get(source, ()))

    # ---------------------------------------------------------------------------------------------

    def sync(self) -> None:
        """Move every mirror to its source's current pose (refresh first if bodies came or went)."""
        if p.getNumBodies(physicsClientId=self.world.client) != self._source_count:
            self.refresh()
            return
        for mirror in self._mirrors:
            position, orientation = _link_com_pose(self.world.client, mirror.source, mirror.link)
            p.resetBasePositionAndOrientation(mirror.body, position, orientation, physicsClientId=self.client)

    def refresh(self) -> None:
        """Rebuild the mirrors from scratch (bodies added to or removed from the physics client)."""
        for mirror in self._mirrors:
            p.removeBody(mirror.body, physicsClientId=self.client)
        self._mirrors, self._by_source, self._source_of, self._ignore_cache = [], {}, {}, {}
        source_client = self.world.client
        self._source_count = p.getNumBodies(physicsClientId=source_client)
        for index in range(self._source_count):
            source = p.getBodyUniqueId(index, physicsClientId=source_client)
            if source in self._exclude:
                continue
            for link in range(-1, p.getNumJoints(source, physicsClientId=source_client)):
                for mirror in self._mirror_link(source, link):
                    self._add(mirror)

    def _add(self, mirror: Mirror) -> None:
        self._mirrors.append(mirror)
        self._by_source.setdefault(mirror.source, []).append(mirror.body)
        self._source_of[mirror.body] = mirror.source
        if mirror.source in self._supports:
            for arm in (self.arm, self._approach):
                if arm is not None:
                    p.setCollisionFilterPair(arm.body, mirror.body, -1, -1, 0, physicsClientId=self.client)

    def _mirror_link(self, source: int, link: int) -> list[Mirror]:
        position, orientation = _link_com_pose(self.world.client, source, link)
        mirrors = []
        shapes = p.getCollisionShapeData(source, link, physicsClientId=self.world.client)
        for index, shape in enumerate(shapes):
            copy = self._copy_shape(source, link, index, shape)
            body = p.createMultiBody(0.0, copy, -1, position, orientation, physicsClientId=self.client)
            mirrors.append(Mirror(source, link, index, body))
        return mirrors

    def _copy_shape(self, source: int, link: int, index: int, shape: tuple) -> int:
        """The same collision shape in the collision client, in the link's centre-of-mass frame.

        pybullet reports a box by its full extents, a cylinder or capsule as (length, radius), a
        sphere by its radius and a plane by its normal.
        """
        kind, dims, frame = shape[2], shape[3], {"collisionFramePosition": list(shape[5]),
                                                 "collisionFrameOrientation": list(shape[6])}
        client = self.client
        if kind == p.GEOM_SPHERE:
            return p.createCollisionShape(kind, radius=dims[0], physicsClientId=client, **frame)
        if kind == p.GEOM_BOX:
            return p.createCollisionShape(kind, halfExtents=[d / 2.0 for d in dims], physicsClientId=client, **frame)
        if kind in (p.GEOM_CYLINDER, p.GEOM_CAPSULE):
            return p.createCollisionShape(kind, radius=dims[1], height=dims[0], physicsClientId=client, **frame)
        if kind == p.GEOM_PLANE:
            return p.createCollisionShape(kind, planeNormal=list(dims), physicsClientId=client, **frame)
        _, vertices = p.getMeshData(source, link, collisionShapeIndex=index, physicsClientId=self.world.client)
        return p.createCollisionShape(p.GEOM_MESH, vertices=[list(v) for v in vertices], physicsClientId=client)

    def _ignored(self, bodies: Sequence[int]) -> frozenset[int]:
        key = tuple(bodies)
        cached = self._ignore_cache.get(key)
        if cached is None:
            cached = frozenset(m for b in bodies for m in self._by_source.get(b, ()))
            self._ignore_cache[key] = cached
        return cached


def _link_com_pose(client: int, body: int, link: int) -> tuple[Any, Any]:
    """World pose of a link's centre-of-mass frame, the frame collision shapes are given in."""
    if link == -1:
        return p.getBasePositionAndOrientation(body, physicsClientId=client)
    state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
    return state[0], state[1]
