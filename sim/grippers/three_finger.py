"""pybullet model of the strawberry paper's three-finger, single-actuator gripper.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 3.1 and Figs. 4-5: three identical fingers on one
lead-screw translational joint driven by one stepper motor; concave finger surfaces covered with
latex-coated polyurethane foam; a 6 x 4 PPS array on each finger around the virtual axis l.

Model (one multibody, its own body id):

* base = palm, a disc whose face is the plane z = 0 of the gripper frame; +z is the approach axis
  (the fingers point along +z);
* three finger links at 0, 135 and 225 deg around z (finger 1 at 0 deg, on +x), so that eq. 4's
  weights a1 = 1, a2 = a3 = cos 45 deg describe them; each is a prismatic joint along its inward
  radial direction (joint position 0 = open, + closes);
* each finger's pad is concave: 4 plates (one per PPS column) tangent to an arc of radius
  ``pad_radius`` around the finger's length axis, spanning ``pad_arc_deg``; the pad spans
  ``rows * row_pitch`` along z starting ``pad_z0`` from the palm; axis l (between rows 3 and 4) is at
  ``tcp_z`` = the grasp centre;
* foam: the pads get pybullet's soft contact (``foam_stiffness`` k as contactStiffness,
  ``foam_damping`` as contactDamping); bullet applies k per contact point, so a contact with n points
  is n times stiffer, and the concave pad wraps the fruit with more plates as it is squeezed (a
  progressive stiffening, like real foam);
* the lead screw is read as linear: the finger closes ``stroke_m * steps / steps_to_closure`` from
  open (the real slider-crank four-bar is near-linear over the short grasping stroke). The screw is
  not back-drivable, so each finger joint is a stiff position servo (force limit
  ``finger_force_limit_n``) tracking the stepper.

The stepper (``SimStepper``) is advanced every physics step by a world step hook; commands are
relative steps from the motor's present position and never block.

Mounting: a fixed constraint either to ``(body, link)`` with an offset (the arm's tool flange) or to
the world (``set_world_pose`` moves it, for tests and scripted motions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from harvest_bt.sim.grippers.weld import weld
from harvest_bt.sim.world import SimWorld

FINGER_ANGLES_DEG: tuple[float, float, float] = (0.0, 135.0, 225.0)
"""Finger k = 1, 2, 3 around the approach axis, from the gripper frame's +x."""


@dataclass(frozen=True)
class ThreeFingerParams:
    """Geometry, drive and foam of the gripper (SI units). Defaults are the calibrated values
    (see ``harvest_bt.sim.calibrate_strawberry_gripper``)."""

    steps_to_closure: int = 9000
    """Motor steps from fully open to fully closed."""
    max_step_rate: float = 1000.0
    """The driver's speed limit for relative (force-control) moves, steps/s."""
    max_step_accel: float = 125.0
    """The driver's acceleration for relative (force-control) moves, steps/s^2: quasi-static fingers."""
    travel_step_rate: float = 4000.0
    """The driver's speed limit for absolute moves (``move_to``, ``open_fully``), steps/s: the pads
    travel in free space at 12 mm/s (the fuzzy loop's 1000 steps/s took 2-3 s per pre-close)."""
    travel_accel: float = 16000.0
    """The driver's acceleration for absolute moves, steps/s^2."""
    stroke_m: float = 0.028
    """Radial travel of each pad from open to closed."""
    open_radius_m: float = 0.034
    """Distance of a pad's innermost line from the approach axis when fully open."""
    pad_radius_m: float = 0.018
    """Radius of the concave arc the 4 column plates are tangent to."""
    pad_arc_deg: float = 90.0
    """Arc the 4 columns span around the finger."""
    plate_thickness_m: float = 0.004
    rows: int = 6
    columns: int = 4
    row_pitch_m: float = 0.005
    """PPS row pitch along the finger."""
    pad_z0_m: float = 0.010
    """Distance of the palm end of the pad (row 6) from the palm face."""
    foam_stiffness: float = 1500.0
    """pybullet contactStiffness of the pads (N/m per contact point)."""
    foam_damping: float = 60.0
    """pybullet contactDamping of the pads (N s/m)."""
    pad_friction: float = 1.0
    """Latex-coated foam on strawberry skin."""
    finger_mass_kg: float = 0.02
    palm_mass_kg: float = 0.3
    palm_radius_m: float = 0.045
    finger_force_limit_n: float = 60.0
    """Largest force the lead screw transmits to one finger."""
    servo_gain: float = 0.5
    """positionGain of the finger joint servos tracking the screw."""

    @property
    def pad_length_m(self) -> float:
        return self.rows * self.row_pitch_m

    @property
    def tcp_z(self) -> float:
        """Height of axis l (between rows 3 and 4) above the palm: the grasp centre."""
        return self.pad_z0_m + self.pad_length_m / 2.0

    @property
    def column_angles_rad(self) -> np.ndarray:
        """Angle of each column plate on the arc about the finger's length axis, ascending."""
        span = math.radians(self.pad_arc_deg)
        return (np.arange(self.columns) + 0.5) * span / self.columns - span / 2.0


class SimStepper:
    """A stepper motor on a lead screw: integer steps, travel [0, steps_to_closure], trapezoidal motion.

    ``move_steps(n)`` sets the target to the present position plus ``n`` (a pending move is
    replaced, as a stepper driver's "move relative" does) under the control profile; ``move_to`` is
    an absolute move under the travel profile (faster, for free-space pre-closing and opening).
    ``advance(dt)`` runs the driver's
    trapezoidal profile: accelerate at ``max_step_accel`` up to ``max_step_rate`` towards the target,
    and decelerate when the stopping distance ``v^2 / (2 a)`` reaches the distance to go. A new target
    closer than the stopping distance is overshot and then reached from the other side: the motor's
    momentum, which with the 25 Hz loop gives the paper's Fig. 10 overshoot. Travel ends stop it dead.
    """

    def __init__(self, steps_to_closure: int, max_step_rate: float, max_step_accel: float,
                 travel_accel: float | None = None, travel_step_rate: float | None = None) -> None:
        if steps_to_closure <= 0 or max_step_rate <= 0 or max_step_accel <= 0:
            raise ValueError("steps_to_closure, max_step_rate and max_step_accel must be positive")
        self.steps_to_closure = int(steps_to_closure)
        self.control_rate, self.control_accel = float(max_step_rate), float(max_step_accel)
        self.travel_rate = float(travel_step_rate or max_step_rate)
        self.travel_accel = float(travel_accel or max_step_accel)
        self.max_step_rate, self.max_step_accel = self.control_rate, self.control_accel
        self._position = 0.0
        self._velocity = 0.0
        self._target = 0

    @property
    def position(self) -> int:
        return int(round(self._position))

    @property
    def velocity(self) -> float:
        """Steps per second, + closing."""
        return self._velocity

    @property
    def target(self) -> int:
        return self._target

    @property
    def moving(self) -> bool:
        """Not yet at rest on the target (the rounded position reaches it while still braking)."""
        return self._velocity != 0.0 or self.position != self._target

    def _clamp(self, steps: float) -> int:
        return int(min(self.steps_to_closure, max(0, round(steps))))

    def move_steps(self, steps: int) -> None:
        """Relative move under the control profile."""
        self.max_step_rate, self.max_step_accel = self.control_rate, self.control_accel
        self._target = self._clamp(self.position + int(steps))

    def move_to(self, steps: int) -> None:
        """Absolute move under the travel profile (pre-positioning, opening)."""
        self.max_step_rate, self.max_step_accel = self.travel_rate, self.travel_accel
        self._target = self._clamp(steps)

    def stop(self) -> None:
        """Stop at once (a stepper can hold its position)."""
        self._position = float(self.position)
        self._velocity = 0.0
        self._target = self.position

    def advance(self, dt: float) -> None:
        if self._velocity == 0.0 and self._position == self._target:
            return                          # at rest on the target: the profile below would keep it there
        gap = self._target - self._position
        v, dv = self._velocity, self.max_step_accel * dt
        if abs(gap) < 0.5 and abs(v) <= dv:
            self._position, self._velocity = float(self._target), 0.0
            return
        stopping = v * v / (2.0 * self.max_step_accel)
        if v * gap < 0 or stopping >= abs(gap):
            v -= math.copysign(min(dv, abs(v)), v) if v != 0 else 0.0
        else:
            v = math.copysign(min(abs(v) + dv, self.max_step_rate), gap)
        self._position += v * dt
        if not 0.0 <= self._position <= self.steps_to_closure:
            self._position, v = min(self.steps_to_closure, max(0.0, self._position)), 0.0
        self._velocity = v

    @property
    def fraction_closed(self) -> float:
        return self._position / self.steps_to_closure


class ThreeFingerGripperModel:
    """The gripper multibody, its stepper and the step hook that drives the fingers.

    Args:
        world: the episode; the model registers one step hook.
        params: geometry, drive and foam.
        mount: ``(body, link)`` to weld the palm to, or None to fix it in the world at ``pose``.
        offset: ``(position, quaternion)`` of the gripper frame in the mount link's frame, or the world
            pose when ``mount`` is None.
    """

    def __init__(self, world: SimWorld, params: ThreeFingerParams | None = None,
                 mount: tuple[int, int] | None = None,
                 offset: tuple[tuple[float, float, float], tuple[float, float, float, float]] = ((0, 0, 0), (0, 0, 0, 1))) -> None:
        self.world = world
        self.params = params or ThreeFingerParams()
        self.stepper = SimStepper(self.params.steps_to_closure, self.params.max_step_rate, self.params.max_step_accel,
                                  self.params.travel_accel, self.params.travel_step_rate)
        self.body = self._build(offset)
        self.finger_links = (0, 1, 2)
        self._mount = self._weld(mount, offset)
        self._last_q: float | None = None
        world.add_step_hook(self._on_step)
        self._drive()

    # ---- construction -------------------------------------------------------------------------
    def _pad_shapes(self) -> tuple[int, int]:
        """Compound collision shape (one plate per column) and its visual, in the finger link frame."""
        prm = self.params
        half_w = prm.pad_radius_m * math.tan(math.radians(prm.pad_arc_deg) / prm.columns / 2.0)
        half = [prm.plate_thickness_m / 2.0, half_w, prm.pad_length_m / 2.0]
        positions, orientations = [], []
        for alpha in prm.column_angles_rad:
            # link +x points inwards: the arc centre is at (R, 0, 0) and each plate's inner face is tangent
            # to the arc at angle alpha from the pad's centre line (alpha > 0 towards link +y)
            r = prm.pad_radius_m + prm.plate_thickness_m / 2.0
            positions.append([prm.pad_radius_m - r * math.cos(alpha), r * math.sin(alpha), 0.0])
            orientations.append(p.getQuaternionFromEuler([0.0, 0.0, -float(alpha)]))
        n = prm.columns
        col = p.createCollisionShapeArray([p.GEOM_BOX] * n, halfExtents=[half] * n, collisionFramePositions=positions,
                                          collisionFrameOrientations=orientations, physicsClientId=self.world.client)
        vis = p.createVisualShapeArray([p.GEOM_BOX] * n, halfExtents=[half] * n, visualFramePositions=positions,
                                       visualFrameOrientations=orientations, physicsClientId=self.world.client)
        return col, vis

    def _build(self, pose: tuple) -> int:
        prm, cid = self.params, self.world.client
        palm_h = 0.02
        palm_col = p.createCollisionShape(p.GEOM_CYLINDER, radius=prm.palm_radius_m, height=palm_h,
                                          collisionFramePosition=[0, 0, -palm_h / 2], physicsClientId=cid)
        palm_vis = p.createVisualShape(p.GEOM_CYLINDER, radius=prm.palm_radius_m, length=palm_h,
                                       visualFramePosition=[0, 0, -palm_h / 2], rgbaColor=[0.3, 0.3, 0.35, 1],
                                       physicsClientId=cid)
        pad_col, pad_vis = self._pad_shapes()
        z = prm.tcp_z
        link_pos, link_orn = [], []
        for ang in FINGER_ANGLES_DEG:
            a = math.radians(ang)
            link_pos.append([prm.open_radius_m * math.cos(a), prm.open_radius_m * math.sin(a), z])
            link_orn.append(p.getQuaternionFromEuler([0.0, 0.0, a + math.pi]))   # link +x points inwards
        n = len(FINGER_ANGLES_DEG)
        body = p.createMultiBody(
            baseMass=prm.palm_mass_kg, baseCollisionShapeIndex=palm_col, baseVisualShapeIndex=palm_vis,
            basePosition=pose[0], baseOrientation=pose[1],
            linkMasses=[prm.finger_mass_kg] * n, linkCollisionShapeIndices=[pad_col] * n,
            linkVisualShapeIndices=[pad_vis] * n, linkPositions=link_pos, linkOrientations=link_orn,
            linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n, linkJointTypes=[p.JOINT_PRISMATIC] * n,
            linkJointAxis=[[1, 0, 0]] * n, physicsClientId=cid)
        for link in range(n):
            p.changeDynamics(body, link, contactStiffness=prm.foam_stiffness, contactDamping=prm.foam_damping,
                             lateralFriction=prm.pad_friction, jointLowerLimit=0.0, jointUpperLimit=prm.stroke_m,
                             physicsClientId=cid)
            p.changeVisualShape(body, link, rgbaColor=[0.95, 0.9, 0.7, 1], physicsClientId=cid)
        for a in range(-1, n):
            for b in range(a + 1, n):
                p.setCollisionFilterPair(body, body, a, b, 0, physicsClientId=cid)
        return body

    def _weld(self, mount: tuple[int, int] | None, offset: tuple) -> int:
        c = weld(self.world.client, self.body, mount, offset)
        if mount is not None:  # the fingers never collide with the link they are welded to
            for own in range(-1, len(FINGER_ANGLES_DEG)):
                p.setCollisionFilterPair(mount[0], self.body, mount[1], own, 0, physicsClientId=self.world.client)
        return c

    # ---- motion -------------------------------------------------------------------------------
    def set_world_pose(self, position: tuple[float, float, float], orientation: tuple[float, float, float, float]) -> None:
        """Move a world-fixed gripper's weld target (the palm follows under the constraint)."""
        p.changeConstraint(self._mount, jointChildPivot=position, jointChildFrameOrientation=orientation,
                           maxForce=2000.0, physicsClientId=self.world.client)

    def finger_opening_m(self) -> float:
        """Commanded radial closure of every pad (m) from the stepper position."""
        return self.params.stroke_m * self.stepper.fraction_closed

    def _drive(self) -> None:
        q = self.finger_opening_m()
        if q == self._last_q:
            return
        self._last_q = q
        n = len(self.finger_links)
        p.setJointMotorControlArray(self.body, list(self.finger_links), p.POSITION_CONTROL, targetPositions=[q] * n,
                                    forces=[self.params.finger_force_limit_n] * n,
                                    positionGains=[self.params.servo_gain] * n, physicsClientId=self.world.client)

    def _on_step(self, world: SimWorld) -> None:
        self.stepper.advance(world.dt)
        self._drive()

    # ---- state for sensors, tests and the tool frame ------------------------------------------
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation matrix (3x3) of the gripper frame (palm face, z = approach)."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def tcp(self) -> np.ndarray:
        """World position of the grasp centre (on the approach axis, at axis l's height)."""
        pos, rot = self.pose()
        return pos + rot[:, 2] * self.params.tcp_z

    def finger_joint_positions(self) -> list[float]:
        return [s[0] for s in p.getJointStates(self.body, list(self.finger_links), physicsClientId=self.world.client)]

    def contact_points(self, finger: int) -> list[tuple]:
        """pybullet contact points of finger ``finger`` (0, 1, 2) with any other body."""
        return [cp for cp in p.getContactPoints(bodyA=self.body, linkIndexA=self.finger_links[finger],
                                                physicsClientId=self.world.client) if cp[2] != self.body]

    def finger_contact_points(self) -> list[list[tuple]]:
        """``contact_points(k)`` of every finger from one query: the gripper's points, split by link in
        the order pybullet lists them (the order its per-link query keeps)."""
        per_link: dict[int, list[tuple]] = {link: [] for link in self.finger_links}
        for cp in p.getContactPoints(bodyA=self.body, physicsClientId=self.world.client):
            points = per_link.get(cp[3])
            if points is not None and cp[2] != self.body:
                points.append(cp)
        return [per_link[link] for link in self.finger_links]

    def link_frame(self, finger: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of finger ``finger``'s link frame (+x inwards, +z along the finger)."""
        st = p.getLinkState(self.body, self.finger_links[finger], physicsClientId=self.world.client)
        return np.array(st[4]), np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)
