"""A table-top strawberry row: fruits hanging on peduncles over a gutter edge, leaves, and a crate.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 2 (Table I detachment, Table II damage, Fig. 2 the
stem bend angle phi at the calyx point a) and section 3.2 (the approach of the manipulator can
displace the target). ALGORITHMS.md section 1 and issue 3 give the scenario fields.

Model of one fruit (SI units; the scenario gives millimetres and grams):

* the fruit is a sphere (diameter 25-35 mm, 15-25 g), red when ripe and white-green when not;
* the peduncle (pedicel) of length ``pedicel_length_m`` is a light rod on a ball joint at the hanging
  point H (the end of the truss that comes over the gutter edge), its length on a prismatic joint, and
  a ball joint (a pybullet P2P constraint, the *calyx joint*) at point a on the fruit: the fruit hangs
  from H as a double pendulum, the plant's compliance. The rod is one reduced-coordinate multibody,
  so the solver adds no sag (a chain of bodies tied by point constraints stretched by 24 mm under
  14 N); its length is the stem's axial behaviour: a spring of ``stem_stiffness_n_m`` (E A / L) in
  tension, and free to shorten when the fruit is lifted, as a slender stem buckles and bows (a rigid
  rod could only shorten by swinging the fruit sideways, along the fingers, where eq. 1 sees it);
* ``peduncle_tilt_deg``: the calyx joint sits that far off the fruit's axis, so at rest the fruit's
  axis is tilted from the peduncle by that angle (the stem meets the fruit at an angle);
* detachment: the calyx joint's load ``|F|`` (``getConstraintState``) is read every physics step
  while the fruit is awake (below). The joint breaks (``removeConstraint``) when ``|F|`` reaches
  the threshold for the current bend angle phi, the angle between the peduncle's axis at a and the
  fruit's axis (paper Fig. 2)::

        F_th(phi) = 1 / sqrt((cos phi / F_A)^2 + (sin phi / F_B)^2)

  an elliptic mixed-mode envelope between pure tension (phi = 0) and pure bending-peel
  (phi = 90 deg). ``F_A = k_A d^2`` grows with the stem's cross-section: ``k_A`` = 2.96 N/mm^2
  makes the Table I technique A mean (13.94 N at d = 2.17 mm) and fits its three rows (2.69 mm:
  21.4 N vs 22.0; 1.95: 11.3 vs 10.0; 1.87: 10.4 vs 9.81). ``F_B`` = 3.17 N, the technique B mean,
  independent of the diameter as the paper finds. A fruit detached at a load above 20 N has its
  sepal torn off (Table I sample 1, 22 N): it is marked damaged (``cause: sepal``);
* damage by grip (Table II: no damage below 10 N, deformation at 10 N, visible damage at 12 N):
  Table II's force is the squeeze of two foam jaws, the force each jaw applies; the paper compares
  its gripper's F_eq (a per-finger mean) with it. So while awake the fruit's contact normal forces
  are summed per touching (body, link), the grip force is the mean of those totals (for two jaws the
  jaw force, for the three fingers within 3 % of F_eq), and the fruit is damaged (``cause: grip``)
  once it exceeds ``damage_force_n`` = 10 N (``cause: grip`` while a watched effector touches it,
  ``cause: impact`` otherwise: a fruit of 25 g dropped 0.2 m onto the crate's floor peaks at 11 N);
* ``approach_offset_mm`` / ``lateral_offset_mm``: the plant yields as the gripper arrives. When a
  watched effector's grasp centre first comes within ``offset_trigger_m`` of the fruit, the hanging
  point H moves (over ``offset_ramp_s``) by ``approach_offset`` along the effector's approach axis
  (+ pushes the fruit towards the fingertips) plus ``lateral_offset`` perpendicular to it, in a
  direction drawn per fruit; the fruit follows on its peduncle. Nothing else is scripted: what the
  gripper feels follows from the contacts;
* lost / deposited: a detached fruit that comes to rest inside the crate is ``deposited``; one that
  reaches the floor outside it (or falls below it) is ``lost``.

Cost: a fruit is *awake* while a watched effector is within ``wake_radius_m``, while the force that
holds it differs from its weight by more than ``WAKE_DEVIATION`` of it (a pull, a lift, a knock, a swing),
and after it is detached until it lands; it goes dormant once none of these has held for
``QUIET_STEPS`` steps with the fruit at rest. Only awake fruits get the detachment and damage checks
and the stem's spring; a dormant fruit carries just its weight, far below any threshold. It is held
where it rests by a fixed constraint (its stem's motor off, the stem hanging between two fixed ends)
and costs one load reading per step; once its hold carries it (the next step), it and its stem are
put to sleep (``SimWorld.put_to_sleep``: a body must be still for that). A disturbance of the hold
wakes the fruit in that step: the hold goes and the stem's spring takes the load. So does a body
that comes near: bullet then wakes the fruit's island, and the hold reads no load in that step
(``SimWorld``), so the body finds the fruit hanging free, not held rigid. Built, a stem is stretched
by the weight it carries, so its spring starts in balance. A fruit deposited or lost may sleep again.

Events (``world.emit``): ``detach`` (fruit, force_n, bend_deg), ``damage`` (fruit, force_n, cause),
``deposit`` (fruit), ``lost`` (fruit).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from harvest_bt.sim import props
from harvest_bt.sim.crops.common import (EffectorsNow, at_rest, disturbance_ranges, draw, field_of, grasp_centre,
                                         points_near)
from harvest_bt.sim.world import FruitTruth, SimWorld
from harvest_bt.typecheck import dataclass_from_mapping

RIPE_RGBA = (0.80, 0.05, 0.09, 1.0)
"""Ripe fruit: saturated red (hue about 357 deg)."""
UNRIPE_RGBA = (0.86, 0.94, 0.66, 1.0)
"""Unripe fruit: pale white-green (hue about 75 deg, low saturation)."""
STEM_RGBA = (0.22, 0.50, 0.14, 1.0)
LEAF_RGBA = (0.12, 0.42, 0.10, 1.0)

K_TENSION = 13.94 / 2.17 ** 2
"""k_A in N/mm^2: technique A's mean force over its mean stem diameter squared (Table I)."""
F_BEND = 3.17
"""F_B in N: technique B's mean force (Table I), independent of the stem diameter."""
SEPAL_TEAR_N = 20.0
"""Detaching at a load above this tears the sepal off (Table I sample 1)."""
DAMAGE_FORCE_N = 10.0
"""Table II: grip force above which the fruit is damaged."""
STEM_DAMPING_NS_M = 3.0
"""Sets how fast the stem's spring pulls back (speed = k x / c); its force stays capped at k x."""
WAKE_DEVIATION = 0.5
"""A dormant fruit wakes once the force that holds it (its hold; awake, its calyx joint) differs from its
weight (straight down) by this fraction of the weight: a pull or a lift of half its weight, a knock, a
swing of about 30 deg."""
QUIET_STEPS = 48
"""An awake fruit goes dormant after this many steps (0.2 s) undisturbed and at rest with no effector near."""


def tension_strength(stem_diameter_mm: float) -> float:
    """F_A: the pure-tension detachment force for a stem of this diameter (N)."""
    return K_TENSION * stem_diameter_mm ** 2


def detach_threshold(bend_rad: float, stem_diameter_mm: float) -> float:
    """F_th(phi): the calyx joint's breaking load at bend angle ``bend_rad`` (see the module docstring)."""
    f_a = tension_strength(stem_diameter_mm)
    return 1.0 / math.hypot(math.cos(bend_rad) / f_a, math.sin(bend_rad) / F_BEND)


@dataclass(frozen=True)
class Layout:
    """Crop-specific scenario fields of the strawberry row (metres unless named otherwise)."""

    origin: tuple[float, float, float] = (0.0, 0.55, 1.0)
    """Centre of the gutter's front top edge; the row runs along +x and the fruits hang on the -y side."""
    row_length_m: float = 1.0
    gutter_width_m: float = 0.20
    gutter_depth_m: float = 0.15
    hang_drop_m: tuple[float, float] = (0.19, 0.26)
    """Depth of a fruit's centre below the gutter edge, drawn per fruit (below the gutter's bottom)."""
    overhang_m: float = 0.04
    """How far in front of the gutter's face the trusses carry the fruits (-y)."""
    pedicel_length_m: float = 0.05
    fruit_diameter_mm: tuple[float, float] = (25.0, 35.0)
    fruit_mass_g: tuple[float, float] = (15.0, 25.0)
    x_jitter_m: float = 0.02
    leaves: int = 6
    crate_position: tuple[float, float] = (0.45, 0.15)
    """Centre of the crate's floor on the ground (x, y)."""
    crate_size_m: tuple[float, float, float] = (0.30, 0.20, 0.10)
    floor: bool = True
    """Add a ground plane at z = 0 (leave false if the scenario builds one)."""

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | Layout | None) -> Layout:
        return dataclass_from_mapping(cls, values, "strawberry layout")


DISTURBANCE_DEFAULTS: dict[str, tuple[float, float]] = {
    "approach_offset_mm": (0.0, 0.0),
    "lateral_offset_mm": (0.0, 0.0),
    "peduncle_tilt_deg": (0.0, 0.0),
    "stem_diameter_mm": (1.53, 2.69),
}
"""Uniform [lo, hi] ranges drawn per fruit when the scenario does not give them (Table I's diameters)."""


@dataclass(frozen=True)
class ModelParams:
    """Thresholds and timing of the plant model (defaults from the paper, see the module docstring)."""

    damage_force_n: float = DAMAGE_FORCE_N
    sepal_tear_n: float = SEPAL_TEAR_N
    wake_radius_m: float = 0.12
    offset_trigger_m: float = 0.045
    offset_ramp_s: float = 0.3
    pedicel_mass_kg: float = 0.002
    stem_shortening: float = 0.6
    """How far the stem can shorten by bowing, as a fraction of its length."""
    stem_stiffness_n_m: float = 1000.0
    """Axial stiffness of the peduncle, k = E A / L: E 16 MPa (green herbaceous stem), d 2 mm, L 50 mm."""
    damping: float = 0.6
    """Linear and angular damping of fruit and pedicel (air and plant)."""
    fruit_friction: float = 1.0


@dataclass
class Fruit:
    """Simulation handles and drawn properties of one fruit (ground truth; never for perception)."""

    truth: FruitTruth
    radius: float
    mass: float
    stem_diameter_mm: float
    stem: int
    """The peduncle's multibody; its fixed base is the hanging point H."""
    spring: int
    """The stem's prismatic joint (its stretch)."""
    calyx: int | None
    hang_point: np.ndarray
    offset_local: np.ndarray
    """(approach, lateral) offset in metres and the lateral direction angle, as drawn."""
    calyx_local: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """The calyx point a in the fruit's frame."""
    anchor_point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Where the hanging point H is now (moves while the plant yields)."""
    awake: bool = False
    quiet_steps: int = 0
    hold: int | None = None
    """While dormant: the fixed constraint that holds the fruit still (so that it may sleep)."""
    drowsy: bool = False
    """Dormant, and not yet put to sleep: its hold is first read carrying the fruit (``put_to_sleep``)."""
    offset_start: float | None = None
    offset_done: bool = False
    offset_delta: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class Watched:
    body: int
    link: int
    tcp_local: np.ndarray


class StrawberryPlant:
    """The built row: fruits, crate and the per-step model. Build it with :func:`build`."""

    def __init__(self, world: SimWorld, layout: Layout, params: ModelParams) -> None:
        self.world, self.layout, self.params = world, layout, params
        self.fruits: list[Fruit] = []
        self.watched: list[Watched] = []
        self.plant_body = -1
        self.crate: props.Crate | None = None
        self.floor_body = -1
        self._rest: list[tuple[float, float, float]] | None = None
        world.add_step_hook(self._on_step)

    # ---- wiring -------------------------------------------------------------------------------
    def watch(self, body: int, link: int = -1, tcp_local: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Let an effector wake fruits and trigger the plant's yield. Its link frame's +z must be the
        approach axis and +x the reference for the lateral offset's direction; ``tcp_local`` is its
        grasp centre in that frame."""
        self.watched.append(Watched(body, link, np.asarray(tcp_local, dtype=float)))

    def fruit(self, fruit_id: int) -> Fruit:
        return self.fruits[fruit_id]

    # ---- per step -----------------------------------------------------------------------------
    # The calls made every step pass pybullet positional arguments: it looks keyword arguments up by
    # name on every call (setJointMotorControl2 0.75 against 0.36 us, getJointState 1.23 against 1.11).
    def _effector_poses(self) -> list[tuple[tuple, tuple]]:
        """(position, rotation matrix as pybullet's row-major 9-tuple) of each watched link frame now."""
        poses = []
        cid = self.world.client
        for w in self.watched:
            if w.link < 0:
                pos, orn = p.getBasePositionAndOrientation(w.body, cid)
            else:
                st = p.getLinkState(w.body, w.link, physicsClientId=cid)
                pos, orn = st[4], st[5]
            poses.append((pos, p.getMatrixFromQuaternion(orn)))
        return poses

    def _effector_frames(self, poses: list | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """(grasp centre, rotation) of each watched effector as arrays, for the awake fruits' checks."""
        frames = []
        for w, (pos, matrix) in zip(self.watched, self._effector_poses() if poses is None else poses):
            rot = np.array(matrix).reshape(3, 3)
            frames.append((np.array(pos) + rot @ w.tcp_local, rot))
        return frames

    def _on_step(self, world: SimWorld) -> None:
        self._stretch_stems()
        poses = self._effector_poses()
        centres = [grasp_centre(pos, m, w.tcp_local) for w, (pos, m) in zip(self.watched, poses)]
        near = self._near_effector(centres)
        effectors = None                    # built only when a fruit is awake
        for fruit, is_near in zip(self.fruits, near):
            truth = fruit.truth
            if truth.lost or truth.deposited:
                continue
            if not fruit.awake:
                if not (is_near or self._disturbed(fruit)):
                    if fruit.drowsy:
                        self._put_to_sleep(fruit)
                    continue
                self._wake(fruit)
            if effectors is None:
                effectors = EffectorsNow(centres, lambda: self._effector_frames(poses), tcp_item=0)
            self._update(fruit, effectors)

    def _near_effector(self, centres: list[tuple[float, float, float]]) -> list[bool]:
        """Per fruit: is a watched grasp centre within the wake radius of its rest position? (plain floats)"""
        if self._rest is None or len(self._rest) != len(self.fruits):
            self._rest = [tuple(float(v) for v in f.truth.extra["rest_position"]) for f in self.fruits]
        return points_near(self._rest, centres, self.params.wake_radius_m)

    def _disturbed(self, fruit: Fruit) -> bool:
        """Does the force that holds the fruit differ from its hanging weight by more than
        ``WAKE_DEVIATION`` of its weight? (Dormant, the hold carries it; awake, the calyx joint.)"""
        weight = fruit.mass * 9.81
        if fruit.hold is None:
            fx, fy, fz = p.getConstraintState(fruit.calyx, self.world.client)[:3]
            rest = weight
        else:                               # the hold carries the stem too
            fx, fy, fz = p.getConstraintState(fruit.hold, self.world.client)[:3]
            rest = weight + self.params.pedicel_mass_kg * 9.81
        return fx * fx + fy * fy + (fz - rest) ** 2 > (WAKE_DEVIATION * weight) ** 2

    def _settled(self, fruit: Fruit) -> bool:
        """Undisturbed and at rest for ``QUIET_STEPS`` steps running."""
        lin, ang = p.getBaseVelocity(fruit.truth.body, self.world.client)
        fruit.quiet_steps = fruit.quiet_steps + 1 if at_rest(lin, ang) and not self._disturbed(fruit) else 0
        return fruit.quiet_steps >= QUIET_STEPS

    def _wake(self, fruit: Fruit) -> None:
        """Awake: the hold goes, the stem's spring acts again, and bullet simulates fruit and stem."""
        fruit.awake, fruit.quiet_steps, fruit.drowsy = True, 0, False
        p.removeConstraint(fruit.hold, physicsClientId=self.world.client)
        fruit.hold = None
        for body in (fruit.stem, fruit.truth.body):
            self.world.keep_awake(body)
        self._set_stem(fruit)

    def _go_dormant(self, fruit: Fruit) -> None:
        """Dormant: the fruit (slower than 5 mm/s) is stopped and held where it is, its stem's motor is
        off (the stem hangs between two fixed ends); both are put to sleep once the hold carries the fruit."""
        fruit.awake = False
        fruit.hold = self.world.hold_still(fruit.truth.body)
        self._release_stem(fruit)
        for part in (fruit.stem, fruit.truth.body):     # bullet's own rule, until the hook puts them to sleep
            self.world.allow_sleeping(part)
        fruit.drowsy = True

    def _put_to_sleep(self, fruit: Fruit) -> None:
        """Its hold carries it undisturbed: put the dormant fruit and its stem to sleep."""
        fruit.drowsy = False
        for part in (fruit.stem, fruit.truth.body):
            self.world.put_to_sleep(part)

    def _release_stem(self, fruit: Fruit) -> None:
        """The stem's motor off: it hangs between its ends (the fruit held) or free (the fruit picked)."""
        p.setJointMotorControl2(fruit.stem, fruit.spring, p.VELOCITY_CONTROL, targetVelocity=0.0, force=0.0,
                                physicsClientId=self.world.client)

    def _calyx_load(self, fruit: Fruit) -> float:
        state = p.getConstraintState(fruit.calyx, self.world.client)
        return float(math.sqrt(state[0] ** 2 + state[1] ** 2 + state[2] ** 2))

    def _update(self, fruit: Fruit, effectors: EffectorsNow) -> None:
        pos, orn = p.getBasePositionAndOrientation(fruit.truth.body, self.world.client)
        if fruit.calyx is not None:
            self._yield(fruit, pos, effectors)
            self._check_detach(fruit, orn)
        self._check_grip(fruit)
        if fruit.calyx is None:
            self._check_landing(fruit, np.array(pos))
        elif effectors.any_within(pos, self.params.wake_radius_m):
            fruit.quiet_steps = 0
        elif self._settled(fruit):
            self._go_dormant(fruit)

    def _stretch_stems(self) -> None:
        """The stem's axial behaviour on its prismatic joint (x < 0 stretched, x > 0 shortened), for the
        stems of awake, attached fruits (a dormant fruit is held, and its stem with it: ``_go_dormant``).

        Stretched, a spring: a motor back towards the rest length whose force is capped at k |x| (the
        solver treats it implicitly, so it stays stable on a 2 g rod at 240 Hz, where an explicit force
        -k x is not; under a steady load it settles where the load equals k |x|). Shortened, nothing:
        a lifted fruit's stem buckles and bows instead of pushing the fruit away (a rigid rod could
        only shorten by swinging it sideways, along the fingers). Set every step: the motor's force
        must follow the stretch (a command left standing would drive the stem to a joint limit).
        """
        for fruit in self.fruits:
            if fruit.awake and fruit.calyx is not None:
                self._set_stem(fruit)

    def _set_stem(self, fruit: Fruit) -> None:
        """The spring's command for the stretch now. The arguments after the force are pybullet's
        defaults (only the velocity gain, 1.0, acts in velocity control)."""
        cid, k = self.world.client, self.params.stem_stiffness_n_m
        stretch = -p.getJointState(fruit.stem, fruit.spring, cid)[0]
        if 0.0 > stretch:                   # max(-x, 0.0), which keeps -0.0 as it is
            stretch = 0.0
        p.setJointMotorControl2(fruit.stem, fruit.spring, p.VELOCITY_CONTROL, 0.0, stretch * k / STEM_DAMPING_NS_M,
                                k * stretch, 0.1, 1.0, -1.0, cid)

    def _yield(self, fruit: Fruit, centre: Sequence[float], effectors: EffectorsNow) -> None:
        """Move the hanging point H once an effector arrives (approach and lateral offsets)."""
        now = self.world.time
        if fruit.offset_start is None:
            for i in range(len(effectors.centres)):
                if effectors.within(i, centre, self.params.offset_trigger_m):
                    rot = effectors.frames[i][1]
                    approach, lateral, angle = fruit.offset_local
                    side = math.cos(angle) * rot[:, 0] + math.sin(angle) * rot[:, 1]
                    fruit.offset_start, fruit.offset_delta = now, approach * rot[:, 2] + lateral * side
                    break
            return
        if fruit.offset_done:
            return
        ramp = min(1.0, (now - fruit.offset_start) / self.params.offset_ramp_s)
        target = fruit.hang_point + ramp * fruit.offset_delta
        p.resetBasePositionAndOrientation(fruit.stem, target.tolist(), (0, 0, 0, 1), physicsClientId=self.world.client)
        fruit.anchor_point = target
        fruit.offset_done = ramp >= 1.0

    def bend_angle(self, fruit: Fruit, fruit_orn: tuple | None = None) -> float:
        """phi: angle between the peduncle's line (calyx point a to hanging point H) and the fruit's axis (rad).

        The line, not the segment at the calyx: a jointed stem folds under load, and the bend that
        peels the calyx is the fruit's turn against the stem as a whole (for one rod the two agree)."""
        cid = self.world.client
        if fruit_orn is None:
            fruit_orn = p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=cid)[1]
        pos = np.array(p.getBasePositionAndOrientation(fruit.truth.body, physicsClientId=cid)[0])
        rot = np.array(p.getMatrixFromQuaternion(fruit_orn)).reshape(3, 3)
        calyx = pos + rot @ fruit.calyx_local
        chord = fruit.anchor_point - calyx          # the stem's line from a to H (one rod: its axis)
        stem = chord / max(float(np.linalg.norm(chord)), 1e-9)
        axis = rot[:, 2]
        return float(math.acos(max(-1.0, min(1.0, float(stem @ axis)))))

    def _check_detach(self, fruit: Fruit, fruit_orn: tuple) -> None:
        load = self._calyx_load(fruit)
        if load < F_BEND:                       # below the lowest threshold: no need for the angle
            return
        bend = self.bend_angle(fruit, fruit_orn)
        if load < detach_threshold(bend, fruit.stem_diameter_mm):
            return
        p.removeConstraint(fruit.calyx, physicsClientId=self.world.client)
        fruit.calyx = None
        self._release_stem(fruit)
        fruit.truth.attached = False
        fruit.truth.extra.update(detach_force_n=load, detach_bend_deg=math.degrees(bend))
        self.world.emit("detach", fruit=fruit.truth.fruit_id, force_n=round(load, 4),
                        bend_deg=round(math.degrees(bend), 2))
        if load > self.params.sepal_tear_n:
            self._damage(fruit, load, "sepal")

    def grip_force(self, fruit: Fruit) -> float:
        """Mean over the touching (body, link)s of the total normal force each presses on the fruit with (N)."""
        per_contact: dict[tuple[int, int], float] = {}
        for cp in p.getContactPoints(bodyA=fruit.truth.body, physicsClientId=self.world.client):
            key = (cp[2], cp[4])
            per_contact[key] = per_contact.get(key, 0.0) + cp[9]
        return sum(per_contact.values()) / len(per_contact) if per_contact else 0.0

    def _check_grip(self, fruit: Fruit) -> None:
        if fruit.truth.damaged:
            return
        force = self.grip_force(fruit)
        if force > self.params.damage_force_n:
            self._damage(fruit, force, "grip" if self._touched_by_effector(fruit) else "impact")

    def _touched_by_effector(self, fruit: Fruit) -> bool:
        """Does a watched effector (the gripper) touch the fruit now? Else a force is a landing or a knock."""
        watched = {w.body for w in self.watched}
        return any(cp[2] in watched for cp in p.getContactPoints(bodyA=fruit.truth.body, physicsClientId=self.world.client))

    def _damage(self, fruit: Fruit, force: float, cause: str) -> None:
        if fruit.truth.damaged:
            return
        fruit.truth.damaged = True
        fruit.truth.extra["damage_cause"] = cause
        self.world.emit("damage", fruit=fruit.truth.fruit_id, force_n=round(force, 4), cause=cause)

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
        if fruit.truth.deposited or fruit.truth.lost:     # no model moves it any more
            for body in (fruit.truth.body, fruit.stem):
                self.world.allow_sleeping(body)


# ---- building -------------------------------------------------------------------------------------
def _box(world: SimWorld, half: tuple[float, float, float], rgba: tuple, position: tuple, orientation=(0, 0, 0, 1)) -> int:
    cid = world.client
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=cid)
    return p.createMultiBody(0, col, vis, position, orientation, physicsClientId=cid)


def _build_static(world: SimWorld, plant: StrawberryPlant) -> None:
    """Gutter with its legs and leaves (one static body each), the crate and the floor."""
    lay, cid = plant.layout, world.client
    ox, oy, oz = lay.origin
    plant.plant_body = _box(world, (lay.row_length_m / 2, lay.gutter_width_m / 2, lay.gutter_depth_m / 2),
                            (0.15, 0.15, 0.15, 1), (ox, oy + lay.gutter_width_m / 2, oz - lay.gutter_depth_m / 2))
    for k in range(lay.leaves):
        x = ox - lay.row_length_m / 2 + (k + 0.5) * lay.row_length_m / max(lay.leaves, 1)
        yaw = world.rng.uniform(-0.6, 0.6)
        orn = p.getQuaternionFromEuler([world.rng.uniform(0.3, 0.6), 0.0, yaw])
        _box(world, (0.035, 0.06, 0.001), LEAF_RGBA, (x, oy + 0.05, oz + 0.05), orn)
    plant.crate = props.add_crate(cid, (*lay.crate_position, 0.0), lay.crate_size_m, wall=0.005)
    if lay.floor:
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        plant.floor_body = p.createMultiBody(0, plane, -1, (0, 0, 0), physicsClientId=cid)


def _add_fruit(world: SimWorld, plant: StrawberryPlant, fruit_id: int, x: float, ripe: bool,
               ranges: dict[str, tuple[float, float]]) -> None:
    lay, prm, cid = plant.layout, plant.params, world.client
    radius = draw(world, lay.fruit_diameter_mm) / 2000.0
    mass = draw(world, lay.fruit_mass_g) / 1000.0
    drop = draw(world, lay.hang_drop_m)
    tilt = math.radians(draw(world, ranges["peduncle_tilt_deg"]))
    tilt_azimuth = float(world.rng.uniform(-math.pi, math.pi))
    approach = draw(world, ranges["approach_offset_mm"]) / 1000.0
    lateral = draw(world, ranges["lateral_offset_mm"]) / 1000.0
    lateral_angle = float(world.rng.uniform(-math.pi, math.pi))
    stem_d = draw(world, ranges["stem_diameter_mm"])
    ox, oy, oz = lay.origin
    centre = np.array([x, oy - lay.overhang_m, oz - drop])
    stretch = (mass + prm.pedicel_mass_kg) * 9.81 / prm.stem_stiffness_n_m    # the stem's, under its load
    hang = centre + np.array([0.0, 0.0, radius + lay.pedicel_length_m + stretch])
    # the fruit is turned so that its off-axis calyx point is straight above its centre (equilibrium)
    calyx_local = radius * np.array([math.sin(tilt) * math.cos(tilt_azimuth), math.sin(tilt) * math.sin(tilt_azimuth),
                                     math.cos(tilt)])
    axis = np.cross(calyx_local, [0.0, 0.0, 1.0])
    norm = np.linalg.norm(axis)
    orn = p.getQuaternionFromAxisAngle((axis / norm).tolist(), tilt) if norm > 1e-12 else (0, 0, 0, 1)
    rgba = RIPE_RGBA if ripe else UNRIPE_RGBA
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=rgba, physicsClientId=cid)
    body = p.createMultiBody(mass, col, vis, centre.tolist(), orn, physicsClientId=cid)
    stem, spring = _add_stem(world, hang, lay.pedicel_length_m, stem_d / 2000.0, prm)
    p.resetJointState(stem, spring, -stretch, physicsClientId=cid)
    calyx = p.createConstraint(stem, spring, body, -1, p.JOINT_POINT2POINT, [0, 0, 0],
                               [0, 0, -lay.pedicel_length_m / 2], calyx_local.tolist(), physicsClientId=cid)
    p.changeConstraint(calyx, maxForce=1e4, physicsClientId=cid)
    p.changeDynamics(body, -1, linearDamping=prm.damping, angularDamping=prm.damping, lateralFriction=prm.fruit_friction,
                     physicsClientId=cid)
    truth = FruitTruth(fruit_id=fruit_id, body=body, crop="strawberry", ripe=ripe, extra={
        "rest_position": centre, "diameter_mm": 2000.0 * radius, "mass_g": 1000.0 * mass,
        "stem_diameter_mm": stem_d, "peduncle_tilt_deg": math.degrees(tilt),
        "approach_offset_mm": 1000.0 * approach, "lateral_offset_mm": 1000.0 * lateral,
        "tension_strength_n": tension_strength(stem_d)})
    world.fruits.append(truth)
    fruit = Fruit(truth=truth, radius=radius, mass=mass, stem_diameter_mm=stem_d, stem=stem, spring=spring,
                  calyx=calyx, hang_point=hang, calyx_local=calyx_local, anchor_point=hang.copy(),
                  offset_local=np.array([approach, lateral, lateral_angle]))
    plant.fruits.append(fruit)
    plant._go_dormant(fruit)                # until an effector comes near


def _add_stem(world: SimWorld, hang: np.ndarray, length: float, radius: float, prm: ModelParams) -> tuple[int, int]:
    """The peduncle: a light rod hanging from ``hang`` on a ball joint, its length on a prismatic joint.

    One multibody in reduced coordinates, its base fixed at H: link 0 a massless pivot on a ball joint
    at H, link 1 the rod on a prismatic joint along the pivot's axis. The plant model drives that joint
    as the stem's axial behaviour (``StrawberryPlant._stretch_stems``): elastic in tension, free to
    shorten (a slender stem buckles and bows) when the fruit is lifted. Bodies tied by point
    constraints instead sag by centimetres under a few newtons, as the solver pleases. The rod has a
    collision shape for the planner's copy (which excludes it with its fruit on the final approach);
    in the physics a soft stem pushes nothing. Returns (stem, the prismatic joint's index).
    """
    cid = world.client
    middle = [0, 0, -length / 2]          # the rod hangs below its joint
    vis = p.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=length, rgbaColor=STEM_RGBA,
                              visualFramePosition=middle, physicsClientId=cid)
    col = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=length, collisionFramePosition=middle,
                                 physicsClientId=cid)
    mass = prm.pedicel_mass_kg
    stem = p.createMultiBody(
        0, -1, -1, hang.tolist(), linkMasses=[1e-4, mass], linkCollisionShapeIndices=[-1, col],
        linkVisualShapeIndices=[-1, vis], linkPositions=[[0, 0, 0]] * 2, linkOrientations=[[0, 0, 0, 1]] * 2,
        linkInertialFramePositions=[[0, 0, 0], middle], linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
        linkParentIndices=[0, 1], linkJointTypes=[p.JOINT_SPHERICAL, p.JOINT_PRISMATIC], linkJointAxis=[[0, 0, 1]] * 2,
        physicsClientId=cid)
    # a free ball joint: switch off the motor pybullet gives every joint
    p.setJointMotorControlMultiDof(stem, 0, p.POSITION_CONTROL, targetPosition=[0, 0, 0, 1], targetVelocity=[0, 0, 0],
                                   positionGain=0, velocityGain=0, force=[0, 0, 0], physicsClientId=cid)
    rod_inertia = [mass * (3 * radius ** 2 + length ** 2) / 12.0] * 2 + [mass * radius ** 2 / 2.0]
    p.changeDynamics(stem, 0, localInertiaDiagonal=[1e-9] * 3, physicsClientId=cid)
    p.changeDynamics(stem, 1, localInertiaDiagonal=rod_inertia, lateralFriction=0.5,
                     jointLowerLimit=-length, jointUpperLimit=prm.stem_shortening * length, physicsClientId=cid)
    for link in (0, 1):
        p.setCollisionFilterGroupMask(stem, link, 0, 0, physicsClientId=cid)
    p.changeDynamics(stem, -1, linearDamping=prm.damping, angularDamping=prm.damping, physicsClientId=cid)
    return stem, 1


def build(world: SimWorld, scenario: Any) -> StrawberryPlant:
    """Build the row described by ``scenario`` into ``world`` and register its step hook.

    ``scenario`` may be a mapping or an object with: ``fruits.count``, ``fruits.ripe_fraction``,
    ``layout`` (a :class:`Layout` or a mapping of its fields), ``disturbances`` (a mapping of the
    knobs in ``DISTURBANCE_DEFAULTS`` to ``[lo, hi]`` ranges, drawn per fruit from ``world.rng``) and
    optionally ``model`` (a :class:`ModelParams` or mapping). Fruits are spread evenly along the
    row; ``round(count * ripe_fraction)`` of them, chosen by the seed, are ripe.
    """
    fruits = field_of(scenario, "fruits", {})
    count = int(field_of(fruits, "count", 6))
    ripe_count = int(round(count * float(field_of(fruits, "ripe_fraction", 0.5))))
    layout = Layout.from_mapping(field_of(scenario, "layout"))
    model = field_of(scenario, "model")
    params = model if isinstance(model, ModelParams) else ModelParams(**(model or {}))
    plant = StrawberryPlant(world, layout, params)
    _build_static(world, plant)
    ripe = np.zeros(count, dtype=bool)
    ripe[world.rng.permutation(count)[:ripe_count]] = True
    ranges = disturbance_ranges(field_of(scenario, "disturbances"), DISTURBANCE_DEFAULTS)
    ox = layout.origin[0]
    spacing = layout.row_length_m / max(count, 1)
    for i in range(count):
        x = ox - layout.row_length_m / 2 + (i + 0.5) * spacing + float(world.rng.uniform(-1, 1)) * layout.x_jitter_m
        _add_fruit(world, plant, len(world.fruits), x, bool(ripe[i]), ranges)
    return plant
