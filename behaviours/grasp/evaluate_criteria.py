"""``evaluate_criteria``: the strawberry paper's grasp evaluation (Algorithm 1's criteria check, eq. 3).

Reference: seeds/000_55cf54c4477cfe0b.txt, section 3.3 (eqs. 1 and 2, Fig. 9), eq. 3 and
Algorithm 1; ALGORITHMS.md section 1.

Reading of the formulas (``harvest_bt.behaviours.regulate.pps_forces``):

* eq. 1, offset: the signed moment about axis l, ``T^k = sum_i lever_i sum_j F_ij^k`` with levers
  -3, -2, -1 for rows 1-3 (fingertip side) and +1, +2, +3 for rows 4-6 (palm side). As printed
  both halves are positive, which fires on every centred 6 N grasp and has no sign to reposition
  by; the signed form fires on ``|T^k| > T_crit`` (3 N x row units).
* eq. 2, uneven: ``dF^k = |SF^k - SF^(k+1)|`` with k cyclic, fires on ``dF^k > F_crit`` (3 N).
* eq. 3: F_ref = 0 once a criterion fires, else ``f_ref`` (6 N); written to ``force_ref`` on
  every checked frame so the regulator beside this leaf follows the decision.
* both criteria on the same frame: offset is reported (a fruit at the fingertips can slip out,
  the paper's reason for eq. 1), its reposition along z is tried first.

Departures from the paper, on by default (parameters; ``share_min: 0``, ``balanced: false`` and
``frames: 1``, ``offset_estimate: max_row`` give the paper's method exactly; the thresholds stay the paper's 3 and 3 N):

* ``share_min`` (load-share form of eq. 2): the paper's fruit was held by an operator, so an
  off-centre fruit built up force on two fingers until dF passed 3 N. A hanging fruit yields
  instead: a finger pushing it sideways meets only the peduncle's pendulum stiffness, and in the sim
  one finger carried 2.6 N for ten seconds while the other two read zero (dF < 3 N: missed). The
  share form compares each finger's load with its share in a centred grasp: force balance with
  fingers at 0/135/225 deg gives ``SF^1 : SF^2 : SF^3 = 1 : cos45 : cos45``, eq. 4's weights ``a_k``,
  so ``n_k = SF^k / a_k`` are equal for a centred fruit (within 15 % in the sim). It fires once the
  most loaded finger carries ``share_load_n`` and ``min n_k < share_min * max n_k``.
* ``balanced`` (eq. 2 on balanced loads): dF^k is taken over ``b_k = SF^k * mean(a) / a_k``, which
  are equal for a centred fruit, instead of over SF^k. Unbalanced, a centred 6 N grasp already has
  ``SF^1 - SF^2 = 0.41 SF^2 = 2.2 N`` of the 3 N margin (finger 1 opposes two fingers at 45 deg),
  which is why the paper's false positives are common; in the sim a centred grasp at F_eq 6.2 N
  reached dF 3.16 N and fired. The ``dF`` the event reports is the one the criterion used.
* ``offset_estimate: centroid``: the offset move's distance from the row centroid of the load, not
  the row of the largest taxel (see ``harvest_bt.behaviours.grasp.tactile``).
* ``offset_limit_m`` (where the load sits): eq. 1 fires on a finger only if its load's row centroid
  is also further than this from axis l. T^k grows with the force, so near the 6 N reference a
  fruit 1.5 mm off axis l passes T_crit = 3 (a third of the mission's firings, each followed by a
  needless release), although the pad holds it well; a fruit that is really off fires at first
  contact as before.
* ``yield_closure_m`` (uneven, from the fruit's response): a hanging fruit off the centre line is
  pushed aside by the first fingers that meet it, with a tenth of a newton, far too little for
  eq. 2, and either slides out or is centred by the pads, its peduncle bent by the offset. Uneven
  also fires when the pads have closed this far since the first touch (``touch_n`` on a finger)
  while F_eq is under ``yield_force_n``: a fruit that is squeezed, not pushed, builds that
  force within a millimetre or two. The move is as long as that closure (how far the fruit was
  pushed) instead of ``uneven_distance_m``, towards the fingers that carried the load over it.
  Needs the gripper's stepper position (the ``gripper`` capability).
* ``one_sided_m`` (uneven, from the first touch; only with the ``centring`` port bound): the guarded
  pre-close (``preshape``) stops when the first fingers meet the fruit, or push it aside with a
  fifth of a newton, and its ``centring`` move says how far off the axis, towards them, the fruit
  was met. At least ``one_sided_m`` long, uneven fires on the first frame with that move. Of 36 grasps
  of the uneven experiment 31 fired so, at F_eq 0.002-0.30 N; the other 5 fruit had been pushed
  sideways onto the axis, with less force than the PPS noise, and were held secure.
* ``frames``: a criterion must hold on that many consecutive frames (rejects one noisy frame).
* ``min_force_n``: no check below this F_eq.

The reposition vector (tool frame, m) follows Section 3.3; see ``harvest_bt.behaviours.grasp.tactile``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from py_trees.common import Status

from harvest_bt.behaviours.grasp.tactile import (FINGER_ANGLES_DEG, FrameReader, load_centroids,
                                                 offset_reposition, pad_steps_per_m, uneven_reposition)
from harvest_bt.behaviours.regulate.pps_forces import (EQ4_WEIGHTS, equivalent_force, finger_totals, offset_moments,
                                                       uneven_differences)
from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class EvaluateCriteriaParams:
    t_crit: float = 3.0
    """eq. 1 threshold on |T^k| (N x row units)."""
    f_crit: float = 3.0
    """eq. 2 threshold on dF^k (N)."""
    f_ref: float = 6.0
    """F_ref written while no criterion fires (eq. 3)."""
    row_pitch_m: float = 0.005
    """PPS row pitch along the finger: converts the offset rule's row distance into metres."""
    offset_limit_m: float = 0.0025
    """eq. 1 counts on a finger only when its load's centroid is further than this from axis l (0: the paper)."""
    offset_estimate: Literal["centroid", "max_row"] = "centroid"
    """Offset move distance: the load's row centroid, or the paper's row of the largest force."""
    uneven_distance_m: float = 0.003
    """Length of the uneven-distribution move (the paper gives its direction only): about the fruit's
    offset when it fires at first contact in the standard scene (a longer move overshoots)."""
    finger_angles_deg: tuple[float, float, float] = FINGER_ANGLES_DEG
    """Fingers 1-3 about the tool z axis from tool +x."""
    min_force_n: float = 0.0
    """Check only frames with F_eq at least this (0: every frame, as the paper)."""
    frames: int = 3
    """Consecutive frames a criterion must fire on before it counts (1: the paper)."""
    balanced: bool = True
    """eq. 2 over the finger loads divided by their centred-grasp shares (false: raw SF^k, the paper)."""
    share_min: float = 0.25
    """Load-share uneven check: fires when min n_k < share_min * max n_k (0: off, the paper)."""
    yield_closure_m: float = 0.002
    """Uneven fires once the pads closed this far since the first touch with F_eq under ``yield_force_n`` (0: off)."""
    yield_force_n: float = 0.5
    """F_eq under which the closing pads push the fruit rather than squeeze it (N)."""
    touch_n: float = 0.3
    """A finger touches the fruit once its total force SF^k reaches this (N)."""
    one_sided_m: float = 0.001
    """Uneven fires on the first frame when the pre-close's ``centring`` move (bound to the port) is at
    least this long: the fruit was met on one side that far off the axis."""
    share_load_n: float = 2.0
    """The load-share check needs at least this total force on the most loaded finger (N): a fruit 1-2 mm
    high is first pressed by finger 1 alone, onto its stem's tension, until the others touch."""

    def __post_init__(self) -> None:
        if self.t_crit <= 0 or self.f_crit <= 0 or self.frames < 1 or self.row_pitch_m <= 0:
            raise ValueError("t_crit, f_crit and row_pitch_m must be positive and frames at least 1")
        if self.offset_limit_m < 0 or self.yield_closure_m < 0 or self.touch_n <= 0 or self.yield_force_n <= 0:
            raise ValueError("offset_limit_m and yield_closure_m must not be negative, touch_n and yield_force_n "
                             "must be positive")


@register_leaf("evaluate_criteria")
class EvaluateCriteria(Leaf):
    """Checks eqs. 1 and 2 on every new PPS frame until the grasp is secure.

    Ports:
        secure (inout, optional): read every tick; True (from ``fuzzy_regulate``) ends the checks.
            Written False when the leaf starts, so a secure flag of an earlier grasp never counts.
        force_ref (out, optional): eq. 3: ``f_ref`` while no criterion fires, 0 once one fires.
        criterion (out, optional): ``offset`` or ``uneven`` when one fired, else None.
        reposition (out, optional): the Section 3.3 move, [x, y, z] in the tool frame (m).
        centring (in, optional): ``preshape``'s centring move; at least ``one_sided_m`` long, uneven
            fires on the first frame with it as the reposition (the first touch was one-sided).

    Events: ``criteria`` {fired: offset|uneven, T, dF, F_eq, reposition} when one fires;
    ``criteria`` {fired: null, T, dF, F_eq} once when the grasp became secure.

    Returns:
        RUNNING while the grasp is not secure and no criterion fired (also before the first frame).
        FAILURE when a criterion fired (the tree releases and repositions; the reason is in the
            feedback message).
        SUCCESS once ``secure`` is True: the checks stop (Fig. 10, t_4).

    Failure modes: a dead sensor never fires (the regulator then never gets secure: bound the
    grasp with a ``timeout``).
    """

    Params = EvaluateCriteriaParams
    ports = (
        Port("secure", "inout", bool, "the grasp is secure (checks stop)", required=False),
        Port("force_ref", "out", float, "F_ref by eq. 3: f_ref, or 0 once a criterion fired", required=False),
        Port("criterion", "out", str, "offset or uneven when one fired, else None", required=False),
        Port("reposition", "out", list, "Section 3.3 reposition move [x, y, z], tool frame, m", required=False),
        Port("centring", "in", list, "the pre-close's centring move (tool frame, m)", required=False),
    )
    requires = ("tactile",)

    @classmethod
    def capabilities(cls, params: EvaluateCriteriaParams) -> tuple[str, ...]:
        return ("tactile", "gripper") if params.yield_closure_m > 0 else ("tactile",)

    def bind(self, ctx: Any) -> None:
        self.frames = FrameReader(ctx.driver("tactile"))
        self.gripper = ctx.driver("gripper") if self.params.yield_closure_m > 0 else None
        if self.gripper is not None:
            self._steps_per_m = pad_steps_per_m(self.gripper)
        self._weights = np.asarray(EQ4_WEIGHTS, dtype=float)

    def initialise(self) -> None:
        self.frames.reset()
        self._streak = {"offset": 0, "uneven": 0}
        self._first_touch: int | None = None      # stepper position when the first finger touched
        self._pushed = np.zeros(3)                # finger loads summed over the frames since then
        self._closure = 0.0
        self._last: tuple[np.ndarray, np.ndarray, float] | None = None
        self.write("secure", False)
        self.write("force_ref", self.params.f_ref)
        self.write("criterion", None)
        centring = np.asarray(self.read("centring", None) or np.zeros(3), dtype=float).reshape(3)
        self._one_sided = centring if float(np.linalg.norm(centring)) >= self.params.one_sided_m else None

    def update(self) -> Status:
        if self.read("secure", False):
            return self._secured()
        frame = self.frames.fresh()
        if frame is None:
            return Status.RUNNING
        moments = offset_moments(frame.data)
        f_eq = equivalent_force(frame.data)
        self._totals = finger_totals(frame.data)
        diffs = self._differences(frame.data)
        self._last = (moments, diffs, f_eq)
        if self._one_sided is not None:
            return self._fire("uneven", frame.data, moments, diffs, f_eq, move=self._one_sided.tolist())
        fired = self._fired(moments, diffs, f_eq, frame.data)
        if fired is None:
            self.write("force_ref", self.params.f_ref)
            return Status.RUNNING
        return self._fire(fired, frame.data, moments, diffs, f_eq)

    # -- small steps ---------------------------------------------------------------------------
    def _fired(self, moments: np.ndarray, diffs: np.ndarray, f_eq: float, data: np.ndarray) -> str | None:
        """Which criterion fires on this frame (after the gate and the consecutive-frame rule)."""
        gated = f_eq < self.params.min_force_n
        self._closure = self._yield_closure(f_eq)
        pushed = self._closure >= self.params.yield_closure_m > 0
        now = {"offset": not gated and self._offset_fires(moments, data),
               "uneven": not gated and (float(diffs.max()) > self.params.f_crit or self._share_fires() or pushed)}
        for name, firing in now.items():
            self._streak[name] = self._streak[name] + 1 if firing else 0
        for name in ("offset", "uneven"):
            if self._streak[name] >= self.params.frames:
                return name
        return None

    def _offset_fires(self, moments: np.ndarray, data: np.ndarray) -> bool:
        """eq. 1 on some finger whose load also sits further than ``offset_limit_m`` from axis l."""
        over = np.abs(moments) > self.params.t_crit
        if self.params.offset_limit_m > 0 and over.any():
            over &= np.abs(load_centroids(data, self.params.row_pitch_m)) > self.params.offset_limit_m
        return bool(over.any())

    def _yield_closure(self, f_eq: float) -> float:
        """How far the pads closed (m) since the first finger touched, while F_eq stayed under yield_force_n."""
        if self.gripper is None:
            return 0.0
        if self._first_touch is None:
            if float(self._totals.max()) < self.params.touch_n:
                return 0.0
            self._first_touch = self.gripper.position_steps()
        self._pushed += self._totals
        if f_eq >= self.params.yield_force_n:
            return 0.0
        return (self.gripper.position_steps() - self._first_touch) / self._steps_per_m

    def _differences(self, data: np.ndarray) -> np.ndarray:
        """dF^k of eq. 2, over raw or balanced finger loads (see the module docstring)."""
        if not self.params.balanced:
            return uneven_differences(data)
        balanced = self._totals * self._weights.mean() / self._weights
        return np.abs(balanced - np.roll(balanced, -1))

    def _share_fires(self) -> bool:
        """The load-share form of eq. 2 (see the module docstring); False when switched off."""
        prm = self.params
        if prm.share_min <= 0.0 or float(self._totals.max()) < prm.share_load_n:
            return False
        shares = self._totals / self._weights
        return float(shares.min()) < prm.share_min * float(shares.max())

    def _fire(self, fired: str, data: np.ndarray, moments: np.ndarray, diffs: np.ndarray, f_eq: float,
              move: list[float] | None = None) -> Status:
        if move is None:
            move = offset_reposition(data, moments, self.params.row_pitch_m, self.params.offset_estimate) \
                if fired == "offset" else self._uneven_move(data)
        self.write("force_ref", 0.0)
        self.write("criterion", fired)
        self.write("reposition", move)
        self.emit("criteria", fired=fired, T=_rounded(moments), dF=_rounded(diffs), F_eq=round(f_eq, 4),
                  reposition=[round(v, 5) for v in move])
        return self.failed(f"{fired} criterion fired at F_eq {f_eq:.2f} N")

    def _uneven_move(self, data: np.ndarray) -> list[float]:
        """Section 3.3's uneven move: after a push, as far as the fruit was pushed, towards the fingers that
        pushed it (their loads summed over the push); otherwise ``uneven_distance_m`` by this frame."""
        prm = self.params
        if self._closure >= prm.yield_closure_m > 0:
            return uneven_reposition(self._pushed[:, None, None], self._closure, prm.finger_angles_deg)
        return uneven_reposition(data, prm.uneven_distance_m, prm.finger_angles_deg)

    def _secured(self) -> Status:
        moments, diffs, f_eq = self._last if self._last is not None else (np.zeros(3), np.zeros(3), 0.0)
        self.emit("criteria", fired=None, T=_rounded(moments), dF=_rounded(diffs), F_eq=round(f_eq, 4))
        self.feedback_message = "secure: criteria checks stopped"
        return Status.SUCCESS


def _rounded(values: np.ndarray) -> list[float]:
    return [round(float(v), 4) for v in values]
