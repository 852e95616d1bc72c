"""PPS helpers shared by the grasp leaves: fresh-frame reading and the Section 3.3 reposition rules.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 3.3 and Fig. 9(d)-(e). Frame layout as in
``robots/interfaces/tactile.py``: ``data[k-1, i-1, j-1] = F_ij^k``; finger 1 on the tool's +x axis,
fingers 2 and 3 at 135 and 225 deg about the tool z (approach) axis; row 1 at the fingertip, row 6
at the palm, axis l between rows 3 and 4.

Reposition rules, as read here (vectors in the tool frame, metres):

* offset (eq. 1): "parallel to the axis of the cylindrical base", i.e. along tool z. ``T^k < 0``
  (load on rows 1-3, the fruit sits towards the fingertips, beyond the grasp centre) moves the tool
  forward (+z); ``T^k > 0`` (load towards the palm) moves it back (-z). The distance is that of the
  row holding the largest single taxel force from axis l: ``(|lever| - 1/2) * row_pitch`` (rows 3/4
  at half a pitch, rows 1/6 at 2.5 pitches). The finger deciding sign and row is the one with the
  largest ``|T^k|``. That is the paper's rule (``estimate: max_row``); its distances come in steps
  of one pitch (2.5, 7.5, 12.5 mm) and overshot an 11 mm offset by 1.5 mm in the sim, enough for
  eq. 1 to fire again at 6 N. The default ``centroid`` takes the force-weighted mean row position
  ``sum_i (i - 3.5) pitch F_i / sum_i F_i`` of that finger instead: the same rule with the foam's
  spread over the rows used rather than discarded (moment over force, the lever of the load).
* uneven (eq. 2): "translate in the direction that the strawberry approaches the finger with the
  least sum F^k". The fruit must come closer to that finger (relative to the gripper), so the tool
  moves away from it, ``-u_k``, ``u_k`` the unit vector from the tool axis to finger k in the tool
  x-y plane. Read continuously, so that two equally unloaded fingers give the direction between
  them rather than one of them by noise: each finger's load is first divided by its share in a
  centred grasp (eq. 4's ``a_k``: ``SF^1 : SF^2 : SF^3 = 1 : cos45 : cos45`` by force balance), and
  the tool moves ``distance`` along ``sum_k (n_k - mean n) u_k``: away from the least loaded
  fingers, towards the most loaded. With one finger clearly least loaded this is close to ``-u_k``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from harvest_bt.behaviours.regulate.pps_forces import EQ4_WEIGHTS, ROW_LEVERS, finger_totals

FINGER_ANGLES_DEG: tuple[float, float, float] = (0.0, 135.0, 225.0)
"""Finger k = 1, 2, 3 about the tool z axis, from the tool's +x (the gripper's layout)."""


def finger_directions(angles_deg: Sequence[float] = FINGER_ANGLES_DEG) -> np.ndarray:
    """Unit vectors (tool frame) from the tool axis towards each finger, shape (3, 3)."""
    a = np.radians(np.asarray(angles_deg, dtype=float))
    return np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)


class FrameReader:
    """Hands out each PPS frame once: ``fresh()`` is the newest frame if it was not seen before.

    The force loop must act once per measurement: re-commanding a relative move on a frame already
    acted on would double the step (the stepper's moves are relative to where it is now).
    """

    def __init__(self, sensor: object) -> None:
        self.sensor = sensor
        self.last_seq: int | None = None

    def reset(self) -> None:
        self.last_seq = None

    def fresh(self):
        frame = self.sensor.latest()
        if frame is None or frame.seq == self.last_seq:
            return None
        self.last_seq = frame.seq
        return frame


def pad_steps_per_m(gripper: object) -> float:
    """The stepper's steps per metre of radial pad travel (the lead screw is read as linear)."""
    return (gripper.steps_for_width(0.02) - gripper.steps_for_width(0.04)) / 0.01


def row_distance(row_index: int, row_pitch_m: float) -> float:
    """Distance (m) from axis l to the centre of row ``row_index`` (0-based: 0 = row 1)."""
    return (abs(float(ROW_LEVERS[row_index])) - 0.5) * row_pitch_m


ROW_POSITIONS: np.ndarray = np.arange(6) - 2.5
"""Signed row centres in pitches from axis l: -2.5 for row 1 (fingertip), +2.5 for row 6 (palm)."""


def load_centroids(data: np.ndarray, row_pitch_m: float) -> np.ndarray:
    """Per finger, the signed distance (m) of its load's row centroid from axis l (+ towards the palm)."""
    rows = np.clip(np.asarray(data, dtype=float).sum(axis=2), 0.0, None)
    return rows @ ROW_POSITIONS / np.maximum(rows.sum(axis=1), 1e-9) * row_pitch_m


def offset_reposition(data: np.ndarray, moments: np.ndarray, row_pitch_m: float,
                      estimate: str = "centroid") -> list[float]:
    """Section 3.3's offset move: along tool z by the sign of T^k, by the load's distance from axis l."""
    k = int(np.argmax(np.abs(moments)))
    if estimate == "max_row":
        distance = row_distance(int(np.argmax(np.asarray(data[k], dtype=float).max(axis=1))), row_pitch_m)
    else:
        distance = abs(float(load_centroids(data, row_pitch_m)[k]))
    return [0.0, 0.0, math.copysign(distance, -float(moments[k]))]


def uneven_reposition(data: np.ndarray, distance_m: float,
                      angles_deg: Sequence[float] = FINGER_ANGLES_DEG) -> list[float]:
    """Section 3.3's uneven move: the fruit approaches the least loaded fingers (see the module doc)."""
    shares = finger_totals(data) / np.asarray(EQ4_WEIGHTS, dtype=float)
    direction = (shares - shares.mean()) @ finger_directions(angles_deg)
    norm = float(np.linalg.norm(direction))
    if norm <= 1e-3 * max(float(np.abs(shares).mean()), 1e-9):      # balanced: no direction to move in
        return [0.0, 0.0, 0.0]
    return [float(v) for v in distance_m * direction / norm]
