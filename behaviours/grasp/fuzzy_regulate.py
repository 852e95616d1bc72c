"""``fuzzy_regulate``: the strawberry paper's low-level fuzzy P force loop (Algorithm 1's FUZZYCONTROL).

Reference: seeds/000_55cf54c4477cfe0b.txt, section 3.4 (Table III, Fig. 7), eq. 4, section 4
(Fig. 10: secure once the steady-state error stays within +-3 %). ALGORITHMS.md section 1.

Reading of the formulas:

* ``F_eq`` (eq. 4) is the weighted mean of the finger totals of the newest PPS frame,
  ``(a1 SF^1 + a2 SF^2 + a3 SF^3) / (a1 + a2 + a3)``, ``a1 = 1``, ``a2 = a3 = cos 45 deg``
  (``harvest_bt.behaviours.regulate.pps_forces.equivalent_force``);
* ``e = F_ref - F_eq``; ``d_phi = FuzzyPController(e)``: 7 triangular input sets on
  ``clip(g_in e, -1, 1)``, identity rules, product implication, sum aggregation, centre of gravity,
  times ``g_out``; ``d_phi`` is a *relative* stepper move, positive closes
  (``harvest_bt.behaviours.regulate.fuzzy``, checked against scikit-fuzzy in tests/sim);
* one command per PPS frame: the stepper's moves are relative to where it is now, so acting twice
  on the same measurement would double the step. A tick without a new frame commands nothing;
* secure: ``|e| <= tolerance * F_ref`` on every frame for ``hold_s`` seconds of the runtime's clock.

Fingers that close for ``contact_timeout_s`` with none of them touching hold nothing (the fruit
escaped them): FAILURE with that reason, instead of regulating for ever.

Damage limit: the gripper's ``max_force_n`` (Table II, 10 N) less ``margin_n`` caps F_ref, and no
closing step is ever commanded while F_eq is at or above that cap. The margin (2 N) covers the
motor's momentum after a command and the PPS reading low at high loads: regulating to a 9 N cap
in the sim, the fruit's true grip force passed 10 N while F_eq read 8.8 N (the foam spreads part
of the load beyond the taxels); with the 8 N cap it stays below 10 N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from py_trees.common import Status

from harvest_bt.behaviours.grasp.tactile import FrameReader
from harvest_bt.behaviours.regulate.fuzzy import IN_CENTRES, OUT_CENTRES, FuzzyPController
from harvest_bt.behaviours.regulate.pps_forces import equivalent_force, finger_totals
from harvest_bt.leaf import Leaf, Port
from harvest_bt.registry import register_leaf


@dataclass(frozen=True)
class FuzzyRegulateParams:
    f_ref: float = 6.0
    """Reference equivalent force (N) when the ``force_ref`` port is unbound or unset (paper: 6 N)."""
    g_in: float = 0.3
    """Input gain on the force error (1/N)."""
    g_out: float = 200.0
    """Output gain: motor steps per unit of normalised output."""
    in_centres: tuple[float, ...] = IN_CENTRES
    """Centres of the triangular input sets NVL..PVL (denser around zero)."""
    out_centres: tuple[float, ...] = OUT_CENTRES
    """Centres of the evenly spaced output sets on [-1, 1]."""
    tolerance: float = 0.03
    """Secure band: |F_ref - F_eq| within this fraction of F_ref."""
    hold_s: float = 0.5
    """How long the error must stay in the band before the grasp is secure (runtime clock)."""
    finish_when_secure: bool = True
    """SUCCESS once secure; false keeps regulating (RUNNING) to hold the force during detachment."""
    margin_n: float = 2.0
    """F_ref is capped, and closing stops, this far below the gripper's max_force_n (N)."""

    touch_n: float = 0.25
    """A finger whose total (SF^k) reaches this touches something (five times the PPS noise of a
    finger's 24 taxels)."""
    contact_timeout_s: float = 4.0
    """Closing this long with no finger touching means the fruit is not between the fingers (it
    escaped them, or was never there): FAILURE rather than regulating for ever."""

    def __post_init__(self) -> None:
        if self.f_ref < 0 or self.tolerance <= 0 or self.hold_s < 0 or self.margin_n < 0 or self.touch_n < 0 \
                or self.contact_timeout_s <= 0:
            raise ValueError("f_ref, hold_s and margin_n must not be negative and tolerance must be positive")


@register_leaf("fuzzy_regulate")
class FuzzyRegulate(Leaf):
    """Regulates F_eq (eq. 4) to F_ref with the paper's fuzzy P controller, one step per PPS frame.

    Ports:
        force_ref (in, optional): F_ref in newtons, e.g. written by ``evaluate_criteria`` (6 N, or 0
            when a criterion fired: eq. 3); unset or unbound: the ``f_ref`` parameter.
        secure (out, optional): True once the grasp is secure; False while regulating.
        f_eq (out, optional): the latest F_eq (N).

    Events: ``force`` {F_eq, F_ref, d_phi} on every tick (d_phi 0 on a tick without a new frame).

    Returns:
        RUNNING while regulating (also before the first PPS frame, and while F_ref is 0).
        FAILURE when the fingers closed for ``contact_timeout_s`` without touching anything.
        SUCCESS once the error stayed within ``tolerance`` of F_ref for ``hold_s`` (secure), when
            ``finish_when_secure``; otherwise it keeps RUNNING and only ``secure`` says so.
        Never FAILURE: a grasp that cannot be regulated is the criteria's or a timeout's business.
        On any termination (success or halt) the motor is stopped where it is (the lead screw holds
        the grip); a halted loop also writes ``secure`` False.

    Failure modes: no PPS frame ever arrives (stays RUNNING with F_eq 0 and no command, so a broken
    sensor never closes the grip blind); a fruit smaller than the travel (the motor stops at its end).
    """

    Params = FuzzyRegulateParams
    ports = (
        Port("force_ref", "in", float, "reference equivalent force F_ref (N)", required=False),
        Port("secure", "out", bool, "True once the error stayed within the band for hold_s", required=False),
        Port("f_eq", "out", float, "the latest equivalent force F_eq (N)", required=False),
    )
    requires = ("gripper", "tactile")

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        prm = self.params
        self.controller = FuzzyPController(prm.g_in, prm.g_out, prm.in_centres, prm.out_centres)
        self._active = False

    def bind(self, ctx: Any) -> None:
        self.gripper = ctx.driver("gripper")
        self.frames = FrameReader(ctx.driver("tactile"))
        self.limit_n = float(self.gripper.max_force_n) - self.params.margin_n

    def initialise(self) -> None:
        self.frames.reset()
        self._active = True
        self._band_since: float | None = None
        self.f_eq = 0.0
        self._last_touch = self.now
        self.write("secure", False)

    def update(self) -> Status:
        f_ref = self._reference()
        frame = self.frames.fresh()
        d_phi = 0.0
        if frame is not None:
            self.f_eq = equivalent_force(frame.data)
            if float(finger_totals(frame.data).max()) >= self.params.touch_n:
                self._last_touch = self.now
            d_phi = self._command(f_ref - self.f_eq)
            self._track_band(f_ref)
        if f_ref > 0.0 and self.now - self._last_touch >= self.params.contact_timeout_s - 1e-9:
            return self.failed(f"closed for {self.params.contact_timeout_s:g} s without touching: no fruit "
                               "between the fingers")
        secure = self._band_since is not None and self.now - self._band_since >= self.params.hold_s - 1e-9
        self.emit("force", F_eq=round(self.f_eq, 4), F_ref=f_ref, d_phi=round(d_phi, 3))
        self.write("f_eq", self.f_eq)
        self.write("secure", secure)
        if secure and self.params.finish_when_secure:
            self.feedback_message = f"secure at F_eq {self.f_eq:.2f} N"
            return Status.SUCCESS
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if not self._active:
            return
        self._active = False
        self.gripper.stop()
        if new_status != Status.SUCCESS:
            self.write("secure", False)

    # -- small steps ---------------------------------------------------------------------------

    def _reference(self) -> float:
        """F_ref from the port (eq. 3's decision) or the parameter, capped below the damage limit."""
        value = self.read("force_ref", None)
        f_ref = self.params.f_ref if value is None else float(value)
        return max(0.0, min(f_ref, self.limit_n))

    def _command(self, error: float) -> float:
        """The fuzzy step for this frame; never a closing step at or above the force cap."""
        d_phi = self.controller(error)
        if d_phi > 0.0 and self.f_eq >= self.limit_n:
            d_phi = 0.0
        self.gripper.move_steps(int(round(d_phi)))
        return d_phi

    def _track_band(self, f_ref: float) -> None:
        inside = f_ref > 0.0 and abs(f_ref - self.f_eq) <= self.params.tolerance * f_ref
        if not inside:
            self._band_since = None
        elif self._band_since is None:
            self._band_since = self.now
