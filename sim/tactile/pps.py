"""Pressure-profile-sensor (PPS) frames of the strawberry gripper, from pybullet contact geometry.

Paper: seeds/000_55cf54c4477cfe0b.txt, sections 3.1-3.3 and 4: a capacitive 6 x 4 array on each of
the three fingers, under the latex-coated foam, read at 25 Hz; "even if the target is grasped at the
tip of the fingers, the sensors are still able to detect it because of the foam material that
diffuses the applied force".

Frame layout (``harvest_bt.robots.interfaces.tactile``): ``data[k, i, j]``, finger k = 0..2 (fingers 1-3
at 0, 135, 225 deg), row i = 0..5 along the finger, **row 1 (index 0) at the fingertip end** and row 6
at the palm end, axis l between rows 3 and 4; column j = 0..3 across the pad, increasing
counter-clockwise about the approach axis (right-hand rule about +z).

Model, per finger and per frame (bullet keeps at most 4 contact points per pair and splits the load
among them arbitrarily, so the per-point split is not used as a pressure map):

1. ``F_k`` = the finger's contact force (normal plus friction) projected on its closing axis, the
   normal of the flat array behind the concave foam: the load the foam transmits to the array. It
   balances the load the finger applies; the bare sum of normal forces would overstate it (the
   concave pad's plates are tilted up to 34 deg and friction wedges the fruit in them: +5-20 %);
2. the contact centre ``(s, u)`` on the pad surface is the force-weighted mean of the points, with
   ``s`` along the finger and ``u`` the arc length across the concave pad;
3. the foam diffuses the load into a Gaussian patch centred there. Its variance per axis is the
   foam's point-load spread ``spread_m**2`` (a layer of thickness h spreads a point load over about
   h, so spread ~ 0.6 h for the 6-8 mm foam) plus the force-weighted variance of the contact points
   (a contact that wraps several column plates is wider);
4. the patch is integrated over each taxel cell (products of normal CDF differences) and, since the
   array backs the whole pad and every newton of the contact passes through it, renormalised over
   the array: the clean frame sums to ``F_k`` exactly;
5. seeded zero-mean Gaussian noise (``noise_n`` per taxel, from ``world.rng``) is added.

Sampling: frame n is sampled at the first physics step at or after ``n / rate_hz`` (with 240 Hz
physics and 25 Hz sensing the interval alternates between 9 and 10 steps, 40 ms on average), stamped
with that step's time, and becomes readable ``latency_s`` later (the capacitive scan and USB
transfer).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from harvest_bt.robots.interfaces.tactile import PPS_SHAPE, TactileFrame
from harvest_bt.sim.grippers.three_finger import ThreeFingerGripperModel
from harvest_bt.sim.world import SimWorld

_SQRT2 = math.sqrt(2.0)


def _cell_weights(centre: float, sigma: float, edges: np.ndarray) -> np.ndarray:
    """Share of a 1-D Gaussian (centre, sigma) in each cell between ``edges``, renormalised to 1."""
    cdf = np.array([0.5 * (1.0 + math.erf((e - centre) / (sigma * _SQRT2))) for e in edges])
    share = np.diff(cdf)
    total = share.sum()
    if total <= 1e-12:                     # the patch lies far off the array: all of it on the nearest cell
        share = np.zeros(len(edges) - 1)
        share[0 if centre < edges[0] else -1] = 1.0
        return share
    return share / total


class PPSModel:
    """Samples PPS frames from a ``ThreeFingerGripperModel``'s contacts, by a world step hook.

    Args:
        world: the episode (clock, seeded ``rng``, step hooks).
        gripper: the gripper whose pads carry the arrays.
        rate_hz: frames per second (25 on the paper's hardware).
        noise_n: standard deviation of the per-taxel noise, newtons.
        spread_m: foam point-load spread (standard deviation of the diffused patch), metres.
        latency_s: delay from sampling to availability.
    """

    def __init__(self, world: SimWorld, gripper: ThreeFingerGripperModel, rate_hz: float = 25.0,
                 noise_n: float = 0.01, spread_m: float = 0.004, latency_s: float = 0.0) -> None:
        if rate_hz <= 0:
            raise ValueError("rate_hz must be positive")
        self.world, self.gripper = world, gripper
        self.rate_hz, self.noise_n, self.spread_m, self.latency_s = float(rate_hz), noise_n, spread_m, latency_s
        prm = gripper.params
        # s: along the finger from axis l, + towards the fingertip; rows run from the tip (row 1) down
        half_len = prm.pad_length_m / 2.0
        self._row_edges = np.linspace(-half_len, half_len, prm.rows + 1)   # ascending s: palm end first
        half_arc = math.radians(prm.pad_arc_deg) / 2.0 * prm.pad_radius_m
        self._col_edges = np.linspace(-half_arc, half_arc, prm.columns + 1)
        self._seq = 0
        self._pending: deque[TactileFrame] = deque()
        self._latest: TactileFrame | None = None
        world.add_step_hook(self._on_step)

    # ---- sampling -----------------------------------------------------------------------------
    def _on_step(self, world: SimWorld) -> None:
        if world.time + 1e-9 >= self._seq / self.rate_hz:
            self._pending.append(self.sample())
        while self._pending and self._pending[0].stamp + self.latency_s <= world.time + 1e-9:
            self._latest = self._pending.popleft()

    def sample(self) -> TactileFrame:
        """Sample a frame now (the step hook calls this at the sensor rate)."""
        clean, touched = self._clean_frame()
        if self.noise_n > 0:
            # numpy draws loc + scale * z, never -0.0 with loc 0.0: an untouched frame's 0.0 + noise is the noise
            noise = self.world.rng.normal(0.0, self.noise_n, PPS_SHAPE)
            noisy = clean + noise if touched else noise
        else:
            noisy = clean
        frame = TactileFrame(stamp=round(self.world.time, 9), data=noisy, seq=self._seq)
        self._seq += 1
        return frame

    def latest(self) -> TactileFrame | None:
        return self._latest

    # ---- the diffusion model ------------------------------------------------------------------
    def clean_frame(self) -> np.ndarray:
        """The noise-free frame from the current contacts (newtons, shape (3, 6, 4)).

        One contact query for the three fingers; a finger without contacts reads zero."""
        return self._clean_frame()[0]

    def _clean_frame(self) -> tuple[np.ndarray, bool]:
        """(clean frame, whether any finger has a contact point)."""
        frame = np.zeros(PPS_SHAPE)
        touched = False
        for k, points in enumerate(self.gripper.finger_contact_points()):
            if points:
                frame[k] = self.finger_patch(k, points)
                touched = True
        return frame, touched

    def pad_coordinates(self, finger: int, points: list[tuple] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, u, force along the closing axis) of each contact point of a finger, in pad coordinates.

        ``points``: the finger's contact points if already queried (``contact_points(finger)`` if None)."""
        if points is None:
            points = self.gripper.contact_points(finger)
        if not points:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        origin, rot = self.gripper.link_frame(finger)
        local = (np.array([cp[5] for cp in points]) - origin) @ rot   # rows: points in the link frame
        radius = self.gripper.params.pad_radius_m
        s = local[:, 2]
        # link +x points inwards, the arc centre is at (R, 0, 0); link -y is counter-clockwise about +z
        u = radius * np.arctan2(-local[:, 1], radius - local[:, 0])
        # cp[7] is the normal on B towards A (the pad); cp[10..13] the two friction forces and directions.
        # The force on the other body is -(fn n + f1 d1 + f2 d2); its part along the closing axis loads the array.
        closing = rot[:, 0]
        traction = [-(cp[9] * np.array(cp[7]) + cp[10] * np.array(cp[11]) + cp[12] * np.array(cp[13])) for cp in points]
        force = np.maximum(0.0, np.array(traction) @ closing)
        return s, u, force

    def finger_patch(self, finger: int, points: list[tuple] | None = None) -> np.ndarray:
        """The 6 x 4 clean reading of one finger: the total normal force spread as the foam diffuses it
        (``points`` as for ``pad_coordinates``)."""
        s, u, force = self.pad_coordinates(finger, points)
        total = float(force.sum())
        if total <= 0.0:
            return np.zeros(PPS_SHAPE[1:])
        w = force / total
        s0, u0 = float(w @ s), float(w @ u)
        sig_s = math.sqrt(self.spread_m ** 2 + float(w @ (s - s0) ** 2))
        sig_u = math.sqrt(self.spread_m ** 2 + float(w @ (u - u0) ** 2))
        along = _cell_weights(s0, sig_s, self._row_edges)[::-1]     # row 1 (index 0) = fingertip end
        across = _cell_weights(u0, sig_u, self._col_edges)
        return total * np.outer(along, across)
