"""A sweet-pepper plant: fruits on peduncles of varied pose among stems and leaves, a basket and a chute.

Paper: seeds/002_39f0fad5e9b63951.txt: section III.A (the end-effector grasps the peduncle and cuts it;
a fruit recovery device), III.C and Fig. 7 (peduncles tilt about the camera's X and Y axes; fruits
hang down under gravity), IV.C and Table II (failures: d) the peduncle not completely cut off, e) the
plant shook). ALGORITHMS.md section 3 and issue 3 give the scenario fields. The paper gives no plant
mechanics; the figures below are stated where they are chosen.

The plant (all static: compound bodies ``plant_bodies`` of at most 16 shapes each): ``stems`` vertical main stems along the row,
short side branches from the stems towards the robot (-y), each ending just above a *node* where a
peduncle starts, and leaves on the stems (kept ``leaf_clearance_m`` from every picking point, fruit and the
straight approach corridor in front of it).

One fruit (SI units; the scenario gives millimetres and grams):

* a capsule (diameter 70-90 mm, height 1.0-1.25 times that, 150-250 g: a blocky bell pepper), red
  when ripe and green when not, with the peduncle (a capsule of ``stem_diameter_mm``, 45-60 mm long)
  fixed to its top: one two-link multibody, so the whole fruit swings on its peduncle;
* pose: the peduncle leaves the node tilted ``peduncle_tilt_deg`` from the vertical, towards an azimuth
  drawn per fruit (re-drawn until the fruit clears the stems and the other fruits);
* attachment: a ball joint (pybullet P2P constraint ``attach``) between the peduncle's top and the
  node, a small body on springs. The node is held at its rest position by a translational
  spring-damper (``plant_stiffness_n_per_m``: the stem and branch bending, 400 N/m, so a 10 N push moves
  it 25 mm) and the fruit's orientation by a rotational one (``peduncle_bending_nm_per_rad``: the
  peduncle's bending stiffness at the node), both preloaded so that the rest pose is the equilibrium;
  the reactions go to the ground. Forces are applied every step (explicit; omega dt < 0.2);
* detachment only by cutting. The cutter hands the sector its blade swept each step to ``cut``; the
  peduncle's cross-section is sampled by ``fibres`` points (a Vogel spiral over the disc) and a fibre is
  cut when its line (parallel to the peduncle's axis, between node and calyx) crosses the blade plane
  inside the swept sector. The cut fraction f is the share of fibres cut, accumulated over strokes.
  The attachment's load ``|F|`` (``getConstraintState``) is read every step while the fruit is awake
  and the peduncle breaks (``removeConstraint``) when it exceeds what the uncut fibres carry::

        F_break = sigma * pi d^2 / 4 * (1 - f)

  with the tissue's tensile strength sigma = ``tensile_strength_mpa`` (2 MPa: green plant tissue is
  1-10 MPa; 100 N for an 8 mm peduncle). A full cut (f = 1) drops the fruit; a cut that misses (f = 0)
  or crosses the peduncle only partly (a blade reaching too short, a grip at the wrong depth) leaves
  f < 1 and the fruit on the plant (paper failure d); the detach is cause ``cut`` when the remaining
  strength is below three times the fruit's weight, otherwise ``torn``;
* pulling does not detach: a pull through the jaws is limited by their friction (2 mu F = 35 N at the
  paper's 17.3 N, below F_break for any peduncle above 4.7 mm), so the plant bends and the jaws slip.
  Only a pull above F_break (a rigid hand) tears the fruit off: ``detach`` with cause ``torn`` and
  ``damage`` (cause ``torn``: a ripped peduncle and calyx);
* plant shook (paper failure e): when the node is moved more than ``shake_threshold_mm`` from rest,
  ``plant_shook`` (fruit, displacement_mm) is emitted, once until it comes back within half of it;
* blade damage: a blade edge that enters a fruit body (a cut made too low, through the shoulder)
  damages it (``damage``, cause ``blade``);
* after a cut, the part of the peduncle above the blade stays on the plant. The fruit keeps the whole
  peduncle body, so contacts with it on the node side of the cut plane (jaws that held the plant's
  stub) are switched off: those jaws no longer hold the fruit;
* deposit / lost: the basket (``crate``, a ``props.Crate``) with the recovery chute (``chute``) beside it,
  an inclined trough whose lower lip pours into the basket. A detached fruit that comes to rest inside
  the basket is ``deposited``; one that reaches the floor outside it is ``lost``.

Cost: a fruit is *dormant*, held where it rests (built, its rest pose) by a fixed constraint, asleep
(``SimWorld.put_to_sleep``, once the hold carries it) and simulated without any per-step work, until a
watched effector comes within ``wake_radius_m`` of its picking point or its hold carries a load other
than its weight or anything touches it (checked every ``sweep_steps`` steps). It is then *awake*:
springs applied and load checked every step; it goes dormant again when no effector is near and it
has been at rest within 1 mm of its rest pose for ``2 sweep_steps`` steps (before its springs are
applied for the next step, so the hold alone carries it from then on), and stays awake after
detaching until it has landed.
A body that comes near wakes it too: bullet wakes the sleeping fruit's island, and its hold reads no
load in that step (``SimWorld``).

Colours (RGBA, with HSV for the colour detectors):

=========  ======================  ===========================  ===================
part       RGBA                    HSV (deg, S, V)              separated by
=========  ======================  ===========================  ===================
ripe       (0.78, 0.07, 0.05)      (2, 0.94, 0.78)              red hue
unripe     (0.20, 0.66, 0.06)      (106, 0.91, 0.66)            S > 0.8 (plant < 0.65)
leaf       (0.13, 0.30, 0.12)      (117, 0.60, 0.30)
stem       (0.28, 0.42, 0.20)      (98, 0.52, 0.42)
peduncle   (0.40, 0.50, 0.22)      (81, 0.56, 0.50)             yellower than stems
=========  ======================  ===========================  ===================

Events (``world.emit``): ``cut`` (fruit, fraction), ``detach`` (fruit, cause, force_n, cut_fraction),
``damage`` (fruit, cause, force_n), ``plant_shook`` (fruit, displacement_mm), ``deposit`` (fruit),
``lost`` (fruit).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.sim import props
from harvest_bt.sim.grippers.swing_cutter import BladeSweep
from harvest_bt.sim.crops.common import (NearTest, at_rest, disturbance_ranges, distance, draw, field_of,
                                         grasp_centre, tie_safe)
from harvest_bt.sim.world import FruitTruth, SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

RIPE_RGBA = (0.78, 0.07, 0.05, 1.0)
UNRIPE_RGBA = (0.20, 0.66, 0.06, 1.0)
LEAF_RGBA = (0.13, 0.30, 0.12, 1.0)
STEM_RGBA = (0.28, 0.42, 0.20, 1.0)
PEDUNCLE_RGBA = (0.40, 0.50, 0.22, 1.0)
CHUTE_RGBA = (0.82, 0.82, 0.78, 1.0)
GRAVITY = 9.81
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
ORIGIN = (0.0, 0.0, 0.0)
MAX_SHAPES = 16
"""pybullet's limit on the shapes of one compound (MAX_COMPOUND_COLLISION_SHAPES); more crash it."""


def break_force(diameter_mm: float, tensile_strength_mpa: float, cut_fraction: float = 0.0) -> float:
    """F_break: what the peduncle's uncut fibres carry (N), ``sigma * pi d^2 / 4 * (1 - f)``."""
    return tensile_strength_mpa * math.pi * diameter_mm ** 2 / 4.0 * max(0.0, 1.0 - cut_fraction)


def fibre_offsets(count: int) -> np.ndarray:
    """``count`` points spread evenly over the unit disc (Vogel spiral), shape (count, 2)."""
    k = np.arange(count)
    rho = np.sqrt((k + 0.5) / count)
    theta = k * GOLDEN_ANGLE
    return np.stack([rho * np.cos(theta), rho * np.sin(theta)], axis=1)


def fibres_cut(sweep: BladeSweep, node: np.ndarray, calyx: np.ndarray, radius: float,
               offsets: np.ndarray) -> np.ndarray:
    """Per fibre of the peduncle from ``node`` to ``calyx``: does it cross the swept sector."""
    axis = calyx - node
    length = float(np.linalg.norm(axis))
    axis = axis / length
    a = np.cross(axis, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 0.1:
        a = np.cross(axis, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(axis, a)
    origins = node + radius * (offsets[:, :1] * a + offsets[:, 1:] * b)
    t, points = sweep.crossings(origins, axis)
    return (t >= 0.0) & (t <= length) & sweep.contains(points)


@dataclass(frozen=True)
class Layout:
    """Crop-specific scenario fields of the pepper row (metres unless named otherwise)."""

    origin: tuple[float, float, float] = (0.0, 0.66, 0.0)
    """Centre of the row on the floor: the stems stand at y = origin y, the row runs along x."""
    row_length_m: float = 0.6
    stems: int = 3
    stem_height_m: float = 1.5
    stem_radius_m: float = 0.008
    node_height_m: tuple[float, float] = (0.9, 1.3)
    node_spacing_m: float = 0.18
    """Least vertical distance between two nodes of one stem."""
    branch_length_m: tuple[float, float] = (0.09, 0.11)
    """From the stem's axis to the node, towards the robot (-y)."""
    branch_yaw_deg: float = 25.0
    branch_radius_m: float = 0.005
    peduncle_length_m: tuple[float, float] = (0.045, 0.06)
    fruit_diameter_mm: tuple[float, float] = (70.0, 90.0)
    fruit_aspect: tuple[float, float] = (1.0, 1.25)
    """Fruit height over diameter."""
    fruit_mass_g: tuple[float, float] = (150.0, 250.0)
    tilt_azimuth_deg: tuple[float, float] = (-180.0, 180.0)
    """Direction the fruit swings out to from below its node (0 = +x, -90 = towards the robot)."""
    leaves: int = 10
    leaf_size_m: tuple[float, float] = (0.12, 0.07)
    leaf_height_m: tuple[float, float] = (0.6, 1.45)
    leaf_clearance_m: float = 0.08
    corridor_m: float = 0.25
    """Length of the approach corridor towards the robot (-y) from each picking point kept free of leaves."""
    basket_position: tuple[float, float] = (-0.45, -0.15)
    basket_size_m: tuple[float, float, float] = (0.40, 0.30, 0.20)
    chute_length_m: float = 0.42
    chute_width_m: float = 0.18
    chute_slope_deg: float = 35.0
    chute_yaw_deg: float = 90.0
    """Heading from the chute's lower lip up to its mouth (90 = +y)."""
    chute_lip_height_m: float = 0.10
    """Height of the lower lip above the basket's rim."""
    chute_lip_inset_m: float = 0.06
    """Horizontal distance from the basket's centre to the point under the lip."""
    chute_friction: float = 0.2
    floor: bool = True
    """Add a ground plane at z = 0 (leave false if the scenario builds one)."""

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | Layout | None) -> Layout:
        return dataclass_from_mapping(cls, values, "sweet_pepper layout")


DISTURBANCE_DEFAULTS: dict[str, tuple[float, float]] = {
    "peduncle_tilt_deg": (0.0, 25.0),
    "stem_diameter_mm": (6.0, 10.0),
}
"""Uniform [lo, hi] ranges drawn per fruit when the scenario does not give them."""


@dataclass(frozen=True)
class ModelParams:
    """Mechanics, thresholds and timing of the plant model (see the module docstring)."""

    plant_stiffness_n_per_m: float = 400.0
    plant_damping: float = 6.0
    peduncle_bending_nm_per_rad: float = 1.5
    peduncle_damping: float = 0.03
    tensile_strength_mpa: float = 2.0
    fibres: int = 256
    shake_threshold_mm: float = 15.0
    wake_radius_m: float = 0.15
    sweep_steps: int = 24
    node_mass_kg: float = 0.03
    fruit_friction: float = 0.8
    peduncle_friction: float = 0.9
    damping: float = 0.05
    """Linear and angular damping of the fruit (air)."""
    settle_speed: float = 0.03


@dataclass
class PepperFruit:
    """Simulation handles and drawn properties of one fruit (ground truth; never for perception)."""

    truth: FruitTruth
    radius: float
    half_height: float
    mass: float
    peduncle_diameter_mm: float
    peduncle_length: float
    node: int
    attach: int | None
    hold: int | None
    node_rest: np.ndarray
    rest_position: np.ndarray
    rest_orientation: tuple[float, float, float, float]
    preload_torque: np.ndarray
    cut: np.ndarray
    weight: float
    """(fruit + node mass) g: what the dormant hold carries at rest."""
    strength: float
    """F_break of the uncut fibres now (``break_force`` at the counted cut fraction; updated on a cut)."""
    awake: bool = False
    shook: bool = False
    cut_plane: BladeSweep | None = None
    cut_changed: bool = False
    quiet_steps: int = 0
    drowsy: bool = False
    """Dormant, and not yet put to sleep: its hold is first read carrying the fruit, at the next sweep
    (``SimWorld.put_to_sleep``)."""
    # Per-step constants as plain floats, so the awake fruit's step converts nothing.
    node_rest_xyz: tuple[float, float, float] = field(init=False)
    preload_xyz: tuple[float, float, float] = field(init=False)
    rest_inverse: tuple[float, float, float, float] = field(init=False)

    def __post_init__(self) -> None:
        self.node_rest_xyz = tuple(self.node_rest.tolist())
        self.preload_xyz = tuple(self.preload_torque.tolist())
        self.rest_inverse = p.invertTransform([0, 0, 0], self.rest_orientation)[1]

    @property
    def cut_fraction(self) -> float:
        return float(self.cut.mean())


@dataclass
class Watched:
    body: int
    link: int
    tcp_local: np.ndarray
    lever: float = field(init=False)
    """The grasp centre's distance from the link frame's origin."""

    def __post_init__(self) -> None:
        self.lever = float(np.linalg.norm(self.tcp_local))


@dataclass(frozen=True)
class RecoveryChute:
    """The fruit recovery chute: an inclined trough from ``mouth`` (top) down to ``lip`` over the basket."""

    body: int
    lip: np.ndarray
    mouth: np.ndarray
    heading: np.ndarray
    width: float

    @property
    def release_point(self) -> np.ndarray:
        """Where to let a fruit go (the grasp centre, the fruit hanging below it): 0.15 m above the middle
        of the trough."""
        return self.lip + 0.5 * (self.mouth - self.lip) + np.array([0.0, 0.0, 0.15])


def _rotation_vector(q_from: tuple, q_to: tuple) -> np.ndarray:
    """World-frame rotation vector taking orientation ``q_from`` to ``q_to``."""
    inverse = p.invertTransform([0, 0, 0], q_from)[1]
    delta = p.multiplyTransforms([0, 0, 0], q_to, [0, 0, 0], inverse)[1]
    axis, angle = p.getAxisAngleFromQuaternion(delta)
    if angle > math.pi:
        angle -= 2.0 * math.pi
    return np.array(axis) * angle


class SweetPepperPlant:
    """The built row: fruits, basket, chute and the per-step model. Build it with :func:`build`."""

    def __init__(self, world: SimWorld, layout: Layout, params: ModelParams) -> None:
        self.world, self.layout, self.params = world, layout, params
        self.fruits: list[PepperFruit] = []
        self.watched: list[Watched] = []
        self.plant_body = -1
        self.plant_bodies: list[int] = []
        self.floor_body = -1
        self.crate: props.Crate | None = None
        self.chute: RecoveryChute | None = None
        self._offsets = fibre_offsets(params.fibres)
        self._picking: NearTest | None = None
        world.add_step_hook(self._on_step)

    # ---- wiring -------------------------------------------------------------------------------
    def watch(self, body: int, link: int = -1, tcp_local: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Let an effector (its grasp centre ``tcp_local`` in its link frame) wake the fruits it nears."""
        self.watched.append(Watched(body, link, np.asarray(tcp_local, dtype=float)))

    def fruit(self, fruit_id: int) -> PepperFruit:
        return self.fruits[fruit_id]

    # ---- geometry -----------------------------------------------------------------------------
    def peduncle_ends(self, fruit: PepperFruit) -> tuple[np.ndarray, np.ndarray]:
        """World positions of the peduncle's top (at the node) and bottom (the calyx) now."""
        pos, orn = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=self.world.client)
        axis = np.array(p.getMatrixFromQuaternion(orn))[[2, 5, 8]]
        calyx = np.array(pos) + fruit.half_height * axis
        return calyx + fruit.peduncle_length * axis, calyx

    def picking_point(self, fruit: PepperFruit) -> np.ndarray:
        """The recommended grasp point now: 60 % of the way down from the node to the calyx."""
        top, calyx = self.peduncle_ends(fruit)
        return top + 0.6 * (calyx - top)

    def load(self, fruit: PepperFruit) -> float:
        """|F| of the attachment (the node's ball joint), N; 0 when detached."""
        if fruit.attach is None:
            return 0.0
        state = p.getConstraintState(fruit.attach, physicsClientId=self.world.client)
        return float(math.sqrt(state[0] ** 2 + state[1] ** 2 + state[2] ** 2))

    def node_displacement(self, fruit: PepperFruit) -> float:
        pos = p.getBasePositionAndOrientation(fruit.node, physicsClientId=self.world.client)[0]
        return float(np.linalg.norm(np.array(pos) - fruit.node_rest))

    def strength(self, fruit: PepperFruit) -> float:
        return break_force(fruit.peduncle_diameter_mm, self.params.tensile_strength_mpa, fruit.cut_fraction)

    # ---- cutting ------------------------------------------------------------------------------
    def cut(self, sweep: BladeSweep) -> None:
        """Apply one step of a blade's sweep: cut the fibres it crosses, damage fruit it enters."""
        reach = sweep.reach
        for fruit in self.fruits:
            truth = fruit.truth
            if truth.deposited or truth.lost:
                continue
            top, calyx = self.peduncle_ends(fruit)
            if np.linalg.norm((top + calyx) / 2.0 - sweep.pivot) > reach + fruit.peduncle_length + 2 * fruit.radius:
                continue
            self._blade_into_fruit(fruit, sweep, calyx)
            if fruit.attach is not None:
                self._cut_fibres(fruit, sweep, top, calyx)
            if sweep.final and fruit.cut_changed:
                fruit.cut_changed = False
                self.world.emit("cut", fruit=truth.fruit_id, fraction=round(fruit.cut_fraction, 4))

    def _cut_fibres(self, fruit: PepperFruit, sweep: BladeSweep, top: np.ndarray, calyx: np.ndarray) -> None:
        hits = fibres_cut(sweep, top, calyx, fruit.peduncle_diameter_mm / 2000.0, self._offsets)
        fresh = hits & ~fruit.cut
        if fresh.any():
            fruit.cut |= hits
            # the cut fraction counted rather than averaged (the same double)
            fruit.strength = break_force(fruit.peduncle_diameter_mm, self.params.tensile_strength_mpa,
                                         np.count_nonzero(fruit.cut) / fruit.cut.size)
            fruit.cut_plane, fruit.cut_changed = sweep, True
            self._wake(fruit)
            fruit.truth.extra["cut_fraction"] = fruit.cut_fraction

    def _blade_into_fruit(self, fruit: PepperFruit, sweep: BladeSweep, calyx: np.ndarray) -> None:
        if fruit.truth.damaged:
            return
        pos = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=self.world.client)[0]
        centre = np.array(pos)
        axis = (calyx - centre) / fruit.half_height
        core = max(0.0, fruit.half_height - fruit.radius)
        rel = sweep.edge_points() - centre
        along = np.clip(rel @ axis, -core, core)
        inside = np.linalg.norm(rel - along[:, None] * axis, axis=1) < fruit.radius
        if inside.any():
            self._damage(fruit, 0.0, "blade")

    # ---- per step -----------------------------------------------------------------------------
    def _near(self) -> list[bool]:
        """Per fruit: is a watched grasp centre within the wake radius of its picking point now? (plain
        floats; the centre of an effector whose link is far from every fruit is not computed)"""
        if self._picking is None or len(self._picking.points) != len(self.fruits):
            self._picking = NearTest([tuple(float(v) for v in f.truth.extra["picking_point"]) for f in self.fruits],
                                     self.params.wake_radius_m)
        tcps, cid = [], self.world.client
        for w in self.watched:       # pybullet's positional arguments: keywords are looked up by name
            if w.link < 0:
                pos, orn = p.getBasePositionAndOrientation(w.body, cid)
            else:
                st = p.getLinkState(w.body, w.link, 0, 0, cid)
                pos, orn = st[4], st[5]
            if not self._picking.beyond(pos, w.lever):
                tcps.append(grasp_centre(pos, p.getMatrixFromQuaternion(orn), w.tcp_local))
        return self._picking(tcps)

    def _on_step(self, world: SimWorld) -> None:
        near = self._near()
        sweep = world.steps % self.params.sweep_steps == 0
        for fruit, is_near in zip(self.fruits, near):
            truth = fruit.truth
            if truth.lost or truth.deposited:
                continue
            if not fruit.awake:
                if is_near or (sweep and self._hold_disturbed(fruit)):
                    self._wake(fruit)
                else:
                    if sweep and fruit.drowsy:
                        self._put_to_sleep(fruit)
                    continue
            self._update(fruit, is_near)

    def _hold_disturbed(self, fruit: PepperFruit) -> bool:
        """Something touches the dormant fruit, or its hold carries other than its weight."""
        cid = self.world.client                  # positional arguments: faster than keywords
        if p.getContactPoints(fruit.truth.body, -1, -2, -2, cid):
            return True
        state = p.getConstraintState(fruit.hold, cid)
        weight = fruit.weight
        return abs(math.sqrt(state[0] ** 2 + state[1] ** 2 + state[2] ** 2) - weight) > max(0.5, 0.3 * weight)

    def _wake(self, fruit: PepperFruit) -> None:
        fruit.drowsy = False
        if fruit.hold is not None:
            p.removeConstraint(fruit.hold, physicsClientId=self.world.client)
            fruit.hold = None
        for body in (fruit.truth.body, fruit.node):
            self.world.keep_awake(body)
        fruit.awake = True

    def _go_dormant(self, fruit: PepperFruit) -> None:
        """Dormant: held where it rests (built, at its rest pose; held at the rest pose instead, a fruit
        resting a fraction of a millimetre off it was snapped there, and the snap woke it at once) and
        stopped; put to sleep with its node once the hold carries it (``_put_to_sleep``)."""
        fruit.quiet_steps = 0
        fruit.hold = self.world.hold_still(fruit.truth.body)
        p.resetBaseVelocity(fruit.node, (0, 0, 0), (0, 0, 0), physicsClientId=self.world.client)
        for body in (fruit.truth.body, fruit.node):  # bullet's own rule, until the hook puts them to sleep
            self.world.allow_sleeping(body)
        fruit.awake, fruit.drowsy = False, True

    def _put_to_sleep(self, fruit: PepperFruit) -> None:
        fruit.drowsy = False
        for body in (fruit.truth.body, fruit.node):
            self.world.put_to_sleep(body)

    def _update(self, fruit: PepperFruit, is_near: bool) -> None:
        if fruit.attach is None:
            self._check_landing(fruit)
            return
        state = self._spring_state(fruit)
        node_pos, _, _, lin, ang = state
        threshold = self.params.shake_threshold_mm / 1000.0
        displacement = tie_safe(distance(node_pos, fruit.node_rest_xyz), (0.001, threshold, threshold / 2.0),
                                lambda: np.linalg.norm(np.array(node_pos) - fruit.node_rest))  # node_displacement
        quiet = not is_near and displacement < 0.001 and at_rest(lin, ang)
        fruit.quiet_steps = fruit.quiet_steps + 1 if quiet else 0
        if fruit.quiet_steps >= 2 * self.params.sweep_steps:
            self._go_dormant(fruit)         # before the springs: from the next step on, the hold carries it
            return
        self._apply_springs(fruit, state)
        self._check_break(fruit)
        if fruit.attach is None:
            return
        self._check_shake(fruit, displacement)

    def _spring_state(self, fruit: PepperFruit) -> tuple[tuple, tuple, tuple, tuple, tuple]:
        """The node's position and velocity, and the fruit's orientation and linear and angular velocity."""
        cid, body = self.world.client, fruit.truth.body
        pos = p.getBasePositionAndOrientation(fruit.node, cid)[0]
        orn = p.getBasePositionAndOrientation(body, cid)[1]
        lin, omega = p.getBaseVelocity(body, cid)
        return pos, p.getBaseVelocity(fruit.node, cid)[0], orn, lin, omega

    def _apply_springs(self, fruit: PepperFruit, state: tuple[tuple, tuple, tuple, tuple, tuple]) -> None:
        """Apply the node's and the peduncle's spring-dampers for the next step, from ``_spring_state``
        (forces change no state until the next step).

        Plain floats, evaluated elementwise in the same order as the array expressions
        ``-k (x - x0) - c v`` (+ the weight on z) and ``-k_b r - c_b omega + preload``, so the forces are
        the same doubles. pybullet's positional arguments: it looks keywords up by name on every call."""
        prm, cid, body = self.params, self.world.client, fruit.truth.body
        pos, (vx, vy, vz), orn, _, omega = state
        x, y, z = pos
        x0, y0, z0 = fruit.node_rest_xyz
        k, c = -prm.plant_stiffness_n_per_m, prm.plant_damping
        force = (k * (x - x0) - c * vx, k * (y - y0) - c * vy, k * (z - z0) - c * vz + fruit.weight)
        p.applyExternalForce(fruit.node, -1, force, pos, p.WORLD_FRAME, cid)
        # _rotation_vector(rest, orn)
        (ax, ay, az), angle = p.getAxisAngleFromQuaternion(p.multiplyTransforms(ORIGIN, orn, ORIGIN,
                                                                                  fruit.rest_inverse)[1])
        if angle > math.pi:
            angle -= 2.0 * math.pi
        (wx, wy, wz), (tx, ty, tz) = omega, fruit.preload_xyz
        kb, cb = -prm.peduncle_bending_nm_per_rad, prm.peduncle_damping
        torque = (kb * (ax * angle) - cb * wx + tx, kb * (ay * angle) - cb * wy + ty, kb * (az * angle) - cb * wz + tz)
        p.applyExternalTorque(body, -1, torque, p.WORLD_FRAME, cid)

    def _check_shake(self, fruit: PepperFruit, displacement: float) -> None:
        """``displacement`` only compares with the thresholds (``tie_safe``); the event reports numpy's."""
        threshold = self.params.shake_threshold_mm / 1000.0
        if not fruit.shook and displacement > threshold:
            fruit.shook = True
            fruit.truth.extra["plant_shook"] = fruit.truth.extra.get("plant_shook", 0) + 1
            self.world.emit("plant_shook", fruit=fruit.truth.fruit_id,
                            displacement_mm=round(1000.0 * self.node_displacement(fruit), 2))
        elif fruit.shook and displacement < threshold / 2.0:
            fruit.shook = False

    def _check_break(self, fruit: PepperFruit) -> None:
        state = p.getConstraintState(fruit.attach, self.world.client)        # self.load(fruit)
        load = math.sqrt(state[0] ** 2 + state[1] ** 2 + state[2] ** 2)
        strength = fruit.strength
        if load <= strength:
            return
        cause = "cut" if strength < 3.0 * fruit.weight and fruit.cut_fraction > 0.0 else "torn"
        p.removeConstraint(fruit.attach, physicsClientId=self.world.client)
        fruit.attach = None
        fruit.truth.attached = False
        fruit.truth.extra.update(detach_force_n=load, detach_cause=cause)
        self.world.emit("detach", fruit=fruit.truth.fruit_id, cause=cause, force_n=round(load, 4),
                        cut_fraction=round(fruit.cut_fraction, 4))
        if cause == "torn":
            self._damage(fruit, load, "torn")
        elif fruit.cut_plane is not None:
            self._release_stub_contacts(fruit)

    def _release_stub_contacts(self, fruit: PepperFruit) -> None:
        """Contacts on the peduncle above the cut held the plant's stub, not the fruit: switch them off."""
        cid, plane = self.world.client, fruit.cut_plane
        top, _ = self.peduncle_ends(fruit)
        node_side = np.sign(plane.side(top)[0])
        for cp in p.getContactPoints(bodyA=fruit.truth.body, linkIndexA=0, physicsClientId=cid):
            if np.sign(plane.side(np.array(cp[5]))[0]) == node_side:
                p.setCollisionFilterPair(fruit.truth.body, cp[2], 0, cp[4], 0, physicsClientId=cid)

    def _damage(self, fruit: PepperFruit, force: float, cause: str) -> None:
        if fruit.truth.damaged:
            return
        fruit.truth.damaged = True
        fruit.truth.extra["damage_cause"] = cause
        self.world.emit("damage", fruit=fruit.truth.fruit_id, force_n=round(force, 4), cause=cause)

    def _check_landing(self, fruit: PepperFruit) -> None:
        cid = self.world.client
        pos = np.array(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=cid)[0])
        speed = float(np.linalg.norm(p.getBaseVelocity(fruit.truth.body, physicsClientId=cid)[0]))
        inside = self.crate.contains(pos)
        if inside and speed < self.params.settle_speed:
            fruit.truth.deposited = True
            self.world.emit("deposit", fruit=fruit.truth.fruit_id)
        elif not inside and pos[2] < fruit.half_height + 0.02:
            fruit.truth.lost = True
            self.world.emit("lost", fruit=fruit.truth.fruit_id)
        if fruit.truth.deposited or fruit.truth.lost:     # no model moves it any more
            self.world.allow_sleeping(fruit.truth.body)


# ---- building -------------------------------------------------------------------------------------
@dataclass
class _Parts:
    """Shapes of the static plant body, collected before it is created."""

    kinds: list[int] = field(default_factory=list)
    halves: list[list[float]] = field(default_factory=list)
    radii: list[float] = field(default_factory=list)
    lengths: list[float] = field(default_factory=list)
    positions: list[list[float]] = field(default_factory=list)
    orientations: list[list[float]] = field(default_factory=list)
    colours: list[list[float]] = field(default_factory=list)

    def add(self, kind: int, position: np.ndarray, orientation: tuple, rgba: tuple, half=(0, 0, 0),
            radius: float = 0.0, length: float = 0.0) -> None:
        self.kinds.append(kind)
        self.halves.append(list(half))
        self.radii.append(radius)
        self.lengths.append(length)
        self.positions.append(list(map(float, position)))
        self.orientations.append(list(orientation))
        self.colours.append(list(rgba))

    def cylinder(self, a: np.ndarray, b: np.ndarray, radius: float, rgba: tuple) -> None:
        """A cylinder from point a to point b."""
        axis = b - a
        length = float(np.linalg.norm(axis))
        self.add(p.GEOM_CYLINDER, (a + b) / 2.0, _z_to(axis / length), rgba, radius=radius, length=length)

    def bodies(self, client: int) -> list[int]:
        """Static bodies holding the shapes, at most ``MAX_SHAPES`` each (pybullet's compound limit)."""
        out = []
        for lo in range(0, len(self.kinds), MAX_SHAPES):
            part = slice(lo, lo + MAX_SHAPES)
            col = p.createCollisionShapeArray(self.kinds[part], radii=self.radii[part], halfExtents=self.halves[part],
                                              lengths=self.lengths[part], collisionFramePositions=self.positions[part],
                                              collisionFrameOrientations=self.orientations[part], physicsClientId=client)
            vis = p.createVisualShapeArray(self.kinds[part], radii=self.radii[part], halfExtents=self.halves[part],
                                           lengths=self.lengths[part], visualFramePositions=self.positions[part],
                                           visualFrameOrientations=self.orientations[part],
                                           rgbaColors=self.colours[part], physicsClientId=client)
            out.append(p.createMultiBody(0.0, col, vis, [0, 0, 0], physicsClientId=client))
        return out


def _z_to(direction: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion turning +z onto the unit vector ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, direction)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if direction[2] > 0 else (1.0, 0.0, 0.0, 0.0)
    return p.getQuaternionFromAxisAngle((axis / s).tolist(), math.atan2(s, float(direction @ z)))


@dataclass
class _Draft:
    """A fruit's drawn pose before its bodies exist."""

    stem: int
    node: np.ndarray
    axis: np.ndarray
    radius: float
    half_height: float
    mass: float
    length: float
    diameter_mm: float
    tilt_deg: float

    @property
    def centre(self) -> np.ndarray:
        return self.node - (self.length + self.half_height) * self.axis

    @property
    def bound(self) -> float:
        return max(self.radius, self.half_height)

    @property
    def picking(self) -> np.ndarray:
        return self.node - 0.6 * self.length * self.axis


def _stem_positions(lay: Layout) -> np.ndarray:
    ox, oy, _ = lay.origin
    xs = ox - lay.row_length_m / 2 + (np.arange(lay.stems) + 0.5) * lay.row_length_m / lay.stems
    return np.stack([xs, np.full(lay.stems, oy)], axis=1)


def _draw_fruit(world: SimWorld, lay: Layout, stem: int, stems: np.ndarray, ranges: dict, placed: list[_Draft]) -> _Draft:
    """Draw one fruit's node, tilt and size until it clears the stems and the fruits placed so far."""
    diameter = draw(world, lay.fruit_diameter_mm) / 1000.0
    radius = diameter / 2.0
    half_height = max(radius, draw(world, lay.fruit_aspect) * diameter / 2.0)
    mass = draw(world, lay.fruit_mass_g) / 1000.0
    length = draw(world, lay.peduncle_length_m)
    stem_d = draw(world, ranges["stem_diameter_mm"])
    tilt = math.radians(draw(world, ranges["peduncle_tilt_deg"]))
    for _ in range(500):
        z = draw(world, lay.node_height_m)
        yaw = math.radians(float(world.rng.uniform(-lay.branch_yaw_deg, lay.branch_yaw_deg)))
        reach = draw(world, lay.branch_length_m)
        sx, sy = stems[stem]
        node = np.array([sx + reach * math.sin(yaw), sy - reach * math.cos(yaw), z])
        azimuth = math.radians(draw(world, lay.tilt_azimuth_deg))
        axis = np.array([-math.sin(tilt) * math.cos(azimuth), -math.sin(tilt) * math.sin(azimuth), math.cos(tilt)])
        draft = _Draft(stem, node, axis, radius, half_height, mass, length, stem_d, math.degrees(tilt))
        if _clear(draft, lay, stems, placed):
            return draft
    raise ValueError(f"cannot place {len(placed) + 1} pepper fruits on {lay.stems} stems: widen node_height_m "
                     f"or row_length_m, or add stems")


def _branch(draft: _Draft, lay: Layout, stems: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The side branch's axis: from the stem down to just above the node (clear of the peduncle)."""
    sx, sy = stems[draft.stem]
    end = draft.node + np.array([0.0, 0.0, lay.branch_radius_m + draft.diameter_mm / 2000.0 + 0.002])
    return np.array([sx, sy, end[2] + 0.02]), end


def _clear(draft: _Draft, lay: Layout, stems: np.ndarray, placed: list[_Draft]) -> bool:
    centre = draft.centre
    for sx, sy in stems:
        if math.hypot(centre[0] - sx, centre[1] - sy) < draft.bound + lay.stem_radius_m + 0.01:
            return False
    for other in placed:
        if other.stem == draft.stem and abs(other.node[2] - draft.node[2]) < lay.node_spacing_m:
            return False
        if np.linalg.norm(other.centre - centre) < draft.bound + other.bound + 0.015:
            return False
        if np.linalg.norm(other.picking - draft.picking) < 0.1:
            return False
        if min(np.linalg.norm(other.node - centre) - draft.bound, np.linalg.norm(draft.node - other.centre) - other.bound) < 0.03:
            return False
        if _segment_distance(centre, *_branch(other, lay, stems)) < draft.bound + lay.branch_radius_m + 0.01:
            return False
        if _segment_distance(other.centre, *_branch(draft, lay, stems)) < other.bound + lay.branch_radius_m + 0.01:
            return False
    return True


def _segment_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = min(1.0, max(0.0, float((point - a) @ ab / (ab @ ab))))
    return float(np.linalg.norm(point - (a + t * ab)))


def _leaf_points(centre: np.ndarray, orientation: tuple, size: tuple[float, float]) -> np.ndarray:
    """A 5 x 3 grid over the leaf's blade."""
    rot = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    a, b = np.meshgrid(np.linspace(-0.5, 0.5, 5) * size[0], np.linspace(-0.5, 0.5, 3) * size[1])
    return centre + a.reshape(-1, 1) * rot[:, 0] + b.reshape(-1, 1) * rot[:, 1]


def _add_leaves(world: SimWorld, lay: Layout, stems: np.ndarray, drafts: list[_Draft], parts: _Parts) -> None:
    """Leaves on the stems, re-drawn until clear of every fruit, picking point and approach corridor."""
    keep_out = []
    for d in drafts:
        corridor = d.picking + np.linspace(0.0, lay.corridor_m, 8)[:, None] * np.array([0.0, -1.0, 0.0])
        keep_out += [(q, lay.leaf_clearance_m) for q in corridor]
        keep_out.append((d.centre, d.bound + 0.02))
    length, width = lay.leaf_size_m
    for _ in range(lay.leaves):
        for _try in range(30):
            sx, sy = stems[int(world.rng.integers(len(stems)))]
            z = draw(world, lay.leaf_height_m)
            azimuth = float(world.rng.uniform(-math.pi, math.pi))
            droop = float(world.rng.uniform(0.2, 0.7))
            direction = np.array([math.cos(azimuth) * math.cos(droop), math.sin(azimuth) * math.cos(droop), -math.sin(droop)])
            centre = np.array([sx, sy, z]) + (lay.stem_radius_m + length / 2.0) * direction
            orn = p.getQuaternionFromEuler([float(world.rng.uniform(-0.4, 0.4)), droop, azimuth])
            points = _leaf_points(centre, orn, lay.leaf_size_m)
            if all(np.linalg.norm(points - q, axis=1).min() >= r for q, r in keep_out):
                parts.add(p.GEOM_BOX, centre, orn, LEAF_RGBA, half=(length / 2, width / 2, 0.001))
                break


def _build_chute(world: SimWorld, lay: Layout, crate: props.Crate) -> RecoveryChute:
    """An inclined trough (floor, two side walls, a back wall at the mouth) whose lip pours into the basket."""
    cid = world.client
    yaw, slope = math.radians(lay.chute_yaw_deg), math.radians(lay.chute_slope_deg)
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    bx, by, bz = crate.position
    lip = np.array([bx, by, bz + crate.size[2] + lay.chute_lip_height_m]) + lay.chute_lip_inset_m * heading
    up = math.cos(slope) * heading + np.array([0.0, 0.0, math.sin(slope)])
    mouth = lip + lay.chute_length_m * up
    centre = (lip + mouth) / 2.0
    orn = p.getQuaternionFromEuler([0.0, -slope, yaw])       # the trough's local +x runs up the slope
    rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    half_l, half_w, wall = lay.chute_length_m / 2.0, lay.chute_width_m / 2.0, 0.004
    halves = [[half_l, half_w, wall], [half_l, wall, 0.035], [half_l, wall, 0.035], [wall, half_w, 0.05]]
    local = [[0, 0, -wall], [0, half_w + wall, 0.035], [0, -half_w - wall, 0.035], [half_l + wall, 0, 0.05]]
    positions = [(centre + rot @ np.array(c)).tolist() for c in local]
    colour = [list(CHUTE_RGBA)] * 4
    col = p.createCollisionShapeArray([p.GEOM_BOX] * 4, halfExtents=halves, collisionFramePositions=positions,
                                      collisionFrameOrientations=[list(orn)] * 4, physicsClientId=cid)
    vis = p.createVisualShapeArray([p.GEOM_BOX] * 4, halfExtents=halves, visualFramePositions=positions,
                                   visualFrameOrientations=[list(orn)] * 4, rgbaColors=colour, physicsClientId=cid)
    body = p.createMultiBody(0.0, col, vis, [0, 0, 0], physicsClientId=cid)
    p.changeDynamics(body, -1, lateralFriction=lay.chute_friction, physicsClientId=cid)
    return RecoveryChute(body, lip, mouth, heading, lay.chute_width_m)


def _build_static(world: SimWorld, plant: SweetPepperPlant, stems: np.ndarray, drafts: list[_Draft]) -> None:
    lay, cid = plant.layout, world.client
    parts = _Parts()
    for sx, sy in stems:
        parts.cylinder(np.array([sx, sy, 0.0]), np.array([sx, sy, lay.stem_height_m]), lay.stem_radius_m, STEM_RGBA)
    for d in drafts:
        parts.cylinder(*_branch(d, lay, stems), lay.branch_radius_m, STEM_RGBA)
    _add_leaves(world, lay, stems, drafts, parts)
    plant.plant_bodies = parts.bodies(cid)
    plant.plant_body = plant.plant_bodies[0]
    plant.crate = props.add_crate(cid, (*lay.basket_position, 0.0), lay.basket_size_m, wall=0.006)
    plant.chute = _build_chute(world, lay, plant.crate)
    if lay.floor:
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        plant.floor_body = p.createMultiBody(0, plane, -1, (0, 0, 0), physicsClientId=cid)


def _fruit_body(world: SimWorld, plant: SweetPepperPlant, d: _Draft, ripe: bool) -> int:
    """The fruit capsule with its peduncle fixed on top: one two-link multibody at its rest pose."""
    cid, prm = world.client, plant.params
    core = max(0.002, 2.0 * (d.half_height - d.radius))
    rgba = RIPE_RGBA if ripe else UNRIPE_RGBA
    fruit_col = p.createCollisionShape(p.GEOM_CAPSULE, radius=d.radius, height=core, physicsClientId=cid)
    fruit_vis = p.createVisualShape(p.GEOM_CAPSULE, radius=d.radius, length=core, rgbaColor=rgba, physicsClientId=cid)
    r_p = d.diameter_mm / 2000.0
    ped_len = max(0.002, d.length - 2.0 * r_p)
    ped_col = p.createCollisionShape(p.GEOM_CAPSULE, radius=r_p, height=ped_len, physicsClientId=cid)
    ped_vis = p.createVisualShape(p.GEOM_CAPSULE, radius=r_p, length=ped_len, rgbaColor=PEDUNCLE_RGBA, physicsClientId=cid)
    body = p.createMultiBody(
        d.mass, fruit_col, fruit_vis, d.centre.tolist(), _z_to(d.axis),
        linkMasses=[0.005], linkCollisionShapeIndices=[ped_col], linkVisualShapeIndices=[ped_vis],
        linkPositions=[[0, 0, d.half_height + d.length / 2.0]], linkOrientations=[[0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
        linkParentIndices=[0], linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]], physicsClientId=cid)
    p.changeDynamics(body, -1, lateralFriction=prm.fruit_friction, linearDamping=prm.damping,
                     angularDamping=prm.damping, physicsClientId=cid)
    p.changeDynamics(body, 0, lateralFriction=prm.peduncle_friction, physicsClientId=cid)
    return body


def _node_body(world: SimWorld, plant: SweetPepperPlant, position: np.ndarray) -> int:
    cid = world.client
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.006, physicsClientId=cid)
    node = p.createMultiBody(plant.params.node_mass_kg, shape, -1, position.tolist(), physicsClientId=cid)
    p.setCollisionFilterGroupMask(node, -1, 0, 0, physicsClientId=cid)
    p.changeDynamics(node, -1, linearDamping=0.0, angularDamping=0.5, physicsClientId=cid)
    return node


def _add_fruit(world: SimWorld, plant: SweetPepperPlant, fruit_id: int, d: _Draft, ripe: bool) -> None:
    cid, prm = world.client, plant.params
    body = _fruit_body(world, plant, d, ripe)
    node = _node_body(world, plant, d.node)
    attach = p.createConstraint(body, 0, node, -1, p.JOINT_POINT2POINT, [0, 0, 0], [0, 0, d.length / 2.0],
                                [0, 0, 0], physicsClientId=cid)
    p.changeConstraint(attach, maxForce=1e4, physicsClientId=cid)
    total = d.mass + 0.005
    com = (d.mass * d.centre + 0.005 * (d.node - d.length / 2.0 * d.axis)) / total
    preload = -np.cross(com - d.node, [0.0, 0.0, -total * GRAVITY])          # balances gravity's torque at rest
    truth = FruitTruth(fruit_id=fruit_id, body=body, crop="sweet_pepper", ripe=ripe, extra={
        "rest_position": d.centre, "picking_point": d.picking, "node": d.node.copy(),
        "calyx": d.node - d.length * d.axis, "peduncle_axis": d.axis.copy(), "diameter_mm": 2000.0 * d.radius,
        "height_mm": 2000.0 * d.half_height, "mass_g": 1000.0 * d.mass, "stem_diameter_mm": d.diameter_mm,
        "peduncle_length_mm": 1000.0 * d.length, "peduncle_tilt_deg": d.tilt_deg, "cut_fraction": 0.0,
        "break_force_n": break_force(d.diameter_mm, prm.tensile_strength_mpa)})
    world.fruits.append(truth)
    fruit = PepperFruit(truth=truth, radius=d.radius, half_height=d.half_height, mass=total,
                        peduncle_diameter_mm=d.diameter_mm, peduncle_length=d.length, node=node, attach=attach,
                        hold=None, node_rest=d.node.copy(), rest_position=d.centre, rest_orientation=_z_to(d.axis),
                        preload_torque=preload, cut=np.zeros(prm.fibres, dtype=bool),
                        weight=(total + prm.node_mass_kg) * GRAVITY,
                        strength=break_force(d.diameter_mm, prm.tensile_strength_mpa))
    plant.fruits.append(fruit)
    plant._go_dormant(fruit)


def build(world: SimWorld, scenario: Any) -> SweetPepperPlant:
    """Build the row described by ``scenario`` into ``world`` and register its step hook.

    ``scenario`` may be a mapping or an object with ``fruits.count``, ``fruits.ripe_fraction``,
    ``layout`` (a :class:`Layout` or a mapping of its fields), ``disturbances`` (``peduncle_tilt_deg``
    and ``stem_diameter_mm`` ranges, drawn per fruit from ``world.rng``; the other knobs do not apply
    to a cut peduncle) and optionally ``model`` (a :class:`ModelParams` or mapping). Fruit i hangs on
    stem i mod ``stems``; ``round(count * ripe_fraction)`` of them, chosen by the seed, are ripe.
    """
    fruits = field_of(scenario, "fruits", {})
    count = int(field_of(fruits, "count", 6))
    ripe_count = int(round(count * float(field_of(fruits, "ripe_fraction", 0.67))))
    layout = Layout.from_mapping(field_of(scenario, "layout"))
    model = field_of(scenario, "model")
    params = model if isinstance(model, ModelParams) else ModelParams(**(model or {}))
    plant = SweetPepperPlant(world, layout, params)
    ripe = np.zeros(count, dtype=bool)
    ripe[world.rng.permutation(count)[:ripe_count]] = True
    ranges = disturbance_ranges(field_of(scenario, "disturbances"), DISTURBANCE_DEFAULTS)
    stems = _stem_positions(layout)
    drafts: list[_Draft] = []
    for i in range(count):
        drafts.append(_draw_fruit(world, layout, i % layout.stems, stems, ranges, drafts))
    _build_static(world, plant, stems, drafts)
    for i, draft in enumerate(drafts):
        _add_fruit(world, plant, len(world.fruits), draft, bool(ripe[i]))
    return plant
