"""pybullet model of the sweet-pepper paper's servo-electric two-finger parallel gripper.

Paper: seeds/002_39f0fad5e9b63951.txt, section III.A and Fig. 2: a servo-electric two-finger parallel
clamping module grasps the peduncle (grasping force F_e about 17.3 N); three resistive thin-film
sensors sit at the end of the gripper (``harvest_bt.sim.tactile.jaw_sensors``); the swing cutter rides
on a slide beside the jaws (``harvest_bt.sim.grippers.swing_cutter``).

Geometry (one multibody; gripper frame: origin on the flange face, +z the approach axis, +x the
closing axis from jaw A to jaw B, +y across the jaws, along a clamped peduncle):

* base = palm, a box from z = 0 to ``palm_depth_m``;
* jaw A (link 0) on the -x side and jaw B (link 1) on the +x side, each a prismatic joint along its
  inward direction (link +x points inwards, joint position 0 = fully open, + closes); a jaw is a box
  ``jaw_length_m`` long from the palm, and its inner face carries a rubber pad ``pad_length_m`` long
  at the tip end, ``pad_thickness_m`` proud of the jaw: only the pads meet a thin peduncle or each
  other. The width is the gap between the pads: ``max_width_m - qA - qB``;
* the grasp centre (TCP) is on the pad centre line at the middle thin-film sensor, ``tcp_z`` from
  the flange; the sensors lie along z on jaw A's pad (``sensor_centres_z``).

The servo (``JawServo``, run by a world step hook): a position servo with a force limit, as a
servo-electric gripper's driver runs it. A setpoint ramps from the present position to the target
at the jaw speed (``closing_speed_mps`` is the rate of change of the width); each jaw is driven by
an explicit force (pybullet TORQUE_CONTROL)::

    f = clamp(kp (setpoint - q) - kd qdot, -F, F) + kc (q_other - q) + cc (qdot_other - qdot)

where F is the commanded force. The clamp is the force limit: a jaw blocked short of its setpoint
pushes with exactly F, so a held peduncle is squeezed with F (17.3 N; pybullet's implicit velocity
motor was measured to stall at 6-10 N instead, its constraint row not converging against contacts
in 50 solver iterations). The last two terms are the rack and pinion that couples the jaws: they
keep them symmetric and share the motor's force, so an off-centre peduncle is pushed onto the centre
line while the squeeze (the mean of the two jaw forces) stays F. A target width of 0 is the servo's
grip mode: the target goes ``stall_overtravel_m`` past touching, so the jaws press the object, or
each other, with F. The setpoint never leads the jaws by more than F / kp + ``windup_margin_m`` (just past
saturation: anti-windup), and a governor fades the drive between 1.5 and 3 times the jaw speed (the
motor's speed limit), so when a held peduncle slips out the jaws close on at about the servo's speed
instead of snapping shut (at 0.6 m/s they went through each other's 2 mm pads in one step). Gains are explicit forces on 0.15 kg jaws at 240 Hz (omega dt = 0.8; the damping of the
antisymmetric mode, kd + 2 cc, stays well inside the explicit limit 2 m / dt: kd 30 with cc 15 was
measured to go unstable on a floating palm).

Parked: an open, idle gripper (target fully open, setpoint there, both jaws within ``PARK_ERROR_M`` of
it, slower than ``PARK_SPEED_MPS``, touching nothing) hands its jaws to pybullet position motors at the
servo's force and its step hook does nothing, until the next command. Open and idle, the law only holds
the jaws against the arm's accelerations, which the motors do as well (a test swings a parked gripper);
the servo law, not the motors, squeezes a peduncle (see above). A gripper spends most of a mission open,
and the law was a third of the pepper world's per-step Python work.

Mounting: a fixed constraint either to ``(body, link)`` with an offset (the arm's tool flange) or to
the world (``set_world_pose`` moves it, for tests and scripted motions).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from harvest_bt.sim.grippers.weld import Pose, weld
from harvest_bt.sim.world import SimWorld

PARK_ERROR_M = 0.0005
"""An open, idle gripper is parked once both jaws are this close to fully open..."""
PARK_SPEED_MPS = 0.005
"""... and slower than this."""

@dataclass(frozen=True)
class ParallelJawParams:
    """Geometry, servo and pads of the gripper (SI units)."""

    max_width_m: float = 0.032
    """Stroke: the widest gap between the pads (a 26-32 mm servo gripper; a 6-10 mm peduncle leaves
    +-11 mm of aiming error)."""
    closing_speed_mps: float = 0.045
    """Rate of change of the width: the full stroke in 0.7 s."""
    min_force_n: float = 5.0
    max_force_n: float = 50.0
    palm_half_m: tuple[float, float] = (0.03, 0.02)
    """Half extents of the palm across x and y."""
    palm_depth_m: float = 0.03
    jaw_length_m: float = 0.065
    jaw_thickness_m: float = 0.008
    jaw_width_m: float = 0.016
    """Jaw extent along y (along a clamped peduncle)."""
    pad_length_m: float = 0.032
    pad_thickness_m: float = 0.002
    sensor_pitch_m: float = 0.010
    sensor_length_m: float = 0.008
    """Active length of one thin-film sensor along the jaw."""
    sensor_tip_gap_m: float = 0.002
    """From the jaw tip to the near edge of sensor 0."""
    pad_friction: float = 1.0
    """Rubber pads on the waxy peduncle."""
    pad_stiffness: float = 30000.0
    """pybullet contactStiffness of the rubber pads (N/m per contact point; 0 keeps bullet's rigid contact).
    A pull along the jaws at the paper's 17.3 N slips the peduncle at 16-31 N measured (2 mu F = 31 N at
    mu 0.9; bullet's friction on the few contact points often gives about half)."""
    pad_damping: float = 100.0
    jaw_mass_kg: float = 0.15
    palm_mass_kg: float = 0.35
    kp: float = 6000.0
    kd: float = 20.0
    kc: float = 1500.0
    cc: float = 5.0
    stall_overtravel_m: float = 0.005
    windup_margin_m: float = 0.001

    def __post_init__(self) -> None:
        if self.max_width_m <= 0 or self.closing_speed_mps <= 0 or not 0 < self.min_force_n <= self.max_force_n:
            raise ValueError("max_width_m and closing_speed_mps must be positive and 0 < min_force_n <= max_force_n")
        if 3 * self.sensor_pitch_m + self.sensor_tip_gap_m > self.pad_length_m + 1e-9:
            raise ValueError("the three sensors must fit on the pad")

    @property
    def tip_z(self) -> float:
        return self.palm_depth_m + self.jaw_length_m

    @property
    def sensor_centres_z(self) -> np.ndarray:
        """z of the sensors' centres in the gripper frame, index 0 nearest the tip."""
        first = self.tip_z - self.sensor_tip_gap_m - self.sensor_length_m / 2.0
        return first - self.sensor_pitch_m * np.arange(3)

    @property
    def tcp_z(self) -> float:
        """The grasp centre: the middle sensor's centre on the approach axis."""
        return float(self.sensor_centres_z[1])

    @property
    def pad_z_range(self) -> tuple[float, float]:
        return self.tip_z - self.pad_length_m, self.tip_z


def mounted_pose(world: SimWorld, mount: tuple[int, int] | None, offset: Pose) -> Pose:
    """World pose of a tool frame at ``offset`` from ``mount`` now (``offset`` itself when not mounted).

    The body is created there, so its weld starts satisfied: created at the world origin and yanked onto
    the flange, the gripper knocked the UR5 off its path into its pedestal.
    """
    if mount is None:
        return offset
    body, link = mount
    if link < 0:
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
    else:
        st = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=world.client)
        pos, orn = st[4], st[5]
    return p.multiplyTransforms(pos, orn, offset[0], offset[1])


class JawServo:
    """The servo's setpoint ramp and force law for the two jaws (see the module docstring)."""

    def __init__(self, params: ParallelJawParams) -> None:
        self.params = params
        self.target_width = params.max_width_m
        self.force_limit = params.min_force_n
        self._setpoint = 0.0
        self._target_q = 0.0
        self._forces = (0.0, 0.0)
        # the law's constants, each the expression ``step`` and ``_drive`` evaluated every step (the same doubles)
        self._half_speed = params.closing_speed_mps / 2.0
        self._v_lim = 1.5 * params.closing_speed_mps / 2.0

    @property
    def forces(self) -> np.ndarray:
        """The jaw forces of the last step (+ closes), jaws A and B."""
        return np.array(self._forces)

    def command(self, width_m: float, force_n: float, current_q: float) -> None:
        prm = self.params
        self.target_width = min(prm.max_width_m, max(0.0, float(width_m)))
        self.force_limit = min(prm.max_force_n, max(prm.min_force_n, float(force_n)))
        self._target_q = (prm.max_width_m - self.target_width) / 2.0
        if self.target_width <= 0.0:
            self._target_q += prm.stall_overtravel_m
        self._setpoint = current_q

    def hold(self, current_q: float) -> None:
        """Stop: the target becomes where the jaws are."""
        self._target_q = self._setpoint = current_q
        self.target_width = self.params.max_width_m - 2.0 * current_q

    @property
    def settled_setpoint(self) -> bool:
        return abs(self._setpoint - self._target_q) < 1e-12

    def step(self, q: Sequence[float], qd: Sequence[float], dt: float) -> tuple[float, float]:
        """Jaw forces (+ closes) for joint positions ``q`` and speeds ``qd`` of jaws A and B.

        Plain floats (two jaws, every physics step: numpy's per-call overhead costs more than the
        arithmetic), each expression the module docstring's law evaluated per jaw in the order the
        arrays did it, so the forces are the same doubles."""
        prm = self.params
        (qa, qb), (va, vb) = q, qd
        ramp = self._half_speed * dt
        setpoint = self._setpoint + max(-ramp, min(ramp, self._target_q - self._setpoint))
        limit = self.force_limit
        lead = limit / prm.kp + prm.windup_margin_m          # anti-windup: just past saturation
        centre = (qa + qb) / 2.0
        self._setpoint = setpoint = min(centre + lead, max(centre - lead, setpoint))
        kp, kd, kc, cc = prm.kp, prm.kd, prm.kc, prm.cc
        fa = self._drive(kp * (setpoint - qa) - kd * va, va, limit) + (kc * (qb - qa) + cc * (vb - va))
        fb = self._drive(kp * (setpoint - qb) - kd * vb, vb, limit) + (kc * (qa - qb) + cc * (va - vb))
        self._forces = (fa, fb)
        return self._forces

    def _drive(self, loop: float, qd: float, limit: float) -> float:
        """One jaw's servo force from its position loop's output ``loop``: clamped, and faded by the motor's
        speed limit: from full at 1.5 times the jaw speed to none at 3 times, on the jaw's own speed (on
        the jaws' common speed instead, they still met at 0.6 m/s and went through the pads)."""
        drive = min(limit, max(-limit, loop))
        along = (1.0 if drive > 0.0 else -1.0 if drive < 0.0 else 0.0) * qd      # np.sign(drive) * qd
        return drive * min(1.0, max(0.0, 2.0 - along / self._v_lim))


class ParallelJawModel:
    """The gripper multibody, its servo and the step hook that drives the jaws.

    Args:
        world: the episode; the model registers one step hook.
        params: geometry, servo and pads.
        mount: ``(body, link)`` to weld the palm to, or None to fix it in the world at ``offset``.
        offset: ``(position, quaternion)`` of the gripper frame in the mount link's frame, or the world
            pose when ``mount`` is None.
    """

    JAW_A, JAW_B = 0, 1

    def __init__(self, world: SimWorld, params: ParallelJawParams | None = None,
                 mount: tuple[int, int] | None = None, offset: Pose = ((0, 0, 0), (0, 0, 0, 1))) -> None:
        self.world = world
        self.params = params or ParallelJawParams()
        self.servo = JawServo(self.params)
        self.body = self._build(mounted_pose(world, mount, offset))
        self.jaw_links = (self.JAW_A, self.JAW_B)
        self._jaw_list = list(self.jaw_links)
        self._mount = weld(self.world.client, self.body, mount, offset)
        self.parked = False
        world.add_step_hook(self._on_step)

    # ---- construction -------------------------------------------------------------------------
    def _jaw_shapes(self) -> tuple[int, int]:
        """Jaw box + pad box in the jaw link frame (origin on the pad face at mid-jaw, +x inwards)."""
        prm, cid = self.params, self.world.client
        z_mid = prm.palm_depth_m + prm.jaw_length_m / 2.0
        pad_lo, pad_hi = prm.pad_z_range
        halves = [[prm.jaw_thickness_m / 2, prm.jaw_width_m / 2, prm.jaw_length_m / 2],
                  [prm.pad_thickness_m / 2, prm.jaw_width_m / 2, prm.pad_length_m / 2]]
        centres = [[-prm.pad_thickness_m - prm.jaw_thickness_m / 2, 0.0, 0.0],
                   [-prm.pad_thickness_m / 2, 0.0, (pad_lo + pad_hi) / 2 - z_mid]]
        col = p.createCollisionShapeArray([p.GEOM_BOX] * 2, halfExtents=halves, collisionFramePositions=centres,
                                          physicsClientId=cid)
        vis = p.createVisualShapeArray([p.GEOM_BOX] * 2, halfExtents=halves, visualFramePositions=centres,
                                       rgbaColors=[[0.55, 0.57, 0.6, 1], [0.1, 0.1, 0.1, 1]], physicsClientId=cid)
        return col, vis

    def _build(self, pose: Pose) -> int:
        prm, cid = self.params, self.world.client
        hx, hy = prm.palm_half_m
        half_d = prm.palm_depth_m / 2.0
        palm_col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[hx, hy, half_d], collisionFramePosition=[0, 0, half_d],
                                          physicsClientId=cid)
        palm_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[hx, hy, half_d], visualFramePosition=[0, 0, half_d],
                                       rgbaColor=[0.25, 0.27, 0.3, 1], physicsClientId=cid)
        jaw_col, jaw_vis = self._jaw_shapes()
        z_mid = prm.palm_depth_m + prm.jaw_length_m / 2.0
        half_w = prm.max_width_m / 2.0
        body = p.createMultiBody(
            baseMass=prm.palm_mass_kg, baseCollisionShapeIndex=palm_col, baseVisualShapeIndex=palm_vis,
            basePosition=pose[0], baseOrientation=pose[1],
            linkMasses=[prm.jaw_mass_kg] * 2, linkCollisionShapeIndices=[jaw_col] * 2,
            linkVisualShapeIndices=[jaw_vis] * 2, linkPositions=[[-half_w, 0, z_mid], [half_w, 0, z_mid]],
            linkOrientations=[[0, 0, 0, 1], p.getQuaternionFromEuler([0, 0, math.pi])],
            linkInertialFramePositions=[[0, 0, 0]] * 2, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0], linkJointTypes=[p.JOINT_PRISMATIC] * 2, linkJointAxis=[[1, 0, 0]] * 2,
            flags=p.URDF_USE_SELF_COLLISION, physicsClientId=cid)
        upper = half_w + prm.pad_thickness_m / 2.0       # the pads may give, never pass each other
        for link in (self.JAW_A, self.JAW_B):
            if prm.pad_stiffness > 0:
                p.changeDynamics(body, link, contactStiffness=prm.pad_stiffness, contactDamping=prm.pad_damping,
                                 physicsClientId=cid)
            p.changeDynamics(body, link, lateralFriction=prm.pad_friction, jointLowerLimit=0.0, jointUpperLimit=upper,
                             linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
            p.setJointMotorControl2(body, link, p.VELOCITY_CONTROL, force=0.0, physicsClientId=cid)
            p.setCollisionFilterPair(body, body, -1, link, 0, physicsClientId=cid)
        return body

    @property
    def held_only_by_hook(self) -> tuple[list[int], float]:
        """The joints nothing but the servo's step hook holds (their pybullet motors are off until the
        hook parks them, and their limits do not keep them on the slides), and the servo's present
        force limit (N)."""
        return list(self.jaw_links), self.servo.force_limit

    # ---- motion -------------------------------------------------------------------------------
    def set_world_pose(self, position: tuple[float, float, float], orientation: tuple[float, float, float, float]) -> None:
        """Move a world-fixed gripper's weld target (the palm follows under the constraint)."""
        p.changeConstraint(self._mount, jointChildPivot=list(position), jointChildFrameOrientation=list(orientation),
                           maxForce=2000.0, physicsClientId=self.world.client)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        states = p.getJointStates(self.body, list(self.jaw_links), physicsClientId=self.world.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def width(self) -> float:
        q, _ = self.joint_state()
        return float(self.params.max_width_m - q.sum())

    def command(self, width_m: float, force_n: float) -> None:
        self._unpark()
        q, _ = self.joint_state()
        self.servo.command(width_m, force_n, float(q.mean()))

    def hold(self) -> None:
        self._unpark()
        q, _ = self.joint_state()
        self.servo.hold(float(q.mean()))

    def jaw_forces(self) -> np.ndarray:
        """The jaw forces of the last step (+ closes), jaws A and B: the servo's, or parked, the hold's."""
        if not self.parked:
            return self.servo.forces
        states = p.getJointStates(self.body, self._jaw_list, physicsClientId=self.world.client)
        return np.array([s[3] for s in states])

    def _on_step(self, world: SimWorld) -> None:
        if self.parked:
            return
        (qa, va, *_), (qb, vb, *_) = p.getJointStates(self.body, self._jaw_list, world.client)  # positional: faster
        forces = self.servo.step((qa, qb), (va, vb), world.dt)
        if self._can_park((qa, qb), (va, vb)):
            self._park()
            return
        # all positional (keywords are looked up by name); in torque mode pybullet uses only the forces
        p.setJointMotorControlArray(self.body, self._jaw_list, p.TORQUE_CONTROL, forces, forces, forces, forces, forces,
                                    world.client)

    # ---- parked: open and idle, held by pybullet's motors --------------------------------------
    def _can_park(self, q: tuple[float, float], qd: tuple[float, float]) -> bool:
        """Fully open, the setpoint there, the jaws within ``PARK_ERROR_M`` of it, slower than
        ``PARK_SPEED_MPS`` and touching nothing."""
        servo = self.servo
        if servo.target_width < self.params.max_width_m or not servo.settled_setpoint:
            return False
        if max(abs(x) for x in q) > PARK_ERROR_M or max(abs(v) for v in qd) > PARK_SPEED_MPS:
            return False
        return not any(self.jaw_contacts(jaw) for jaw in self.jaw_links)

    def _park(self) -> None:
        """Hold the open jaws with pybullet position motors at the servo's force, and stop the servo law:
        an open, idle gripper needs no force law, and its step costs nothing."""
        force = self.servo.force_limit
        p.setJointMotorControlArray(self.body, self._jaw_list, p.POSITION_CONTROL, targetPositions=[0.0, 0.0],
                                    forces=[force, force], physicsClientId=self.world.client)
        self.parked = True

    def _unpark(self) -> None:
        """Back to the servo law: the motors off (a jaw then moves only under the law's explicit force)."""
        if not self.parked:
            return
        p.setJointMotorControlArray(self.body, self._jaw_list, p.VELOCITY_CONTROL, forces=[0.0, 0.0],
                                    physicsClientId=self.world.client)
        self.parked = False

    # ---- state for sensors, tests and the tool frame ------------------------------------------
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation matrix of the gripper frame."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.world.client)
        return np.array(pos), np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def tcp(self) -> np.ndarray:
        pos, rot = self.pose()
        return pos + rot[:, 2] * self.params.tcp_z

    def jaw_frame(self, jaw: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of a jaw's link frame (origin on the pad face, +x inwards)."""
        st = p.getLinkState(self.body, self.jaw_links[jaw], physicsClientId=self.world.client)
        return np.array(st[4]), np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)

    def jaw_contacts(self, jaw: int) -> list[tuple]:
        """pybullet contact points of a jaw with other bodies and with the other jaw (not the palm)."""
        body = self.body          # pybullet's positional arguments (bodyA, bodyB, linkIndexA, linkIndexB): faster
        return [cp for cp in p.getContactPoints(body, -1, self.jaw_links[jaw], -2, self.world.client)
                if not (cp[2] == body and cp[4] == -1)]

    def squeeze_force(self, jaw: int = 0) -> float:
        """Total normal force on a jaw's contacts (N): the squeeze the jaw applies."""
        return float(sum(cp[9] for cp in self.jaw_contacts(jaw)))
