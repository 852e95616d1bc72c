"""An apple branch: fruits hanging on stems from spurs, leaves near them, an interfering leaf, a crate.

Paper: seeds/001_ff24a6952862c4c6.txt, section 3.1 (eq. 3-5: the twist's pulling force at the stem-twig
junction, and how a leaf under finger j lowers it), section 3.6 (0.31 MPa bruise limit) and section
4.2 (apples 72-85 mm, 179-267 g; a 75 x 40 mm leaf; up to 57.6 N to detach an apple; a leaf stem
breaks at 0.3-3.0 N). ALGORITHMS.md section 2 and issue 3 give the scenario fields.

Model of one fruit (SI units; the scenario gives millimetres and grams):

* the fruit is a sphere (72-85 mm, 179-267 g; red when ripe, green when not) with its stem (a visual
  cylinder, ``stem_length_mm``) rigidly on top: the woody pedicel does not bend at the fruit. The stem's
  top end is the **junction** with the spur (point b of the paper's Fig. 1), a ball joint (pybullet
  P2P constraint) to the branch: the fruit hangs and swings on it, ``d_a = R + L_s`` below it;
* pull: the junction's load ``F = |getConstraintState|`` is read every physics step while the fruit is
  awake. Its strength ``F_pull = k d^2`` grows with the stem's cross-section (``stem_diameter_mm`` d):
  k = 5.625 N/mm^2 puts the thickest default stem (3.2 mm) at the paper's 57.6 N and the thinnest
  (1.8 mm) at 18.2 N;
* twist about the gripper's axis (the paper's horizontal grasp, Fig. 1c): the junction carries no
  moment, so a twisting moment M applied by the fingers about the fruit's centre is balanced by the
  junction force ``P_a = M / d_a`` (eq. 3 with sum F_ti d_i = M): the fruit detaches when the twist's
  pulling force reaches F_pull, i.e. at ``M_th = F_pull d_a`` (0.9-3.9 N m for the defaults), and a
  leaf under finger j lowers P_a by ``(d_j / d_a) N_j (mu_0 - mu_j)`` (eq. 5) because its contact's
  friction is lower: nothing in the model checks for the leaf;
* twist about the stem's own axis (torsion of the abscission zone): a torsion spring at the junction,
  ``T = k_t psi`` with ``psi`` the fruit's rotation about its stem from rest and ``k_t = G J / L_s``
  (``J = pi d^4 / 32``, G = 100 MPa for the green stem), applied as a torque every awake step. Its
  strength follows from the same material: with the tensile strength ``sigma_u = 4 F_pull / (pi d^2)``
  and von Mises' shear strength ``sigma_u / sqrt(3)``, ``T_twist = F_pull d / (4 sqrt 3)`` (4.7-27 mN m,
  reached after 22-65 deg of twist: thin long stems wind further). Combined loading: the junction breaks when
  ``(F / F_pull)^2 + (T / T_twist)^2 >= 1``;
* bruise: contact pressure above ``bruise_pressure_mpa`` = 0.31 MPa (Fuji flesh and skin, section 3.6).
  For each touching watched effector link (and interfering leaf, which passes a finger's load on) the
  normal forces are summed and the skin's peak pressure on this fruit's radius is taken from the
  effector's ``SkinContact`` (``harvest_bt.sim.grippers.four_finger``: silicone skin on a fin-ray as an
  elastic foundation). Above the limit the fruit is marked damaged (``cause: bruise``). Impacts with
  the crate or floor are not modelled as bruises;
* ``leaf_interference`` (probability per fruit): a 75 x 40 mm leaf is drawn for the fruit, with the
  finger it lies under (0..3), the friction ratio r in [4.3, 7.5] (dry leaf-fruit friction is 4.3-7.5
  times below silicone-fruit, section 3.1) and its leaf-stem strength in [0.3, 3.0] N (every fruit
  draws all four, so a fruit is the same with or without its leaf). Until a watched gripper arrives
  the leaf hangs behind the fruit (+y, away from the aisle) without collisions. When the gripper's
  grasp centre first comes within ``leaf_trigger_m`` of the fruit (the fingers still open around it),
  the leaf is laid on that finger's silicone face, between the finger and the fruit, and collides
  with the fruit from then on. It is welded to the face (silicone grips a leaf far harder than a leaf
  grips an apple), so the leaf moves with its finger, as the paper observed (section 4.2, stage 2). Its friction coefficient is the
  skin's over r, so (bullet multiplies the two bodies' coefficients) leaf-fruit friction is
  ``mu_0 / r``: that finger's grip on the fruit is r times weaker and, under a twist, it slips. The
  leaf's stem is a fixed constraint to the branch at the leaf's tip end, yielding at its strength;
  when its load reaches the strength it is removed (``leaf_break``, stage 3);
* ``approach_offset_mm`` / ``lateral_offset_mm``: as for the strawberry plant, the branch yields as the
  gripper arrives: the junction moves (over ``offset_ramp_s``) by the approach offset along the
  gripper's approach axis plus the lateral offset perpendicular to it, in a direction drawn per fruit;
* lost / deposited: a detached fruit that comes to rest inside the crate is ``deposited``; one that
  reaches the floor outside it is ``lost``.

Cost: as for the strawberry plant, a fruit is *awake* (checked every step) while a watched effector is
within ``wake_radius_m``, while its junction carries over 1.5 times its weight (swept every
``sweep_steps``) and after it detaches until it lands.

Events (``world.emit``): ``detach`` (fruit, force_n, torque_nm, cause), ``damage`` (fruit,
pressure_mpa, force_n, cause), ``leaf_break`` (fruit, force_n), ``deposit`` (fruit), ``lost`` (fruit).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.sim import props
from harvest_bt.sim.grippers.four_finger import SkinContact
from harvest_bt.sim.crops.common import EffectorsNow, NearTest, disturbance_ranges, draw, field_of, grasp_centre
from harvest_bt.sim.world import FruitTruth, SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

RIPE_RGBA = (0.78, 0.09, 0.11, 1.0)
"""Ripe apple: saturated red (hue about 358 deg, saturation 0.88, value 0.78)."""
UNRIPE_RGBA = (0.60, 0.80, 0.28, 1.0)
"""Unripe apple: bright yellow-green (hue about 83 deg, saturation 0.65, value 0.80)."""
LEAF_RGBA = (0.13, 0.40, 0.11, 1.0)
"""Leaves: dark green (hue about 116 deg, value 0.40): darker and greener than unripe fruit."""
BRANCH_RGBA = (0.36, 0.25, 0.16, 1.0)
STEM_RGBA = (0.42, 0.34, 0.18, 1.0)

ORIGIN = (0.0, 0.0, 0.0)
K_PULL = 57.6 / 3.2 ** 2
"""k in N/mm^2: F_pull = k d^2, the paper's 57.6 N at the thickest default stem (3.2 mm)."""
STEM_SHEAR_MODULUS_PA = 1.0e8
BRUISE_PRESSURE_MPA = 0.31
LEAF_FRICTION_RATIO = (4.3, 7.5)
LEAF_STEM_BREAK_N = (0.3, 3.0)


def pull_strength(stem_diameter_mm: float) -> float:
    """F_pull (N): the junction's strength in pure tension."""
    return K_PULL * stem_diameter_mm ** 2


def twist_strength(stem_diameter_mm: float) -> float:
    """T_twist (N m): the junction's strength in pure torsion (von Mises on the same material)."""
    return pull_strength(stem_diameter_mm) * stem_diameter_mm / 1000.0 / (4.0 * math.sqrt(3.0))


def torsion_stiffness(stem_diameter_mm: float, stem_length_m: float, shear_modulus_pa: float = STEM_SHEAR_MODULUS_PA) -> float:
    """k_t = G J / L_s (N m / rad) of the stem."""
    d = stem_diameter_mm / 1000.0
    return shear_modulus_pa * math.pi * d ** 4 / 32.0 / stem_length_m


def detach_index(force_n: float, torque_nm: float, stem_diameter_mm: float) -> float:
    """(F / F_pull)^2 + (T / T_twist)^2: the junction breaks at 1."""
    return (force_n / pull_strength(stem_diameter_mm)) ** 2 + (torque_nm / twist_strength(stem_diameter_mm)) ** 2


@dataclass(frozen=True)
class Layout:
    """Crop-specific scenario fields of the apple branch (metres unless named otherwise)."""

    origin: tuple[float, float, float] = (0.0, 0.55, 1.1)
    """Centre of the branch's axis; the branch runs along +x, the robot works from the -y side."""
    row_length_m: float = 0.5
    branch_radius_m: float = 0.012
    spur_length_m: float = 0.02
    """From the branch's underside down to the stem junctions."""
    stem_length_mm: tuple[float, float] = (15.0, 25.0)
    fruit_diameter_mm: tuple[float, float] = (72.0, 85.0)
    fruit_mass_g: tuple[float, float] = (179.0, 267.0)
    x_jitter_m: float = 0.01
    leaves_per_fruit: int = 3
    """Visual leaves on the branch beside each spur (no collision: they bend out of the way)."""
    crate_position: tuple[float, float] = (0.45, 0.15)
    """Centre of the crate's floor on the ground (x, y)."""
    crate_size_m: tuple[float, float, float] = (0.40, 0.30, 0.15)
    floor: bool = True
    """Add a ground plane at z = 0 (leave false if the scenario builds one)."""

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | Layout | None) -> Layout:
        return dataclass_from_mapping(cls, values, "apple layout")


DISTURBANCE_DEFAULTS: dict[str, tuple[float, float]] = {
    "approach_offset_mm": (0.0, 0.0),
    "lateral_offset_mm": (0.0, 0.0),
    "stem_diameter_mm": (1.8, 3.2),
}
"""Uniform [lo, hi] ranges drawn per fruit when the scenario does not give them."""
LEAF_INTERFERENCE_DEFAULT = 0.0


@dataclass(frozen=True)
class ModelParams:
    """Thresholds and timing of the branch model (defaults from the paper, see the module docstring)."""

    bruise_pressure_mpa: float = BRUISE_PRESSURE_MPA
    stem_shear_modulus_pa: float = STEM_SHEAR_MODULUS_PA
    wake_radius_m: float = 0.15
    offset_trigger_m: float = 0.06
    offset_ramp_s: float = 0.3
    leaf_trigger_m: float = 0.03
    sweep_steps: int = 24
    damping: float = 0.3
    """Linear and angular damping of the fruit (air and branch)."""
    torsion_damping_ratio: float = 0.5
    fruit_friction: float = 0.5
    """The apple skin's pybullet friction (with the silicone's 1.6: mu_0 = 0.8)."""
    leaf_mass_kg: float = 0.005
    """A real 75 x 40 mm leaf weighs about 0.5 g; bullet's solver lets a body that light, pinched
    between a 30 g pad and a 200 g fruit, sink through (measured: 0.25 N passed on of a 10 N squeeze),
    so the leaf body weighs 5 g (its weight, 0.05 N, is far below every force it carries)."""
    leaf_size_m: tuple[float, float] = (0.075, 0.040)
    """Length and width of the interfering leaf (the paper's test leaf)."""
    leaf_thickness_m: float = 0.0006
    """Collision thickness of the leaf (a pressed apple leaf is 0.2-0.4 mm; it adds 0.6 mm of squeeze,
    1.2 N, to its finger)."""


@dataclass
class Leaf:
    """The interfering leaf of one fruit: drawn at build, laid under a finger when a gripper arrives."""

    body: int
    petiole: int | None
    finger: int
    friction_ratio: float
    strength_n: float
    placed: bool = False


@dataclass
class Fruit:
    """Simulation handles and drawn properties of one fruit (ground truth; never for perception)."""

    truth: FruitTruth
    radius: float
    mass: float
    stem_length: float
    stem_diameter_mm: float
    junction: int | None
    junction_point: np.ndarray
    rest_orientation: tuple[float, float, float, float]
    torsion_k: float
    torsion_c: float
    offset_local: np.ndarray
    leaf: Leaf | None = None
    awake: bool = False
    offset_start: float | None = None
    offset_done: bool = False
    offset_delta: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # per-step constants, computed once by the functions the checks call
    rest_inverse: tuple[float, float, float, float] = field(init=False)
    pull_n: float = field(init=False)
    twist_nm: float = field(init=False)

    def __post_init__(self) -> None:
        self.rest_inverse = p.invertTransform([0, 0, 0], self.rest_orientation)[1]
        self.pull_n = pull_strength(self.stem_diameter_mm)
        self.twist_nm = twist_strength(self.stem_diameter_mm)

    @property
    def lever_m(self) -> float:
        """d_a: fruit centre to junction."""
        return self.radius + self.stem_length


@dataclass
class Watched:
    body: int
    link: int
    tcp_local: np.ndarray
    fingers: tuple[tuple[float, int], ...]
    skin: SkinContact
    lever: float = field(init=False)
    """The grasp centre's distance from the link frame's origin."""

    def __post_init__(self) -> None:
        self.lever = float(np.linalg.norm(self.tcp_local))


def _frame(world: SimWorld, body: int, link: int) -> tuple[np.ndarray, np.ndarray]:
    cid = world.client
    if link < 0:
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
    else:
        st = p.getLinkState(body, link, physicsClientId=cid)
        pos, orn = st[4], st[5]
    return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)


def twist_angle(rest: Sequence[float], now: Sequence[float]) -> float:
    """psi: rotation of the fruit about its own stem axis (body +z) since rest (rad, in (-pi, pi])."""
    return _twist(p.invertTransform([0, 0, 0], rest)[1], now)


def _twist(rest_inverse: Sequence[float], now: Sequence[float]) -> float:
    """``twist_angle`` from the rest orientation's inverse."""
    _, rel = p.multiplyTransforms(ORIGIN, rest_inverse, ORIGIN, now)
    return math.remainder(2.0 * math.atan2(rel[2], rel[3]), 2.0 * math.pi)


class AppleBranch:
    """The built branch: fruits, leaves, crate and the per-step model. Build it with :func:`build`."""

    def __init__(self, world: SimWorld, layout: Layout, params: ModelParams) -> None:
        self.world, self.layout, self.params = world, layout, params
        self.fruits: list[Fruit] = []
        self.watched: list[Watched] = []
        self.branch_body = -1
        self.crate: props.Crate | None = None
        self.floor_body = -1
        self._rest: NearTest | None = None
        self._leaf_bodies: set[int] = set()
        world.add_step_hook(self._on_step)

    # ---- wiring -------------------------------------------------------------------------------
    def watch(self, body: int, link: int = -1, tcp_local: tuple[float, float, float] = (0.0, 0.0, 0.0),
              fingers: Sequence[tuple[float, int]] = (), skin: SkinContact | None = None) -> None:
        """Let an effector wake fruits, trigger the branch's yield and (with ``fingers``) the leaf.

        Its link frame's +z must be the approach axis and +x the reference for the lateral offset and
        the finger angles; ``tcp_local`` is its grasp centre in that frame; ``fingers`` lists each
        finger's (angle about +z from +x in degrees, contact link); ``skin`` is its contact model for
        the bruise check (the four-finger gripper's silicone skin when None).
        """
        self.watched.append(Watched(body, link, np.asarray(tcp_local, dtype=float), tuple(fingers),
                                    skin or SkinContact()))

    def fruit(self, fruit_id: int) -> Fruit:
        return self.fruits[fruit_id]

    # ---- per step -----------------------------------------------------------------------------
    def _effector_poses(self) -> list[tuple[tuple, tuple]]:
        """(position, rotation matrix as pybullet's row-major 9-tuple) of each watched link frame now."""
        poses, cid = [], self.world.client
        for w in self.watched:       # pybullet's positional arguments: it looks keywords up by name
            if w.link < 0:
                pos, orn = p.getBasePositionAndOrientation(w.body, cid)
            else:
                st = p.getLinkState(w.body, w.link, 0, 0, cid)
                pos, orn = st[4], st[5]
            poses.append((pos, p.getMatrixFromQuaternion(orn)))
        return poses

    def _effector_frames(self, poses: list | None = None) -> list[tuple[Watched, np.ndarray, np.ndarray]]:
        out = []
        for w, (pos, matrix) in zip(self.watched, self._effector_poses() if poses is None else poses):
            rot = np.array(matrix).reshape(3, 3)
            out.append((w, np.array(pos) + rot @ w.tcp_local, rot))
        return out

    def _on_step(self, world: SimWorld) -> None:
        poses = self._effector_poses()
        test = self._wake_test()
        if all(test.beyond(pos, w.lever) for w, (pos, _) in zip(self.watched, poses)):
            centres = None                  # every grasp centre is far from every fruit: computed if needed
            near = [False] * len(self.fruits)
        else:
            centres = self._centres(poses)
            near = test(centres)
        sweep = world.steps % self.params.sweep_steps == 0
        effectors = None                # built only when a fruit is awake
        for fruit, is_near in zip(self.fruits, near):
            truth = fruit.truth
            if truth.lost or truth.deposited:
                continue
            if not fruit.awake:
                fruit.awake = is_near or (sweep and self._loaded(fruit))
                if not fruit.awake:
                    continue
            if effectors is None:
                effectors = EffectorsNow(self._centres(poses) if centres is None else centres,
                                         lambda: self._effector_frames(poses), tcp_item=1)
            self._update(fruit, effectors)

    def _centres(self, poses: list[tuple[tuple, tuple]]) -> list[tuple[float, float, float]]:
        return [grasp_centre(pos, m, w.tcp_local) for w, (pos, m) in zip(self.watched, poses)]

    def _wake_test(self) -> NearTest:
        """Per fruit: is a watched grasp centre within the wake radius of its rest position? (plain floats)"""
        if self._rest is None or len(self._rest.points) != len(self.fruits):
            self._rest = NearTest([tuple(float(v) for v in f.truth.extra["rest_position"]) for f in self.fruits],
                                  self.params.wake_radius_m)
        return self._rest

    def _junction_load(self, fruit: Fruit) -> float:
        if fruit.junction is None:
            return 0.0
        state = p.getConstraintState(fruit.junction, self.world.client)
        return math.sqrt(state[0] ** 2 + state[1] ** 2 + state[2] ** 2)

    def _update(self, fruit: Fruit, effectors: EffectorsNow) -> None:
        pos, orn = p.getBasePositionAndOrientation(fruit.truth.body, self.world.client)
        load = psi = 0.0
        if fruit.junction is not None:
            self._yield(fruit, pos, effectors)
            self._place_leaf(fruit, pos, effectors)
            psi = self._torsion(fruit, orn)
            load = self._check_detach(fruit, abs(fruit.torsion_k * psi))
        self._check_leaf_stem(fruit)
        self._check_bruise(fruit)
        if fruit.junction is None:
            self._check_landing(fruit, np.array(pos))
        elif not effectors.any_within(pos, self.params.wake_radius_m):
            fruit.awake = self._overloaded(fruit, load, fruit.torsion_k * abs(psi))   # what _loaded would read

    def _loaded(self, fruit: Fruit) -> bool:
        """Is the junction carrying more than 1.5 times the fruit's weight, or a twist above 5 % of its strength?"""
        if fruit.junction is None:
            return False
        orn = p.getBasePositionAndOrientation(fruit.truth.body, self.world.client)[1]
        torque = fruit.torsion_k * abs(_twist(fruit.rest_inverse, orn))
        return self._overloaded(fruit, self._junction_load(fruit), torque)

    def _overloaded(self, fruit: Fruit, load: float, torque: float) -> bool:
        """``_loaded`` for a junction load (N) and twist moment (N m) already read this step."""
        return load > 1.5 * fruit.mass * 9.81 or torque > 0.05 * fruit.twist_nm

    def _yield(self, fruit: Fruit, centre: Sequence[float], effectors: EffectorsNow) -> None:
        """Move the junction once an effector arrives (approach and lateral offsets)."""
        now = self.world.time
        if fruit.offset_start is None:
            for i in range(len(effectors.centres)):
                if effectors.within(i, centre, self.params.offset_trigger_m):
                    rot = effectors.frames[i][2]
                    approach, lateral, angle = fruit.offset_local
                    side = math.cos(angle) * rot[:, 0] + math.sin(angle) * rot[:, 1]
                    fruit.offset_start, fruit.offset_delta = now, approach * rot[:, 2] + lateral * side
                    break
            return
        if fruit.offset_done:
            return
        ramp = min(1.0, (now - fruit.offset_start) / self.params.offset_ramp_s)
        target = fruit.junction_point + ramp * fruit.offset_delta
        p.changeConstraint(fruit.junction, jointChildPivot=target.tolist(), maxForce=1e4,
                           physicsClientId=self.world.client)
        fruit.offset_done = ramp >= 1.0

    def _torsion(self, fruit: Fruit, orn: tuple) -> float:
        """Apply the stem's torsion spring for the next step; return the twist psi (rad; T = |k_t psi|).

        The spin is numpy's dot product (BLAS, which fuses multiply-adds: a plain-float sum differs in
        the last bit and the torque would with it); the rest is scalar arithmetic."""
        cid, body = self.world.client, fruit.truth.body
        psi = _twist(fruit.rest_inverse, orn)
        m = p.getMatrixFromQuaternion(orn)
        axis = (m[2], m[5], m[8])
        spin = float(np.dot(p.getBaseVelocity(body, cid)[1], axis))
        moment = fruit.torsion_k * psi
        scale = -(moment + fruit.torsion_c * spin)
        p.applyExternalTorque(body, -1, (scale * axis[0], scale * axis[1], scale * axis[2]), p.WORLD_FRAME, cid)
        return psi

    def _check_detach(self, fruit: Fruit, torque: float) -> float:
        """Detach the fruit if the junction's load and the twist moment break it; return the load (N)."""
        load = self._junction_load(fruit)
        if (load / fruit.pull_n) ** 2 + (torque / fruit.twist_nm) ** 2 < 1.0:       # detach_index(load, torque, d)
            return load
        p.removeConstraint(fruit.junction, physicsClientId=self.world.client)
        fruit.junction = None
        fruit.truth.attached = False
        pull = (load / pull_strength(fruit.stem_diameter_mm)) ** 2
        cause = "pull" if pull >= 0.5 else "twist"
        fruit.truth.extra.update(detach_force_n=load, detach_torque_nm=torque, detach_cause=cause)
        self.world.emit("detach", fruit=fruit.truth.fruit_id, force_n=round(load, 4), torque_nm=round(torque, 5),
                        cause=cause)
        return load

    # ---- the interfering leaf -------------------------------------------------------------------
    def _place_leaf(self, fruit: Fruit, centre: Sequence[float], effectors: EffectorsNow) -> None:
        leaf = fruit.leaf
        if leaf is None or leaf.placed:
            return
        for i, watched in enumerate(self.watched[:len(effectors.centres)]):
            if len(watched.fingers) > leaf.finger and effectors.within(i, centre, self.params.leaf_trigger_m):
                self._lay_leaf(fruit, watched)
                return

    def _lay_leaf(self, fruit: Fruit, watched: Watched) -> None:
        """Lay the leaf on the finger's skin, facing the fruit, and give it its friction."""
        leaf, prm, cid = fruit.leaf, self.params, self.world.client
        _, pad_link = watched.fingers[leaf.finger]
        origin, pad_rot = _frame(self.world, watched.body, pad_link)
        orn = _quaternion(pad_rot)
        position = origin + pad_rot[:, 0] * prm.leaf_thickness_m / 2.0
        p.resetBasePositionAndOrientation(leaf.body, position.tolist(), orn, physicsClientId=cid)
        p.resetBaseVelocity(leaf.body, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        for link in range(-1, p.getNumJoints(watched.body, physicsClientId=cid)):
            p.setCollisionFilterPair(watched.body, leaf.body, link, -1, 0, physicsClientId=cid)
        weld = p.createConstraint(watched.body, pad_link, leaf.body, -1, p.JOINT_FIXED, [0, 0, 0],
                                  [prm.leaf_thickness_m / 2.0, 0, 0], [0, 0, 0], physicsClientId=cid)
        p.changeConstraint(weld, maxForce=500.0, physicsClientId=cid)
        skin_friction = p.getDynamicsInfo(watched.body, pad_link, physicsClientId=cid)[1]
        p.changeDynamics(leaf.body, -1, lateralFriction=skin_friction / leaf.friction_ratio, physicsClientId=cid)
        p.setCollisionFilterGroupMask(leaf.body, -1, 1, -1, physicsClientId=cid)
        tip = position + pad_rot[:, 2] * prm.leaf_size_m[0] / 2.0
        p.changeConstraint(leaf.petiole, jointChildPivot=tip.tolist(), jointChildFrameOrientation=orn,
                           maxForce=leaf.strength_n, physicsClientId=cid)
        leaf.placed = True
        fruit.truth.extra["leaf_placed_at"] = round(self.world.time, 6)

    def _check_leaf_stem(self, fruit: Fruit) -> None:
        leaf = fruit.leaf
        if leaf is None or not leaf.placed or leaf.petiole is None:
            return
        state = p.getConstraintState(leaf.petiole, physicsClientId=self.world.client)
        load = float(math.sqrt(state[0] ** 2 + state[1] ** 2 + state[2] ** 2))
        if load >= 0.98 * leaf.strength_n:
            p.removeConstraint(leaf.petiole, physicsClientId=self.world.client)
            leaf.petiole = None
            self.world.emit("leaf_break", fruit=fruit.truth.fruit_id, force_n=round(load, 4))

    # ---- bruises, landing ------------------------------------------------------------------------
    def contact_pressures(self, fruit: Fruit) -> list[tuple[float, float]]:
        """(peak pressure in MPa, normal force in N) of each watched effector link or leaf pressing on the fruit."""
        points = p.getContactPoints(fruit.truth.body, -1, -2, -2, self.world.client)   # positional: faster
        if not points:
            return []
        skins = {w.body: w.skin for w in self.watched}
        default = self.watched[0].skin if self.watched else SkinContact()
        per_contact: dict[tuple[int, int], float] = {}
        for cp in points:
            if cp[2] in skins or cp[2] in self._leaf_bodies:
                key = (cp[2], cp[4])
                per_contact[key] = per_contact.get(key, 0.0) + cp[9]
        return [(skins.get(body, default).peak_pressure_pa(force, fruit.radius) / 1e6, force)
                for (body, _), force in per_contact.items()]

    def _check_bruise(self, fruit: Fruit) -> None:
        if fruit.truth.damaged:
            return
        pressures = self.contact_pressures(fruit)
        if not pressures:
            return
        pressure, force = max(pressures)
        if pressure > self.params.bruise_pressure_mpa:
            fruit.truth.damaged = True
            fruit.truth.extra.update(damage_cause="bruise", damage_pressure_mpa=pressure)
            self.world.emit("damage", fruit=fruit.truth.fruit_id, pressure_mpa=round(pressure, 4),
                            force_n=round(force, 4), cause="bruise")

    def in_crate(self, position: np.ndarray) -> bool:
        return self.crate.contains(position)

    def _check_landing(self, fruit: Fruit, centre: np.ndarray) -> None:
        speed = np.linalg.norm(p.getBaseVelocity(fruit.truth.body, physicsClientId=self.world.client)[0])
        if self.in_crate(centre) and speed < 0.02:
            fruit.truth.deposited = True
            self.world.emit("deposit", fruit=fruit.truth.fruit_id)
        elif centre[2] < fruit.radius + 0.01 and not self.in_crate(centre):
            fruit.truth.lost = True
            self.world.emit("lost", fruit=fruit.truth.fruit_id)


# ---- building -------------------------------------------------------------------------------------
def _quaternion(basis: np.ndarray) -> list[float]:
    """Quaternion (x, y, z, w) of a rotation matrix whose columns are the body axes."""
    m = basis
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0, m[2, 1] - m[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0, m[0, 2] - m[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0, m[1, 0] - m[0, 1])
    return [x, y, z, w]


def _disturbance_ranges(disturbances: Any) -> tuple[dict[str, tuple[float, float]], float]:
    ranges = disturbance_ranges(disturbances, DISTURBANCE_DEFAULTS)
    leaf = field_of(disturbances, "leaf_interference")
    return ranges, LEAF_INTERFERENCE_DEFAULT if leaf is None else float(leaf)


def _static(world: SimWorld, shape: int, half_or_radius: Any, rgba: tuple, position, orientation=(0, 0, 0, 1),
            collide: bool = True, length: float = 0.0) -> int:
    cid = world.client
    if shape == p.GEOM_BOX:
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half_or_radius, rgbaColor=rgba, physicsClientId=cid)
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half_or_radius, physicsClientId=cid) if collide else -1
    else:
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=half_or_radius, length=length, rgbaColor=rgba, physicsClientId=cid)
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=half_or_radius, height=length, physicsClientId=cid) if collide else -1
    return p.createMultiBody(0, col, vis, list(position), list(orientation), physicsClientId=cid)


def _build_static(world: SimWorld, branch: AppleBranch) -> None:
    """The branch (a static cylinder along x), the crate and the floor."""
    lay, cid = branch.layout, world.client
    along_x = p.getQuaternionFromEuler([0.0, math.pi / 2.0, 0.0])
    branch.branch_body = _static(world, p.GEOM_CYLINDER, lay.branch_radius_m, BRANCH_RGBA, lay.origin, along_x,
                                 length=lay.row_length_m + 0.2)
    branch.crate = props.add_crate(cid, (*lay.crate_position, 0.0), lay.crate_size_m, wall=0.008)
    if lay.floor:
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        branch.floor_body = p.createMultiBody(0, plane, -1, (0, 0, 0), physicsClientId=cid)


def _spur_and_leaves(world: SimWorld, branch: AppleBranch, junction: np.ndarray) -> None:
    """The spur from the branch down to the junction, and visual leaves beside it on the branch."""
    lay = branch.layout
    top = lay.origin[2] - lay.branch_radius_m
    length = top - junction[2] + 0.002
    _static(world, p.GEOM_CYLINDER, 0.003, BRANCH_RGBA, (junction[0], junction[1], junction[2] + length / 2.0),
            collide=False, length=length)
    for k in range(lay.leaves_per_fruit):
        side = 1.0 if k % 2 == 0 else -1.0
        yaw = float(world.rng.uniform(-0.5, 0.5))
        tilt = float(world.rng.uniform(0.4, 0.9))
        centre = (junction[0] + side * (0.05 + 0.015 * k), junction[1] + float(world.rng.uniform(-0.01, 0.03)),
                  lay.origin[2] + 0.01)
        orn = p.getQuaternionFromEuler([tilt, 0.0, yaw + side * 0.9])
        _static(world, p.GEOM_BOX, (0.02, 0.0375, 0.0008), LEAF_RGBA, centre, orn, collide=False)


def _fruit_body(world: SimWorld, radius: float, mass: float, stem_length: float, stem_mm: float, ripe: bool,
                centre: np.ndarray, friction: float, damping: float) -> int:
    """The fruit: a sphere that collides, with its stem drawn on top (visual only)."""
    cid = world.client
    rgba = RIPE_RGBA if ripe else UNRIPE_RGBA
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=cid)
    vis = p.createVisualShapeArray([p.GEOM_SPHERE, p.GEOM_CYLINDER], radii=[radius, max(stem_mm / 2000.0, 0.001)],
                                   lengths=[0.0, stem_length + 0.004],
                                   visualFramePositions=[[0, 0, 0], [0, 0, radius + stem_length / 2.0 - 0.002]],
                                   rgbaColors=[list(rgba), list(STEM_RGBA)], physicsClientId=cid)
    body = p.createMultiBody(mass, col, vis, centre.tolist(), physicsClientId=cid)
    p.changeDynamics(body, -1, linearDamping=damping, angularDamping=damping, lateralFriction=friction,
                     physicsClientId=cid)
    return body


def _leaf_body(world: SimWorld, params: ModelParams, centre: np.ndarray) -> tuple[int, int]:
    """The interfering leaf, parked behind the fruit without collisions, on its stem constraint."""
    cid = world.client
    length, width = params.leaf_size_m
    half = [params.leaf_thickness_m / 2.0, width / 2.0, length / 2.0]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=LEAF_RGBA, physicsClientId=cid)
    orn = p.getQuaternionFromEuler([0.0, 0.0, math.pi / 2.0])             # thickness along y, length up
    body = p.createMultiBody(params.leaf_mass_kg, col, vis, centre.tolist(), orn, physicsClientId=cid)
    p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=cid)
    tip = centre + np.array([0.0, 0.0, length / 2.0])
    petiole = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, length / 2.0], tip.tolist(),
                                 childFrameOrientation=orn, physicsClientId=cid)
    p.changeConstraint(petiole, maxForce=1.0, physicsClientId=cid)
    return body, petiole


def _add_fruit(world: SimWorld, branch: AppleBranch, fruit_id: int, x: float, ripe: bool,
               ranges: dict[str, tuple[float, float]], leaf_probability: float) -> None:
    lay, prm, cid = branch.layout, branch.params, world.client
    radius = draw(world, lay.fruit_diameter_mm) / 2000.0
    mass = draw(world, lay.fruit_mass_g) / 1000.0
    stem_length = draw(world, lay.stem_length_mm) / 1000.0
    stem_d = draw(world, ranges["stem_diameter_mm"])
    approach = draw(world, ranges["approach_offset_mm"]) / 1000.0
    lateral = draw(world, ranges["lateral_offset_mm"]) / 1000.0
    lateral_angle = float(world.rng.uniform(-math.pi, math.pi))
    has_leaf = bool(world.rng.random() < leaf_probability)
    leaf_finger = int(world.rng.integers(4))
    ratio = draw(world, LEAF_FRICTION_RATIO)
    leaf_strength = draw(world, LEAF_STEM_BREAK_N)
    ox, oy, oz = lay.origin
    junction = np.array([x, oy, oz - lay.branch_radius_m - lay.spur_length_m])
    centre = junction - np.array([0.0, 0.0, stem_length + radius])
    body = _fruit_body(world, radius, mass, stem_length, stem_d, ripe, centre, prm.fruit_friction, prm.damping)
    _spur_and_leaves(world, branch, junction)
    hinge = p.createConstraint(body, -1, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], [0, 0, radius + stem_length],
                               junction.tolist(), physicsClientId=cid)
    p.changeConstraint(hinge, maxForce=1e4, physicsClientId=cid)
    k_t = torsion_stiffness(stem_d, stem_length, prm.stem_shear_modulus_pa)
    inertia = 0.4 * mass * radius ** 2
    leaf = None
    if has_leaf:
        leaf_body, petiole = _leaf_body(world, prm, centre + np.array([0.0, radius + 0.01, 0.0]))
        p.changeConstraint(petiole, maxForce=leaf_strength, physicsClientId=cid)
        leaf = Leaf(leaf_body, petiole, leaf_finger, ratio, leaf_strength)
        branch._leaf_bodies.add(leaf_body)
    truth = FruitTruth(fruit_id=fruit_id, body=body, crop="apple", ripe=ripe, extra={
        "rest_position": centre, "diameter_mm": 2000.0 * radius, "mass_g": 1000.0 * mass,
        "stem_diameter_mm": stem_d, "stem_length_mm": 1000.0 * stem_length,
        "approach_offset_mm": 1000.0 * approach, "lateral_offset_mm": 1000.0 * lateral,
        "pull_strength_n": pull_strength(stem_d), "twist_strength_nm": twist_strength(stem_d),
        "twist_moment_nm": pull_strength(stem_d) * (radius + stem_length),
        "leaf": has_leaf, "leaf_finger": leaf_finger if has_leaf else None,
        "leaf_friction_ratio": ratio if has_leaf else None, "leaf_stem_strength_n": leaf_strength if has_leaf else None})
    world.fruits.append(truth)
    branch.fruits.append(Fruit(truth=truth, radius=radius, mass=mass, stem_length=stem_length, stem_diameter_mm=stem_d,
                               junction=hinge, junction_point=junction, rest_orientation=(0.0, 0.0, 0.0, 1.0),
                               torsion_k=k_t, torsion_c=2.0 * prm.torsion_damping_ratio * math.sqrt(k_t * inertia),
                               offset_local=np.array([approach, lateral, lateral_angle]), leaf=leaf))


def build(world: SimWorld, scenario: Any) -> AppleBranch:
    """Build the branch described by ``scenario`` into ``world`` and register its step hook.

    ``scenario`` may be a mapping or an object with: ``fruits.count``, ``fruits.ripe_fraction``,
    ``layout`` (a :class:`Layout` or a mapping of its fields), ``disturbances`` (the knobs of
    ``DISTURBANCE_DEFAULTS`` as ``[lo, hi]`` ranges and ``leaf_interference`` as a probability, drawn
    per fruit from ``world.rng``) and optionally ``model`` (a :class:`ModelParams` or mapping). Fruits
    hang evenly spaced along the branch; ``round(count * ripe_fraction)`` of them, chosen by the seed,
    are ripe.
    """
    fruits = field_of(scenario, "fruits", {})
    count = int(field_of(fruits, "count", 4))
    ripe_count = int(round(count * float(field_of(fruits, "ripe_fraction", 0.5))))
    layout = Layout.from_mapping(field_of(scenario, "layout"))
    model = field_of(scenario, "model")
    params = model if isinstance(model, ModelParams) else ModelParams(**(model or {}))
    branch = AppleBranch(world, layout, params)
    _build_static(world, branch)
    ripe = np.zeros(count, dtype=bool)
    ripe[world.rng.permutation(count)[:ripe_count]] = True
    ranges, leaf_probability = _disturbance_ranges(field_of(scenario, "disturbances"))
    ox = layout.origin[0]
    spacing = layout.row_length_m / max(count, 1)
    for i in range(count):
        x = ox - layout.row_length_m / 2 + (i + 0.5) * spacing + float(world.rng.uniform(-1, 1)) * layout.x_jitter_m
        _add_fruit(world, branch, len(world.fruits), x, bool(ripe[i]), ranges, leaf_probability)
    return branch
