"""The strawberry paper's SISO fuzzy proportional force controller, in closed form.

Paper: seeds/000_55cf54c4477cfe0b.txt, section 3.4, Table III and Fig. 7 (ALGORITHMS.md section 1,
TECH_NOTES section 4). The controller maps the force error ``e = F_ref - F_eq`` (newtons) to a
relative stepper position ``d_phi`` (motor steps); positive ``e`` (too little force) closes the grip.

How the design is read:

* input: ``e_n = clip(g_in * e, -1, 1)`` with ``g_in = 0.3``;
* 7 triangular input sets NVL NL NS Z PS PL PVL centred at ``[-1, -0.5, -0.2, 0, 0.2, 0.5, 1]``
  (denser near zero); each triangle's feet are its neighbours' centres and the end sets are
  shoulders, so the sets form a partition of unity;
* 7 evenly spaced triangular output sets on ``[-1, 1]`` (centres ``-1, -2/3, ..., 1``, half-width
  ``1/3``); the universe ``[-1, 1]`` clips the end sets into half-triangles;
* identity rules (NVL -> NVL ... PVL -> PVL), product implication ``w_i * mu_i(y)``, sum
  aggregation, centre-of-gravity defuzzification; output times ``g_out = 200``.

Closed form (exact for product implication and sum aggregation): the aggregated set is
``sum_i w_i mu_i(y)``, so its centre of gravity is ``sum_i w_i A_i m_i / sum_i w_i A_i`` with
``A_i`` and ``m_i`` the area and centroid of output set ``i`` on the universe. The areas and
centroids are computed once in the constructor, so a call is a few multiplications.

Because COG over the clipped end sets puts their centroid at +-0.889, the output saturates at
+-177.8 steps (not +-200) with the paper's gains; that is the paper's design as printed.
"""

from __future__ import annotations

from collections.abc import Sequence

IN_CENTRES: tuple[float, ...] = (-1.0, -0.5, -0.2, 0.0, 0.2, 0.5, 1.0)
"""Input set centres NVL NL NS Z PS PL PVL on the normalised error (paper Fig. 7(a))."""

OUT_CENTRES: tuple[float, ...] = tuple(-1.0 + 2.0 * i / 6.0 for i in range(7))
"""Output set centres, evenly spaced on [-1, 1] (paper section 3.4)."""

LABELS: tuple[str, ...] = ("NVL", "NL", "NS", "Z", "PS", "PL", "PVL")


def triangle_feet(centres: Sequence[float]) -> list[tuple[float, float, float]]:
    """(left foot, peak, right foot) per set: the neighbours' centres; the end sets are shoulders."""
    c = list(centres)
    last = len(c) - 1
    return [(c[max(i - 1, 0)], c[i], c[min(i + 1, last)]) for i in range(len(c))]


def triangle(x: float, a: float, b: float, c: float) -> float:
    """Membership of ``x`` in the triangle with feet ``a``, ``c`` and peak ``b`` (a == b: shoulder)."""
    if x == b:
        return 1.0
    if a < x < b:
        return (x - a) / (b - a)
    if b < x < c:
        return (c - x) / (c - b)
    return 0.0


def clipped_area_centroid(a: float, b: float, c: float, lo: float, hi: float) -> tuple[float, float]:
    """Exact area and centroid of triangle (a, b, c) restricted to the universe [lo, hi]."""
    knots = sorted({lo, hi, *(v for v in (a, b, c) if lo < v < hi)})
    area = moment = 0.0
    for x0, x1 in zip(knots[:-1], knots[1:]):
        m0, m1 = triangle(x0, a, b, c), triangle(x1, a, b, c)
        dx = x1 - x0
        area += 0.5 * (m0 + m1) * dx
        moment += dx * (x0 * (2 * m0 + m1) + x1 * (m0 + 2 * m1)) / 6.0
    return area, moment / area


class FuzzyPController:
    """SISO fuzzy P controller of the strawberry paper (section 3.4), all design values as parameters.

    Args:
        g_in: input gain on the force error (1/N); the scaled error is clipped to [-1, 1].
        g_out: output gain: motor steps per unit of normalised output.
        in_centres: centres of the 7 (or any odd number of) triangular input sets, ascending.
        out_centres: centres of the output sets, ascending, one per input set (identity rules).
        out_half_width: half-width of each output triangle; default the spacing of ``out_centres``.
        universe: the output universe the sets are clipped to before centre of gravity.

    Calling the controller with an error in newtons returns ``d_phi`` in relative motor steps
    (a float; the driver rounds).
    """

    def __init__(self, g_in: float = 0.3, g_out: float = 200.0,
                 in_centres: Sequence[float] = IN_CENTRES, out_centres: Sequence[float] = OUT_CENTRES,
                 out_half_width: float | None = None, universe: tuple[float, float] = (-1.0, 1.0)) -> None:
        if len(in_centres) != len(out_centres):
            raise ValueError(f"identity rules need as many output sets as input sets "
                             f"({len(out_centres)} != {len(in_centres)})")
        if list(in_centres) != sorted(in_centres) or list(out_centres) != sorted(out_centres):
            raise ValueError("set centres must be ascending")
        self.g_in = float(g_in)
        self.g_out = float(g_out)
        self.in_sets = triangle_feet(in_centres)
        half = out_half_width if out_half_width is not None else out_centres[1] - out_centres[0]
        self.out_sets = [(c - half, c, c + half) for c in out_centres]
        lo, hi = universe
        weights = [clipped_area_centroid(a, b, c, lo, hi) for a, b, c in self.out_sets]
        self.out_area = tuple(area for area, _ in weights)
        self.out_centroid = tuple(m for _, m in weights)
        self._rules = tuple(zip(self.in_sets, self.out_area, self.out_centroid))

    def normalise(self, error: float) -> float:
        """The scaled, clipped input ``e_n = clip(g_in * error, -1, 1)``."""
        return min(1.0, max(-1.0, self.g_in * error))

    def firing(self, error: float) -> list[float]:
        """Firing strength of each rule (= membership of ``e_n`` in each input set)."""
        e = self.normalise(error)
        return [triangle(e, *abc) for abc in self.in_sets]

    def __call__(self, error: float) -> float:
        """Relative stepper steps ``d_phi`` for a force error ``F_ref - F_eq`` in newtons."""
        e = self.normalise(error)
        num = den = 0.0
        for (a, b, c), area, centroid in self._rules:
            if e == b:
                w = 1.0
            elif a < e < b:
                w = (e - a) / (b - a)
            elif b < e < c:
                w = (c - e) / (c - b)
            else:
                continue
            num += w * area * centroid
            den += w * area
        return self.g_out * num / den
