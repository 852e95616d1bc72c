"""The three resistive thin-film force sensors at the end of the pepper gripper, from contact geometry.

Paper: seeds/002_39f0fad5e9b63951.txt, section III.A and Fig. 5: three thin-film sensors at the end of
the gripper; one triggered = the peduncle is in place, three triggered = the harvest failed (the grip
slid to the end). Interface: ``harvest_bt.robots.interfaces.jaw_sensors``.

Placement (``ParallelJawParams``): on jaw A's pad, in a row along the jaw, each ``sensor_length_m``
long, ``sensor_pitch_m`` apart, sensor 0 nearest the tip. A sensor reads the compression of the pad
over its active length.

Model, per reading (bullet keeps at most 4 contact points per pair and puts them at the corners of a
face contact, so the per-point split is not a pressure map):

1. jaw A's contacts are grouped by what they touch (body, link; the other jaw included) and kept if
   they lie on the pad (within its z range, on its face) with a normal within 45 deg of the closing
   axis;
2. each group's load, the sum of its normal forces, is spread uniformly over the patch it presses:
   from its lowest to its highest contact point along the jaw, widened on both sides by the pad's
   contact half-width ``spread_m``. A face-to-face contact (the jaws pressing on each other) spans the
   whole pad; a peduncle pressed across the jaw is a line contact, whose half-width on a rubber pad is
   b = sqrt(4 F R / (pi L E*)) ~ 1.8 mm for R = 4 mm, F = 17.3 N, L = 16 mm, E* ~ 2 MPa (Hertz,
   cylinder on a plane): ``spread_m`` = 2 mm;
3. sensor i reads the share of every patch that overlaps its active length;
4. seeded Gaussian noise ``noise_n`` (from ``world.rng``) is added and the reading clipped to
   [0, ``saturation_n``] (a thin-film sensor reads compression only, up to its range).

So a peduncle clamped on a sensor puts nearly the whole grip force on it and nothing on its
neighbours (the 2 mm gaps between active areas exceed the patch), while the jaws closed on each
other (17.3 N over the 32 mm pad) put about 4.3 N on each: with the 1 N threshold, one triggered and
three triggered.

Sampling: reading n is sampled at the first physics step at or after ``n / rate_hz`` and stamped with
that step's time (the MCU polls the sensors and sends them over serial; the paper gives no rate: 50 Hz).
"""

from __future__ import annotations

import math

import numpy as np

from harvest_bt.robots.interfaces.jaw_sensors import JAW_SENSOR_COUNT, JawReading
from harvest_bt.sim.grippers.parallel_jaw import ParallelJawModel
from harvest_bt.sim.world import SimWorld

FACE_COS = math.cos(math.radians(45.0))


class JawSensorModel:
    """Samples the three thin-film sensors of a ``ParallelJawModel``'s jaw A by a world step hook.

    Args:
        world: the episode (clock, seeded ``rng``, step hooks).
        gripper: the gripper whose jaw A carries the sensors.
        rate_hz: readings per second.
        threshold_n: trigger threshold, newtons.
        noise_n: standard deviation of the per-sensor noise, newtons.
        spread_m: contact half-width on the pad, metres.
        saturation_n: the sensors' range, newtons.
    """

    def __init__(self, world: SimWorld, gripper: ParallelJawModel, rate_hz: float = 50.0, threshold_n: float = 1.0,
                 noise_n: float = 0.05, spread_m: float = 0.002, saturation_n: float = 50.0) -> None:
        if rate_hz <= 0 or threshold_n <= 0 or min(noise_n, spread_m) < 0:
            raise ValueError("rate_hz and threshold_n must be positive, noise_n and spread_m not negative")
        self.world, self.gripper = world, gripper
        self.rate_hz, self.threshold_n, self.noise_n = float(rate_hz), float(threshold_n), float(noise_n)
        self.spread_m, self.saturation_n = float(spread_m), float(saturation_n)
        prm = gripper.params
        z_mid = prm.palm_depth_m + prm.jaw_length_m / 2.0
        centres = prm.sensor_centres_z - z_mid                    # in jaw A's link frame
        half = prm.sensor_length_m / 2.0
        self._sensors = np.stack([centres - half, centres + half], axis=1)
        lo, hi = prm.pad_z_range
        self._pad = (lo - z_mid - 1e-4, hi - z_mid + 1e-4)
        self._face_depth = prm.pad_thickness_m + 1e-3
        self._seq = 0
        self._latest: JawReading | None = None
        world.add_step_hook(self._on_step)

    def _on_step(self, world: SimWorld) -> None:
        if world.time + 1e-9 >= self._seq / self.rate_hz:
            self._latest = self.sample()

    def sample(self) -> JawReading:
        """Take a reading now (the step hook calls this at the sensor rate)."""
        loads = self.pad_loads()
        if self.noise_n > 0:
            noise = self.world.rng.normal(0.0, self.noise_n, JAW_SENSOR_COUNT)
            # with nothing on the pad, zeros + noise is the noise itself (numpy draws 0.0 + scale z, never -0.0)
            noisy = self._forces(loads) + noise if loads else noise
        else:
            noisy = self._forces(loads)
        # the array's own clip: np.clip calls it, through a Python wrapper that costs as much as the clipping
        reading = JawReading(stamp=round(self.world.time, 9), forces=noisy.clip(0.0, self.saturation_n),
                             threshold_n=self.threshold_n, seq=self._seq)
        self._seq += 1
        return reading

    def latest(self) -> JawReading | None:
        return self._latest

    # ---- the patch model ----------------------------------------------------------------------
    def pad_loads(self) -> list[tuple[float, float, float]]:
        """(z_lo, z_hi, force) of each patch pressing jaw A's pad, in the jaw's link frame."""
        points = self.gripper.jaw_contacts(ParallelJawModel.JAW_A)
        if not points:
            return []
        origin, rot = self.gripper.jaw_frame(ParallelJawModel.JAW_A)
        groups: dict[tuple[int, int], list[tuple[float, float]]] = {}
        for cp in points:
            local = rot.T @ (np.array(cp[5]) - origin)
            normal = rot.T @ np.array(cp[7])                   # on the other body, towards the pad
            on_face = -self._face_depth <= local[0] <= 1e-3 and self._pad[0] <= local[2] <= self._pad[1]
            if on_face and -normal[0] >= FACE_COS and cp[9] > 0.0:
                groups.setdefault((cp[2], cp[4]), []).append((float(local[2]), float(cp[9])))
        loads = []
        for items in groups.values():
            z = [zi for zi, _ in items]
            loads.append((min(z) - self.spread_m, max(z) + self.spread_m, sum(f for _, f in items)))
        return loads

    def clean_forces(self) -> np.ndarray:
        """Noise-free sensor forces (N) from the present contacts."""
        return self._forces(self.pad_loads())

    def _forces(self, loads: list[tuple[float, float, float]]) -> np.ndarray:
        """Noise-free sensor forces (N) of the patches ``loads`` (``pad_loads``)."""
        forces = np.zeros(JAW_SENSOR_COUNT)
        for lo, hi, load in loads:
            overlap = np.clip(np.minimum(hi, self._sensors[:, 1]) - np.maximum(lo, self._sensors[:, 0]), 0.0, None)
            forces += load * overlap / (hi - lo)
        return forces
