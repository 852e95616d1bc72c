"""pybullet model of the sweet-pepper paper's swing cutter on a stepper lead-screw slide.

Paper: seeds/002_39f0fad5e9b63951.txt, section III.A and Figs. 2-4: the shearing module sits on a
stepper-motor lead-screw slide table, is switched on and off by a relay and moves forward and back by
the stepper; it cuts the peduncle the parallel gripper holds. The paper gives no dimensions; the ones
below are sized to the jaws of ``harvest_bt.sim.grippers.parallel_jaw`` (gripper frame: +z approach,
+x closing axis, +y across the jaws).

Geometry: the knife is a flat blade in the plane y = ``blade_plane_y_m``, beside the jaws (they span
y = +-8 mm), so it cuts a clamped peduncle ``blade_plane_y_m`` from the grip, on the gripper's +y side.
It pivots about an axis parallel to y at ``(pivot_x_m, z)``, where z is the slide's position: from
``extended_pivot_z_m - travel_m`` (retracted) to ``extended_pivot_z_m`` (extended; by default the
grasp centre, the middle thin-film sensor). The blade's edge runs from ``hub_radius_m`` to
``blade_reach_m`` from the pivot, at angle phi in the x-z plane (phi = 0 along +x, + towards +z).

A stroke (one relay pulse): phi goes from ``swing_from_deg`` to ``swing_to_deg`` and back,
``phi(t) = phi0 + (phi1 - phi0) (1 - cos(2 pi t / stroke_s)) / 2``. What it cuts is the region it
sweeps: every physics step the sector of the blade plane between the last and the present blade
angle, radii [hub, reach] (``BladeSweep``), is handed to the listeners (the crop's ``cut``), which
decide which peduncle fibres it crosses. With the defaults the blade reaches a peduncle clamped
between the pads (x = 0) within about +-20 mm of the pivot's depth: the three sensors' span when
extended; retracted, it reaches nothing the jaws can hold.

The slide is a lead screw (``steps_per_mm`` full steps per millimetre: 200 steps per turn on a 4 mm
lead) driven by a ``SimStepper`` (trapezoidal, not back-drivable). The carriage and blade are kinematic
links (reset to the stepper's and the stroke's positions when they change, and held there by
position servos; no collision shapes: the blade cuts soft
tissue and is not a pushing surface); the housing is a solid box beside the gripper.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p

from harvest_bt.sim.grippers.parallel_jaw import mounted_pose
from harvest_bt.sim.grippers.three_finger import SimStepper
from harvest_bt.sim.grippers.weld import Pose, weld
from harvest_bt.sim.world import SimWorld



@dataclass(frozen=True)
class SwingCutterParams:
    """Slide, blade and stroke of the cutter (SI units, gripper frame)."""

    travel_m: float = 0.035
    steps_per_mm: float = 50.0
    max_step_rate: float = 1500.0
    """steps/s: 30 mm/s, the stroke in about 1.2 s."""
    step_accel: float = 6000.0
    blade_plane_y_m: float = 0.013
    pivot_x_m: float = -0.022
    extended_pivot_z_m: float = 0.079
    """Pivot depth when extended; the driver sets it to the gripper's grasp centre."""
    blade_reach_m: float = 0.034
    hub_radius_m: float = 0.006
    swing_from_deg: float = -70.0
    swing_to_deg: float = 70.0
    stroke_s: float = 0.5
    """One relay pulse: the blade swings out and back."""
    housing_x_m: tuple[float, float] = (-0.04, -0.004)
    housing_y_m: tuple[float, float] = (0.016, 0.03)
    housing_z_m: tuple[float, float] = (0.0, 0.045)
    housing_mass_kg: float = 0.25

    def __post_init__(self) -> None:
        if self.travel_m <= 0 or self.steps_per_mm <= 0 or self.stroke_s <= 0:
            raise ValueError("travel_m, steps_per_mm and stroke_s must be positive")
        if not 0 <= self.hub_radius_m < self.blade_reach_m:
            raise ValueError("need 0 <= hub_radius_m < blade_reach_m")

    @property
    def travel_steps(self) -> int:
        return int(round(self.travel_m * 1000.0 * self.steps_per_mm))


@dataclass(frozen=True)
class BladeSweep:
    """The sector of the blade plane the blade swept during one physics step (world frame).

    ``ex``, ``ez`` span the blade plane, ``ey`` is its normal (the pivot axis); angles are measured
    from ``ex`` towards ``ez``. ``final`` marks the last step of a stroke.
    """

    pivot: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    ez: np.ndarray
    phi_a: float
    phi_b: float
    hub: float
    reach: float
    final: bool = False

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Per point (lying in the blade plane): inside the swept sector."""
        v = np.atleast_2d(points) - self.pivot
        a, c = v @ self.ex, v @ self.ez
        r = np.hypot(a, c)
        phi = np.arctan2(c, a)
        lo, hi = min(self.phi_a, self.phi_b), max(self.phi_a, self.phi_b)
        return (r >= self.hub) & (r <= self.reach) & (phi >= lo) & (phi <= hi)

    def crossings(self, origins: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where lines ``origins + t direction`` meet the blade plane: (t per line, points); t is
        inf for lines parallel to the plane."""
        dn = float(np.dot(direction, self.ey))
        if abs(dn) < 1e-9:
            return np.full(len(origins), np.inf), np.asarray(origins, dtype=float)
        t = ((self.pivot - origins) @ self.ey) / dn
        return t, origins + t[:, None] * direction

    def edge_points(self, count: int = 8) -> np.ndarray:
        """Points along the blade's edge at its present angle ``phi_b``."""
        u = math.cos(self.phi_b) * self.ex + math.sin(self.phi_b) * self.ez
        return self.pivot + np.linspace(self.hub, self.reach, count)[:, None] * u

    def side(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of points from the blade plane (+ on the ``ey`` side)."""
        return (np.atleast_2d(points) - self.pivot) @ self.ey


SweepListener = Callable[[BladeSweep], None]


class SwingCutterModel:
    """The cutter multibody, its slide stepper, relay and stroke, and the step hook that runs them.

    Args:
        world: the episode; the model registers one step hook.
        params: slide, blade and stroke.
        mount: ``(body, link)`` to weld the housing to (the flange), or None to fix it at ``offset``.
        offset: the gripper frame in the mount link's frame (or its world pose when ``mount`` is None).
    """

    CARRIAGE, BLADE = 0, 1

    def __init__(self, world: SimWorld, params: SwingCutterParams | None = None,
                 mount: tuple[int, int] | None = None, offset: Pose = ((0, 0, 0), (0, 0, 0, 1))) -> None:
        self.world = world
        self.params = params or SwingCutterParams()
        prm = self.params
        self.stepper = SimStepper(prm.travel_steps, prm.max_step_rate, prm.step_accel, prm.step_accel)
        self.relay = False
        self.strokes = 0
        self.phi = math.radians(prm.swing_from_deg)
        self.listeners: list[SweepListener] = []
        self._stroke_start = 0.0
        self._stroke_slide: int | None = None
        self._shown: tuple[int, float] | None = None
        self._seen: tuple[float, float] | None = None
        self.body = self._build(mounted_pose(world, mount, offset))
        self._mount = weld(self.world.client, self.body, mount, offset)
        world.add_step_hook(self._on_step)

    # ---- construction -------------------------------------------------------------------------
    def _build(self, pose: Pose) -> int:
        prm, cid = self.params, self.world.client
        lo = np.array([prm.housing_x_m[0], prm.housing_y_m[0], prm.housing_z_m[0]])
        hi = np.array([prm.housing_x_m[1], prm.housing_y_m[1], prm.housing_z_m[1]])
        half, centre = ((hi - lo) / 2).tolist(), ((hi + lo) / 2).tolist()
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, collisionFramePosition=centre, physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, visualFramePosition=centre,
                                  rgbaColor=[0.3, 0.32, 0.36, 1], physicsClientId=cid)
        carriage = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.008, 0.002, 0.008], visualFramePosition=[0, 0.003, 0],
                                       rgbaColor=[0.5, 0.5, 0.55, 1], physicsClientId=cid)
        length = prm.blade_reach_m - prm.hub_radius_m
        blade = p.createVisualShape(p.GEOM_BOX, halfExtents=[length / 2, 0.0008, 0.003],
                                    visualFramePosition=[prm.hub_radius_m + length / 2, 0, 0],
                                    rgbaColor=[0.85, 0.87, 0.9, 1], physicsClientId=cid)
        retracted = [prm.pivot_x_m, prm.blade_plane_y_m, prm.extended_pivot_z_m - prm.travel_m]
        body = p.createMultiBody(
            baseMass=prm.housing_mass_kg, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
            basePosition=pose[0], baseOrientation=pose[1],
            linkMasses=[0.02, 0.01], linkCollisionShapeIndices=[-1, -1], linkVisualShapeIndices=[carriage, blade],
            linkPositions=[retracted, [0, 0, 0]], linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 1], linkJointTypes=[p.JOINT_PRISMATIC, p.JOINT_REVOLUTE],
            linkJointAxis=[[0, 0, 1], [0, -1, 0]], physicsClientId=cid)
        for link in (self.CARRIAGE, self.BLADE):
            p.setCollisionFilterGroupMask(body, link, 0, 0, physicsClientId=cid)
        self._show(body)
        return body


    def set_world_pose(self, position: tuple[float, float, float], orientation: tuple[float, float, float, float]) -> None:
        p.changeConstraint(self._mount, jointChildPivot=list(position), jointChildFrameOrientation=list(orientation),
                           maxForce=2000.0, physicsClientId=self.world.client)

    # ---- commands -----------------------------------------------------------------------------
    def extend(self) -> None:
        self.stepper.move_to(self.params.travel_steps)

    def retract(self) -> None:
        self.relay = False
        self.phi = math.radians(self.params.swing_from_deg)
        self.stepper.move_to(0)

    def cut(self) -> None:
        """Relay on for one stroke, from the blade's rest angle."""
        self.relay = True
        self.phi = math.radians(self.params.swing_from_deg)
        self._stroke_start = self.world.time
        self._stroke_slide = None

    def stop(self) -> None:
        self.relay = False
        self.stepper.stop()

    # ---- state --------------------------------------------------------------------------------
    def slide_m(self) -> float:
        return self.stepper._position / (self.params.steps_per_mm * 1000.0)

    def pivot_z(self) -> float:
        prm = self.params
        return prm.extended_pivot_z_m - prm.travel_m + self.slide_m()

    @property
    def slide_moving(self) -> bool:
        return self.stepper.position != self.stepper.target or self.stepper.velocity != 0.0

    @property
    def last_stroke_slide(self) -> int | None:
        """The slide position (steps) the last finished stroke was made at."""
        return self._stroke_slide

    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def sweep(self, phi_a: float, phi_b: float, final: bool = False) -> BladeSweep:
        """The world-frame sector between blade angles ``phi_a`` and ``phi_b`` at the present slide position."""
        prm = self.params
        origin, rot = self.frame()
        pivot = origin + rot @ np.array([prm.pivot_x_m, prm.blade_plane_y_m, self.pivot_z()])
        return BladeSweep(pivot, rot[:, 0].copy(), rot[:, 1].copy(), rot[:, 2].copy(), phi_a, phi_b,
                          prm.hub_radius_m, prm.blade_reach_m, final)

    # ---- per step -----------------------------------------------------------------------------
    def _on_step(self, world: SimWorld) -> None:
        self.stepper.advance(world.dt)
        if self.relay:
            self._swing(world.time)
        self._show(self.body)

    def _swing(self, now: float) -> None:
        prm = self.params
        phi0, phi1 = math.radians(prm.swing_from_deg), math.radians(prm.swing_to_deg)
        tau = min(1.0, (now - self._stroke_start) / prm.stroke_s)
        phi = phi0 + (phi1 - phi0) * (1.0 - math.cos(2.0 * math.pi * tau)) / 2.0
        final = tau >= 1.0
        sweep = self.sweep(self.phi, phi, final)
        self.phi = phi
        for listener in self.listeners:
            listener(sweep)
        if final:
            self.relay = False
            self.strokes += 1
            self._stroke_slide = self.stepper.position

    def _show(self, body: int) -> None:
        """Put the kinematic carriage and blade links where the slide and stroke are (only on change)."""
        seen = (self.stepper._position, self.phi)        # unchanged, so is the step count: a cheaper test
        if seen == self._seen:
            return
        self._seen = seen
        shown = (self.stepper.position, self.phi)
        if shown == self._shown:
            return
        self._shown = shown
        cid = self.world.client
        targets = [self.slide_m(), self.phi]
        for link, q in zip((self.CARRIAGE, self.BLADE), targets):
            p.resetJointState(body, link, q, physicsClientId=cid)
        p.setJointMotorControlArray(body, [self.CARRIAGE, self.BLADE], p.POSITION_CONTROL, targetPositions=targets,
                                    forces=[50.0, 5.0], physicsClientId=cid)
