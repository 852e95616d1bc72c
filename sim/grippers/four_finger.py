"""pybullet model of the apple paper's gripper: four fin-ray fingers, each on its own servo and rack.

Paper: seeds/001_ff24a6952862c4c6.txt, section 3.3 and Fig. 3: four flexible fin-ray fingers printed in
TPU with a moulded ELASTOSIL RTV3428 silicone skin; each finger is pushed against the fruit by an
independent HS-class servo through a rack-and-gear set, the fin-ray deforms to the fruit, and the
grasping force is set by the servo's rotation angle. Section 3.4: six 14 x 14 mm tactile arrays
along each finger's longitudinal centre line under the skin. Section 3.6: contact pressure below
0.31 MPa.

Model (one multibody, its own body id):

* base = palm, a disc whose face is the plane z = 0 of the gripper frame; +z is the approach axis;
* four fingers at 45, 135, 225 and 315 deg about z from +x (an X, so that with the tool's x up, as
  approach poses give it, no finger lands on the stem above the fruit). Each finger is two links on
  prismatic joints along its inward radial direction: the **rack** (joint 2k, 0 = open, + closes),
  driven by the servo, and the **pad** (joint 2k + 1, on the rack), the finger's contact face;
* servo and rack: the servo's shaft turns towards its target at ``servo_speed_deg_s`` at most
  (``SimServos``); the rack travels ``pinion_radius_m`` x angle, so 0-180 deg is a 31.4 mm stroke.
  The rack joint is a stiff position servo limited to ``servo_stall_force_n`` (stall torque over
  the pinion radius): the gear set is not back-drivable;
* fin-ray compliance: the pad rides on the rack through a linear spring-damper, force
  ``-finray_stiffness * q - finray_damping * dq`` (q <= 0 is the pad pushed back), applied as joint
  force every physics step. Once the pad touches the fruit, each further degree of servo rotation
  adds ``finray_stiffness * pinion_radius_m * pi / 180`` newtons (0.35 N/deg): force follows the
  servo angle, as in the paper;
* the skin: the pad face is a ``pad_width_m`` x ``pad_length_m`` box (the six arrays and their 1 mm
  gaps span its length) with the silicone's friction. Its contact pressure is not taken from the
  solver (bullet has one contact point for a sphere on a box) but from ``SkinContact`` below.

``SkinContact``: the silicone skin over the fin-ray as an elastic (Winkler) foundation, Johnson,
*Contact Mechanics* (1985) section 5.9. A sphere of radius R pressed ``delta`` into a foundation of
modulus ``K`` (Pa/m) gives the local pressure

    p(s, u) = K * (delta - s^2 / (2 R_s) - u^2 / (2 R))      (where positive, |u| <= w / 2)

with s along the finger and u across it. The fin-ray wraps the fruit along its length, which
flattens the gap along s: ``R_s = R / (1 - wrap)``. Integrating over the patch (truncated at the
face's width w) gives the force; inverted, it gives ``delta`` for a finger force F, the peak
pressure ``p0 = K delta`` and the patch the taxels see. Without truncation ``F = pi K sqrt(R R_s)
delta^2`` so ``p0 = sqrt(F K / (pi sqrt(R R_s)))``. Calibration: K = E / h with E = 1.05 MPa for the
Shore 28 A silicone (Gent's relation) and h = 2 mm of skin: K = 5.25e8 Pa/m; wrap 0.5, w = 20 mm.
The bruise limit 0.31 MPa is then reached at 29.3 N on a 72 mm apple and 34.6 N on an 85 mm one; the
paper's grasp levels 0.027 / 0.147 / 0.213 / 0.271 MPa are 0.23 / 6.95 / 14.6 / 23.6 N per finger on
a 76 mm apple (see ``tests/sim/test_apple_taxels.py``). The servos' 180 deg reach 28-35 N past
contact, so the bruise limit is within the gripper's reach on most apples, as on the real one.

Mounting: a fixed constraint to ``(body, link)`` (the arm's flange) or to the world
(``set_world_pose`` moves it, for tests and scripted motions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pybullet as p

from harvest_bt.sim.grippers.weld import weld
from harvest_bt.sim.world import SimWorld

FINGER_ANGLES_DEG: tuple[float, float, float, float] = (45.0, 135.0, 225.0, 315.0)
"""Finger k = 0..3 about the approach axis, from the gripper frame's +x."""

SKIN_RGBA = (0.92, 0.90, 0.82, 1.0)
"""Translucent-white silicone skin (low saturation: no camera preset confuses it with fruit)."""
TPU_RGBA = (0.25, 0.25, 0.28, 1.0)


@dataclass(frozen=True)
class SkinContact:
    """The silicone skin on a fin-ray finger against a sphere (elastic foundation; module docstring)."""

    foundation_pa_per_m: float = 5.25e8
    """K = E / h: the skin's modulus over its thickness."""
    wrap: float = 0.5
    """How far the fin-ray conforms along its length: R_s = R / (1 - wrap)."""
    width_m: float = 0.020
    """Width of the finger's face across; the patch is truncated there."""

    def along_radius(self, radius: float) -> float:
        """R_s, the fruit's effective radius along the finger."""
        return radius / (1.0 - self.wrap)

    def _edge_depth(self, radius: float) -> float:
        """The indentation at which the patch first reaches the face's edges."""
        return self.width_m ** 2 / (8.0 * radius)

    def force_for(self, delta: float, radius: float) -> float:
        """The finger force that indents the skin by ``delta`` (m) on a sphere of ``radius`` (m)."""
        if delta <= 0.0:
            return 0.0
        lam = delta / self._edge_depth(radius)
        return self._scale(radius) * float(_phi(lam))

    def _scale(self, radius: float) -> float:
        return 16.0 / 3.0 * self.foundation_pa_per_m * math.sqrt(radius * self.along_radius(radius)) \
            * self._edge_depth(radius) ** 2

    def indentation(self, force: float, radius: float) -> float:
        """delta (m): the skin's indentation under a finger force (N) on a sphere of ``radius`` (m)."""
        if force <= 0.0:
            return 0.0
        return self._edge_depth(radius) * _phi_inverse(force / self._scale(radius))

    def peak_pressure_pa(self, force: float, radius: float) -> float:
        """p0 = K delta, the largest contact pressure on the fruit (Pa)."""
        return self.foundation_pa_per_m * self.indentation(force, radius)

    def pressure_pa(self, s: np.ndarray, u: np.ndarray, delta: float, radius: float) -> np.ndarray:
        """p(s, u) (Pa) at offsets s (along the finger) and u (across) from the patch centre."""
        gap = s ** 2 / (2.0 * self.along_radius(radius)) + u ** 2 / (2.0 * radius)
        inside = np.abs(u) <= self.width_m / 2.0
        return np.where(inside, self.foundation_pa_per_m * np.maximum(0.0, delta - gap), 0.0)


def _cos4_integral(t: np.ndarray) -> np.ndarray:
    """G(t) = integral of cos^4 from 0 to t."""
    return 3.0 * t / 8.0 + np.sin(2.0 * t) / 4.0 + np.sin(4.0 * t) / 32.0


def _phi(lam: np.ndarray) -> np.ndarray:
    """Dimensionless force of the truncated foundation patch: lam^2 G(asin(min(1, 1/sqrt(lam))))."""
    lam = np.asarray(lam, dtype=float)
    t = np.arcsin(np.minimum(1.0, 1.0 / np.sqrt(lam)))
    return lam ** 2 * _cos4_integral(t)


_LAM = np.logspace(-6.0, 6.0, 2401)
_LOG_PHI = np.log(_phi(_LAM))


def _phi_inverse(value: float) -> float:
    """lam with _phi(lam) = value (monotone; log-log interpolation, then two Newton steps)."""
    lam = float(np.exp(np.interp(math.log(value), _LOG_PHI, np.log(_LAM))))
    for _ in range(2):
        h = lam * 1e-6
        slope = (float(_phi(lam + h)) - float(_phi(lam - h))) / (2.0 * h)
        lam = max(lam - (float(_phi(lam)) - value) / slope, lam * 0.5)
    return lam


@dataclass(frozen=True)
class FourFingerParams:
    """Geometry, drive and compliance of the gripper (SI units; degrees for servo angles)."""

    pinion_radius_m: float = 0.010
    """Pitch radius of the gear on each servo: rack travel per radian."""
    servo_range_deg: tuple[float, float] = (0.0, 180.0)
    servo_speed_deg_s: float = 300.0
    """HS-class servo, about 0.2 s per 60 deg (assumed: the paper names no speed)."""
    servo_stall_force_n: float = 40.0
    """Largest rack force a servo drives (stall torque about 0.4 N m over the pinion radius)."""
    rack_gain: float = 0.3
    """positionGain of the rack joints tracking the servo shafts."""
    open_radius_m: float = 0.052
    """Distance of each pad face from the approach axis, servo at 0 deg and fin-ray relaxed."""
    finray_stiffness_n_m: float = 2000.0
    """Fin-ray finger compliance at its contact face (TPU fin-ray, about 2 N/mm)."""
    finray_damping_n_s_m: float = 4.0
    finray_travel_m: float = 0.030
    """How far the pad can be pushed back into the fin-ray."""
    pad_length_m: float = 0.089
    """Six 14 mm arrays with 1 mm gaps."""
    pad_width_m: float = 0.020
    pad_thickness_m: float = 0.006
    pad_z0_m: float = 0.010
    """Distance of the pad's palm end from the palm face."""
    pad_mass_kg: float = 0.03
    rack_mass_kg: float = 0.02
    palm_mass_kg: float = 0.4
    palm_radius_m: float = 0.065
    skin_friction: float = 1.6
    """pybullet lateralFriction of the silicone. Bullet multiplies the two bodies' coefficients: with
    the apple skin's 0.5, silicone-apple friction mu_0 = 0.8 (the paper gives only ratios)."""
    skin: SkinContact = SkinContact()

    @property
    def tcp_z(self) -> float:
        """Height of the pads' middle above the palm: the grasp centre."""
        return self.pad_z0_m + self.pad_length_m / 2.0

    @property
    def stroke_m(self) -> float:
        return self.pinion_radius_m * math.radians(self.servo_range_deg[1] - self.servo_range_deg[0])

    @property
    def newtons_per_degree(self) -> float:
        """Finger force added per degree of servo rotation past contact."""
        return self.finray_stiffness_n_m * self.pinion_radius_m * math.pi / 180.0


class SimServos:
    """Four position servos: each shaft's setpoint moves towards its target at the servo's top speed.

    The shafts are kept as plain floats (a per-step model of four values: numpy's per-call overhead
    costs more than the arithmetic); ``setpoint`` and ``target`` return them as arrays.
    """

    def __init__(self, servo_range_deg: tuple[float, float], speed_deg_s: float) -> None:
        if speed_deg_s <= 0 or servo_range_deg[1] <= servo_range_deg[0]:
            raise ValueError("the servo speed must be positive and the range increasing")
        self.lo, self.hi = float(servo_range_deg[0]), float(servo_range_deg[1])
        self.speed = float(speed_deg_s)
        self._setpoint = [self.lo] * 4
        self._target = [self.lo] * 4
        self.version = 0
        """Counts the changes of the setpoints (a reader can skip work while it stands)."""

    @property
    def setpoint(self) -> np.ndarray:
        return np.array(self._setpoint)

    @property
    def target(self) -> np.ndarray:
        return np.array(self._target)

    @property
    def setpoints(self) -> list[float]:
        """The setpoints as a list of floats (a copy)."""
        return list(self._setpoint)

    def command(self, angles: list[float | None]) -> None:
        if len(angles) != 4:
            raise ValueError(f"four servo angles are needed, got {len(angles)}")
        for k, angle in enumerate(angles):
            if angle is not None:
                if not math.isfinite(angle):
                    raise ValueError(f"servo {k}: angle {angle} is not finite")
                self._target[k] = min(self.hi, max(self.lo, float(angle)))

    def hold(self, angles: np.ndarray) -> None:
        self._setpoint = np.clip(np.asarray(angles, dtype=float), self.lo, self.hi).tolist()
        self._target = list(self._setpoint)
        self.version += 1

    def advance(self, dt: float) -> None:
        """Move each setpoint towards its target by at most ``speed * dt`` (``setpoint + clip(target -
        setpoint, -step, step)``, elementwise: the same doubles)."""
        if self._setpoint == self._target:
            return
        step = self.speed * dt
        self._setpoint = [s + min(step, max(-step, t - s)) for s, t in zip(self._setpoint, self._target)]
        self.version += 1


class FourFingerGripperModel:
    """The gripper multibody, its servos and the step hook that drives racks and fin-ray springs.

    Args:
        world: the episode; the model registers one step hook.
        params: geometry, drive and compliance.
        mount: ``(body, link)`` to weld the palm to, or None to fix it in the world at ``offset``.
        offset: ``(position, quaternion)`` of the gripper frame in the mount link's frame, or the world
            pose when ``mount`` is None.
    """

    def __init__(self, world: SimWorld, params: FourFingerParams | None = None,
                 mount: tuple[int, int] | None = None,
                 offset: tuple[tuple[float, float, float], tuple[float, float, float, float]] = ((0, 0, 0), (0, 0, 0, 1))) -> None:
        self.world = world
        self.params = params or FourFingerParams()
        self.servos = SimServos(self.params.servo_range_deg, self.params.servo_speed_deg_s)
        self.rack_joints = (0, 2, 4, 6)
        self.pad_links = (1, 3, 5, 7)
        self.body = self._build(self._initial_pose(mount, offset))
        self._mount = weld(self.world.client, self.body, mount, offset)
        self._rack_list, self._pad_list = list(self.rack_joints), list(self.pad_links)
        self._last_racks: list[float] | None = None
        self._racks_version = -1
        p.setJointMotorControlArray(self.body, list(self.pad_links), p.VELOCITY_CONTROL, forces=[0.0] * 4,
                                    physicsClientId=world.client)
        world.add_step_hook(self._on_step)
        self._drive()

    # ---- construction -------------------------------------------------------------------------
    def _pad_shape(self) -> tuple[int, int]:
        """Pad box whose inner face is the plane x = 0 of the pad link (link +x points inwards)."""
        prm, cid = self.params, self.world.client
        half = [prm.pad_thickness_m / 2.0, prm.pad_width_m / 2.0, prm.pad_length_m / 2.0]
        frame = [-prm.pad_thickness_m / 2.0, 0.0, 0.0]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, collisionFramePosition=frame, physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, visualFramePosition=frame, rgbaColor=SKIN_RGBA,
                                  physicsClientId=cid)
        return col, vis

    def _finray_visual(self) -> int:
        """The TPU fin-ray behind the pad, on the rack link (visual only)."""
        prm = self.params
        half = [0.008, prm.pad_width_m / 2.0 * 0.9, prm.pad_length_m / 2.0]
        return p.createVisualShape(p.GEOM_BOX, halfExtents=half, visualFramePosition=[-prm.pad_thickness_m - 0.008, 0, 0],
                                   rgbaColor=TPU_RGBA, physicsClientId=self.world.client)

    def _initial_pose(self, mount: tuple[int, int] | None, offset: tuple) -> tuple:
        """Where the palm starts: on the mount link at ``offset`` (so the weld has nothing to pull), or
        at ``offset`` in the world."""
        if mount is None:
            return offset
        body, link = mount
        cid = self.world.client
        if link < 0:
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        else:
            st = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)
            pos, orn = st[4], st[5]
        return p.multiplyTransforms(pos, orn, offset[0], offset[1])

    def _build(self, pose: tuple) -> int:
        prm, cid = self.params, self.world.client
        palm_h = 0.02
        palm_col = p.createCollisionShape(p.GEOM_CYLINDER, radius=prm.palm_radius_m, height=palm_h,
                                          collisionFramePosition=[0, 0, -palm_h / 2], physicsClientId=cid)
        palm_vis = p.createVisualShape(p.GEOM_CYLINDER, radius=prm.palm_radius_m, length=palm_h,
                                       visualFramePosition=[0, 0, -palm_h / 2], rgbaColor=[0.3, 0.3, 0.35, 1],
                                       physicsClientId=cid)
        pad_col, pad_vis = self._pad_shape()
        finray_vis = self._finray_visual()
        masses, cols, viss, positions, orns, parents, axes = [], [], [], [], [], [], []
        for ang in FINGER_ANGLES_DEG:
            a = math.radians(ang)
            masses += [prm.rack_mass_kg, prm.pad_mass_kg]
            cols += [-1, pad_col]
            viss += [finray_vis, pad_vis]
            positions += [[prm.open_radius_m * math.cos(a), prm.open_radius_m * math.sin(a), prm.tcp_z], [0, 0, 0]]
            orns += [p.getQuaternionFromEuler([0.0, 0.0, a + math.pi]), [0, 0, 0, 1]]   # link +x inwards
            parents += [0, len(masses) - 1]
            axes += [[1, 0, 0], [1, 0, 0]]
        n = len(masses)
        body = p.createMultiBody(
            baseMass=prm.palm_mass_kg, baseCollisionShapeIndex=palm_col, baseVisualShapeIndex=palm_vis,
            basePosition=pose[0], baseOrientation=pose[1], linkMasses=masses, linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=viss, linkPositions=positions, linkOrientations=orns,
            linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=parents, linkJointTypes=[p.JOINT_PRISMATIC] * n, linkJointAxis=axes,
            physicsClientId=cid)
        for rack, pad in zip(self.rack_joints, self.pad_links):
            p.changeDynamics(body, rack, jointLowerLimit=0.0, jointUpperLimit=prm.stroke_m, physicsClientId=cid)
            p.changeDynamics(body, pad, lateralFriction=prm.skin_friction, jointLowerLimit=-prm.finray_travel_m,
                             jointUpperLimit=0.0, physicsClientId=cid)
        for a in range(-1, n):
            for b in range(a + 1, n):
                p.setCollisionFilterPair(body, body, a, b, 0, physicsClientId=cid)
        return body


    # ---- motion -------------------------------------------------------------------------------
    def set_world_pose(self, position, orientation) -> None:
        """Move a world-fixed gripper's weld target (the palm follows under the constraint)."""
        p.changeConstraint(self._mount, jointChildPivot=list(position), jointChildFrameOrientation=list(orientation),
                           maxForce=2000.0, physicsClientId=self.world.client)

    def _drive(self) -> None:
        """Rack targets from the servo shafts (sent when they change) and the fin-ray springs' forces
        (every step: they follow the pads)."""
        servos, cid = self.servos, self.world.client
        if servos.version != self._racks_version:
            self._racks_version = servos.version
            pinion = self.params.pinion_radius_m
            racks = [math.radians(a) * pinion for a in servos.setpoints]   # as np.radians(setpoint) * pinion
            if racks != self._last_racks:
                self._last_racks = racks
                p.setJointMotorControlArray(self.body, self._rack_list, p.POSITION_CONTROL, targetPositions=racks,
                                            forces=[self.params.servo_stall_force_n] * 4,
                                            positionGains=[self.params.rack_gain] * 4, physicsClientId=cid)
        states = p.getJointStates(self.body, self._pad_list, cid)      # positional: faster than keywords
        k, c = self.params.finray_stiffness_n_m, self.params.finray_damping_n_s_m
        forces = [-k * s[0] - c * s[1] for s in states]
        # all positional (keywords are looked up by name); in torque mode pybullet uses only the forces
        p.setJointMotorControlArray(self.body, self._pad_list, p.TORQUE_CONTROL, forces, forces, forces, forces, forces,
                                    cid)

    def _on_step(self, world: SimWorld) -> None:
        self.servos.advance(world.dt)
        self._drive()

    # ---- state for sensors, drivers, tests ------------------------------------------------------
    def servo_angles_deg(self) -> np.ndarray:
        """Each servo shaft's angle, read from its rack's position (deg)."""
        states = p.getJointStates(self.body, list(self.rack_joints), physicsClientId=self.world.client)
        return np.degrees(np.array([s[0] for s in states]) / self.params.pinion_radius_m)

    def finray_deflections_m(self) -> np.ndarray:
        """How far each pad is pushed back into its fin-ray (m, >= 0)."""
        states = p.getJointStates(self.body, list(self.pad_links), physicsClientId=self.world.client)
        return np.maximum(0.0, -np.array([s[0] for s in states]))

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation matrix of the gripper frame (palm face, z = approach)."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def tcp(self) -> np.ndarray:
        pos, rot = self.pose()
        return pos + rot[:, 2] * self.params.tcp_z

    def contact_points(self, finger: int) -> list[tuple]:
        """pybullet contact points of finger ``finger``'s pad with any other body."""
        return [cp for cp in p.getContactPoints(bodyA=self.body, linkIndexA=self.pad_links[finger],
                                                physicsClientId=self.world.client) if cp[2] != self.body]

    def all_contact_points(self) -> list[list[tuple]]:
        """``contact_points`` of every finger from one contact query of the body, split by pad link in
        pybullet's order (positional arguments: bodyA, bodyB, linkIndexA, linkIndexB)."""
        body = self.body
        pads: dict[int, list[tuple]] = {link: [] for link in self.pad_links}
        for cp in p.getContactPoints(body, -1, -2, -2, self.world.client):
            if cp[2] != body and cp[3] in pads:
                pads[cp[3]].append(cp)
        return list(pads.values())

    def pad_frame(self, finger: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of a pad's link frame: origin on the face's centre, +x inwards,
        +z along the finger towards its tip, -y counter-clockwise about the approach axis."""
        st = p.getLinkState(self.body, self.pad_links[finger], physicsClientId=self.world.client)
        return np.array(st[4]), np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)

    def angle_for_width(self, diameter_m: float) -> float:
        """The servo angle at which the relaxed pads touch a centred sphere of this diameter (deg)."""
        travel = self.params.open_radius_m - diameter_m / 2.0
        lo, hi = self.params.servo_range_deg
        return float(min(hi, max(lo, math.degrees(travel / self.params.pinion_radius_m))))

    @cached_property
    def finger_links(self) -> tuple[tuple[float, int], ...]:
        """(angle about the approach axis in deg, pad link) of each finger, for ``plant.watch``."""
        return tuple(zip(FINGER_ANGLES_DEG, self.pad_links))
