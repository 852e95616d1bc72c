"""The apple gripper's 384 taxels (24 x 16 frames every 60 ms), from pybullet contact geometry.

Paper: seeds/001_ff24a6952862c4c6.txt, section 3.4 (six 4 x 4 RX-M0404S arrays, 14 x 14 mm, along each
finger's centre line under the silicone skin; 0.2-20 N per taxel), section 4.3 (24 x 16 frames every
60 ms, readings 1000-4096) and section 3.6 (contact pressure in MPa). Frame layout:
``harvest_bt.robots.interfaces.taxels``.

Why not the solver's contact points: bullet gives a sphere on a box one contact point and keeps at most
four per pair, and its split of the load among them is arbitrary (TECH_NOTES section 2). So, per finger
and per frame:

1. ``F_k`` = the pad's contact force (normal plus friction) on other bodies, projected on the closing
   axis (the normal of the arrays behind the skin);
   A body stuck on the skin (a leaf welded to the silicone by the crop) passes its contacts to the
   finger: they count as the pad's;
2. the patch centre: the projection on the pad face of the centre of the sphere the pad presses on.
   A thin body between (a leaf) lies on the fruit and takes its shape, so its own sphere counts: the
   sphere it presses hardest on. With no sphere behind, the force-weighted contact centre and a flat
   100 mm radius are used;
3. the pressure over the face is the skin's elastic-foundation patch (``SkinContact`` of
   ``harvest_bt.sim.grippers.four_finger``) for ``F_k`` on that sphere's radius;
4. each taxel's force is the patch integrated over its 3.5 x 3.5 mm cell (5 x 5 samples); as the skin
   carries the load into the arrays across their 1 mm gaps, the cells are rescaled to sum to ``F_k``:
   the clean frame holds exactly the finger's force;
5. readings: ``TaxelCalibration.raw_of`` (no response below 0.2 N, saturation at 20 N) plus seeded
   Gaussian noise of ``noise_counts`` on the taxels that respond (an unloaded film is open: the
   divider sits on its floor), rounded and clipped to 1000-4096;
6. ``pressure_mpa``: each finger's largest decoded taxel force over the taxel's area: the peak of the
   patch averaged over one 3.5 mm cell. It reads below the skin's true peak pressure ``p0`` that the
   crop's bruise check uses: about 0.45 of it at 1 N, 0.7 at 5 N, 0.85 at 10 N and 0.9 at 20 N (the
   patch grows past a cell), less when the peak falls on a cell boundary. Keep a margin: the paper's
   own top level is 0.271 MPa for a 0.31 MPa limit.

Sampling: frame n is sampled at the first physics step at or after ``n * period_s`` (at 240 Hz and
60 ms the interval alternates between 14 and 15 steps), stamped with that step's time, and becomes
readable ``latency_s`` later.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pybullet as p

from harvest_bt.robots.interfaces.taxels import (ARRAY_SIZE, ARRAY_WIDTH_M, ARRAYS_PER_FINGER, DEFAULT_CALIBRATION,
                                                 FINGERS, RAW_MAX, RAW_MIN, TAXEL_AREA_M2, TAXEL_PITCH_M, TAXEL_SHAPE,
                                                 TaxelCalibration, TaxelFrame)
from harvest_bt.sim.grippers.four_finger import FourFingerGripperModel
from harvest_bt.sim.world import SimWorld

FLAT_RADIUS_M = 0.1
SAMPLES = 5
"""Samples per cell and axis in the patch integration."""


def cell_grid(pad_length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample coordinates (s, u) of every taxel cell of one finger, shape (24, 4, S*S) each.

    s runs along the finger from the pad's middle (+ towards the tip; row 0 at the tip), u across it
    (+ counter-clockwise about the approach axis; column 0 at -7 mm). The six arrays are spread evenly
    over the pad, with equal gaps between them.
    """
    gap = (pad_length_m - ARRAYS_PER_FINGER * ARRAY_WIDTH_M) / (ARRAYS_PER_FINGER - 1)
    offsets = (np.arange(SAMPLES) + 0.5) / SAMPLES * TAXEL_PITCH_M
    tops = np.array([pad_length_m / 2.0 - a * (ARRAY_WIDTH_M + gap) - i * TAXEL_PITCH_M
                     for a in range(ARRAYS_PER_FINGER) for i in range(ARRAY_SIZE)])
    lefts = -ARRAY_WIDTH_M / 2.0 + np.arange(ARRAY_SIZE) * TAXEL_PITCH_M
    s = tops[:, None, None, None] - offsets[None, None, :, None]
    u = lefts[None, :, None, None] + offsets[None, None, None, :]
    s, u = np.broadcast_arrays(s, u)
    shape = (ARRAYS_PER_FINGER * ARRAY_SIZE, ARRAY_SIZE, SAMPLES * SAMPLES)
    return s.reshape(shape), u.reshape(shape)


class TaxelModel:
    """Samples taxel frames from a ``FourFingerGripperModel``'s contacts, by a world step hook.

    Args:
        world: the episode (clock, seeded ``rng``, step hooks).
        gripper: the gripper whose fingers carry the arrays.
        period_s: time between frames (60 ms on the paper's hardware).
        noise_counts: standard deviation of the reading noise of a responding taxel, in counts.
        latency_s: delay from sampling to availability.
        calibration: the taxels' force-to-reading response.
    """

    def __init__(self, world: SimWorld, gripper: FourFingerGripperModel, period_s: float = 0.06,
                 noise_counts: float = 4.0, latency_s: float = 0.0,
                 calibration: TaxelCalibration = DEFAULT_CALIBRATION) -> None:
        if period_s <= 0 or noise_counts < 0 or latency_s < 0:
            raise ValueError("period_s must be positive; noise_counts and latency_s not negative")
        self.world, self.gripper = world, gripper
        self.period_s, self.noise_counts, self.latency_s = float(period_s), float(noise_counts), float(latency_s)
        self.calibration = calibration
        self._s, self._u = cell_grid(gripper.params.pad_length_m)
        self._spheres: dict[int, float | None] = {}
        self._stuck: dict[int, list[int]] | None = None     # welded bodies, cached while a frame is sampled
        self._pads: list[list[tuple]] | None = None         # the fingers' contact points, the same
        self._draws = np.empty(TAXEL_SHAPE)
        self._seq = 0
        self._pending: deque[TaxelFrame] = deque()
        self._latest: TaxelFrame | None = None
        self._unloaded = self._unloaded_frame()
        world.add_step_hook(self._on_step)

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.period_s

    # ---- sampling -----------------------------------------------------------------------------
    def _on_step(self, world: SimWorld) -> None:
        now = world.time + 1e-9                            # sampling leaves the clock alone
        if now >= self._seq * self.period_s:
            self._pending.append(self.sample())
        while self._pending and self._pending[0].stamp + self.latency_s <= now:
            self._latest = self._pending.popleft()

    def sample(self) -> TaxelFrame:
        """Sample a frame now (the step hook calls this once per period).

        A frame with no finger loaded is the unloaded frame computed once (``_unloaded``); its noise is
        still drawn, so the world's generator moves on as for any frame."""
        clean, loaded = self._clean()
        if loaded or self._unloaded is None:
            raw = self.readings(clean)
            pressure = self._pressure_mpa(raw)
        else:
            # the draws of _noise() (normal(0, 1) is 0 + 1 z of the same z), which this frame does not use
            self.world.rng.standard_normal(TAXEL_SHAPE, out=self._draws)
            raw, pressure = self._unloaded[0].copy(), self._unloaded[1].copy()
        frame = TaxelFrame(stamp=round(self.world.time, 9), raw=raw, pressure_mpa=pressure, seq=self._seq)
        self._seq += 1
        return frame

    def latest(self) -> TaxelFrame | None:
        return self._latest

    def readings(self, forces: np.ndarray) -> np.ndarray:
        """Integer readings of a (24, 16) force map, with seeded noise on the responding taxels."""
        raw = self.calibration.raw_of(forces)
        raw = np.where(forces >= self.calibration.f_min_n, raw + self._noise(), raw)
        return self._rounded(raw)

    def _noise(self) -> np.ndarray:
        """One frame's reading noise (counts), drawn from the world's generator."""
        return self.world.rng.normal(0.0, 1.0, TAXEL_SHAPE) * self.noise_counts

    @staticmethod
    def _rounded(raw: np.ndarray) -> np.ndarray:
        return np.clip(np.rint(raw), RAW_MIN, RAW_MAX).astype(np.int32)

    def _pressure_mpa(self, raw: np.ndarray) -> np.ndarray:
        """Each finger's largest decoded taxel force over the taxel's area (MPa)."""
        forces = self.calibration.force_of(raw)
        pressure = np.array([forces[:, ARRAY_SIZE * k:ARRAY_SIZE * (k + 1)].max() for k in range(FINGERS)])
        return pressure / TAXEL_AREA_M2 / 1e6

    def _unloaded_frame(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(raw, pressure_mpa) of a frame with no force on any taxel, as ``readings`` and ``sample`` make it
        (no taxel responds, so no noise is added); None if the calibration responds to 0 N."""
        if self.calibration.f_min_n <= 0.0:
            return None
        raw = self._rounded(self.calibration.raw_of(np.zeros(TAXEL_SHAPE)))
        return raw, self._pressure_mpa(raw)

    # ---- the patch model ------------------------------------------------------------------------
    def clean_forces(self) -> np.ndarray:
        """Noise-free taxel forces (N), shape (24, 16)."""
        return self._clean()[0]

    def _clean(self) -> tuple[np.ndarray, bool]:
        """The noise-free frame, and whether any finger carries a load (else the frame is all zeros)."""
        frame = np.zeros(TAXEL_SHAPE)
        loaded = False
        # one pass over the constraints and one contact query for the four fingers
        self._stuck, self._pads = self._stuck_bodies(), self.gripper.all_contact_points()
        try:
            for k in range(FINGERS):
                forces = self._loaded_finger_forces(k)
                if forces is not None:
                    frame[:, ARRAY_SIZE * k:ARRAY_SIZE * (k + 1)] = forces
                    loaded = True
        finally:
            self._stuck = self._pads = None
        return frame, loaded

    def _stuck_bodies(self) -> dict[int, list[int]]:
        """Per gripper link, the bodies welded to it (a fixed constraint from the link), in constraint order."""
        cid, body = self.world.client, self.gripper.body
        stuck: dict[int, list[int]] = {}
        for i in range(p.getNumConstraints(cid)):              # positional arguments: faster than keywords
            info = p.getConstraintInfo(p.getConstraintUniqueId(i, cid), cid)
            if info[0] == body and info[4] == p.JOINT_FIXED and info[2] != body:
                stuck.setdefault(info[1], []).append(info[2])
        return stuck

    def skin_contacts(self, finger: int) -> list[tuple]:
        """Contact points of the finger's skin: its pad's, and those of bodies stuck on the pad (a
        leaf welded to the silicone) with anything but the gripper."""
        cid, body = self.world.client, self.gripper.body
        link = self.gripper.pad_links[finger]
        points = list(self._pads[finger]) if self._pads is not None else self.gripper.contact_points(finger)
        stuck = self._stuck if self._stuck is not None else self._stuck_bodies()
        for other in stuck.get(link, ()):
            points += [cp for cp in p.getContactPoints(bodyA=other, physicsClientId=cid) if cp[2] != body]
        return points

    def finger_load(self, finger: int) -> tuple[float, np.ndarray | None, float]:
        """(F_k, patch centre (s0, u0) on the pad face, fruit radius) of one finger."""
        points = self.skin_contacts(finger)
        if not points:
            return 0.0, None, FLAT_RADIUS_M
        origin, rot = self.gripper.pad_frame(finger)
        closing = rot[:, 0]
        # cp[7] is the normal on B towards A (the pad); the force on B is -(fn n + f1 d1 + f2 d2)
        traction = [-(cp[9] * np.array(cp[7]) + cp[10] * np.array(cp[11]) + cp[12] * np.array(cp[13]))
                    for cp in points]
        force = np.maximum(0.0, np.array(traction) @ closing)
        total = float(force.sum())
        if total <= 0.0:
            return 0.0, None, FLAT_RADIUS_M
        sphere = self._backing_sphere(points)
        if sphere is None:
            centre = (force / total) @ np.array([cp[5] for cp in points])
            radius = FLAT_RADIUS_M
        else:
            centre, radius = sphere
        local = rot.T @ (centre - origin)
        return total, np.array([local[2], -local[1]]), radius

    def finger_forces(self, finger: int) -> np.ndarray:
        """The (24, 4) clean forces of one finger: its load spread as the skin's patch."""
        forces = self._loaded_finger_forces(finger)
        return np.zeros((ARRAYS_PER_FINGER * ARRAY_SIZE, ARRAY_SIZE)) if forces is None else forces

    def _loaded_finger_forces(self, finger: int) -> np.ndarray | None:
        """``finger_forces``, or None when the finger carries no load."""
        total, centre, radius = self.finger_load(finger)
        if total <= 0.0 or centre is None:
            return None
        skin = self.gripper.params.skin
        delta = skin.indentation(total, radius)
        cells = skin.pressure_pa(self._s - centre[0], self._u - centre[1], delta, radius).mean(axis=2)
        weight = float(cells.sum())
        if weight <= 0.0:      # the patch falls between or beside the arrays: the skin routes it to the nearest cell
            share = np.zeros_like(cells)
            d2 = (self._s.mean(axis=2) - centre[0]) ** 2 + (self._u.mean(axis=2) - centre[1]) ** 2
            share[np.unravel_index(int(np.argmin(d2)), d2.shape)] = 1.0
            return total * share
        return total * cells / weight

    # ---- what the pad presses on ----------------------------------------------------------------
    def _sphere_radius(self, body: int) -> float | None:
        if body not in self._spheres:
            shapes = p.getCollisionShapeData(body, -1, physicsClientId=self.world.client)
            sphere = [s for s in shapes if s[2] == p.GEOM_SPHERE]
            self._spheres[body] = float(sphere[0][3][0]) if len(shapes) == 1 and sphere else None
        return self._spheres[body]

    def _backing_sphere(self, points: list[tuple]) -> tuple[np.ndarray, float] | None:
        """Centre and radius of the sphere behind the contact: the touched body, or the sphere a thin
        touched body presses hardest on."""
        cid = self.world.client
        touched = max({cp[2] for cp in points}, key=lambda b: sum(cp[9] for cp in points if cp[2] == b))
        candidates = [touched]
        if self._sphere_radius(touched) is None:
            loads: dict[int, float] = {}
            for cp in p.getContactPoints(bodyA=touched, physicsClientId=cid):
                if cp[2] != self.gripper.body and self._sphere_radius(cp[2]) is not None:
                    loads[cp[2]] = loads.get(cp[2], 0.0) + cp[9]
            candidates = sorted(loads, key=lambda b: -loads[b])[:1]
        for body in candidates:
            radius = self._sphere_radius(body)
            if radius is not None:
                return np.array(p.getBasePositionAndOrientation(body, physicsClientId=cid)[0]), radius
        return None


def peak_pressure_mpa(model: TaxelModel, finger: int) -> float:
    """The skin's true peak pressure p0 (MPa) under a finger now: what bruises the fruit."""
    total, _, radius = model.finger_load(finger)
    return model.gripper.params.skin.peak_pressure_pa(total, radius) / 1e6 if total > 0 else 0.0

