"""The fuzzy P controller against scikit-fuzzy's low-level API, and eq. 4."""

import math

import numpy as np
import pytest

from harvest_bt.behaviours.regulate.fuzzy import IN_CENTRES, OUT_CENTRES, FuzzyPController, triangle_feet
from harvest_bt.behaviours.regulate.pps_forces import equivalent_force, offset_moments, uneven_differences

skfuzzy = pytest.importorskip("skfuzzy")


def skfuzzy_reference(error: float) -> float:
    """Product implication, sum aggregation and centroid, done with skfuzzy on a fine grid."""
    y = np.linspace(-1.0, 1.0, 1801)          # knots at multiples of 1/3 fall on the grid: exact centroid
    e_n = float(np.clip(0.3 * error, -1.0, 1.0))
    x = np.linspace(-1.0, 1.0, 2001)
    half = OUT_CENTRES[1] - OUT_CENTRES[0]
    aggregated = np.zeros_like(y)
    for (a, b, c), centre in zip(triangle_feet(IN_CENTRES), OUT_CENTRES):
        w = skfuzzy.interp_membership(x, skfuzzy.trimf(x, [a, b, c]), e_n)
        aggregated += w * skfuzzy.trimf(y, [centre - half, centre, centre + half])
    return 200.0 * skfuzzy.defuzz(y, aggregated, "centroid")


@pytest.mark.parametrize("error", np.linspace(-5.0, 5.0, 41))
def test_matches_skfuzzy(error):
    assert FuzzyPController()(error) == pytest.approx(skfuzzy_reference(error), abs=1e-6)


def test_known_points_and_saturation():
    ctl = FuzzyPController()
    assert ctl(0.0) == 0.0
    assert ctl(1.0) == pytest.approx(88.889, abs=1e-3)
    assert ctl(100.0) == pytest.approx(1600.0 / 9.0)          # COG of the clipped end set: 0.889 * 200
    assert ctl(-2.0) == pytest.approx(-ctl(2.0))
    outputs = [ctl(e) for e in np.linspace(-3.3, 3.3, 133)]    # |g_in e| < 1: strictly increasing
    assert all(b > a for a, b in zip(outputs, outputs[1:]))


def test_parameters_change_the_map():
    assert FuzzyPController(g_out=100.0)(1.0) == pytest.approx(FuzzyPController()(1.0) / 2.0)
    assert FuzzyPController(g_in=0.6)(1.0) == pytest.approx(FuzzyPController()(2.0))
    with pytest.raises(ValueError, match="identity rules"):
        FuzzyPController(out_centres=(-1.0, 0.0, 1.0))


def test_equivalent_force_eq4():
    frame = np.zeros((3, 6, 4))
    frame[0] += 1.0 / 24.0 * 6.0
    frame[1] += 1.0 / 24.0 * 4.0
    frame[2] += 1.0 / 24.0 * 2.0
    a = math.cos(math.radians(45.0))
    assert equivalent_force(frame) == pytest.approx((6.0 + 4.0 * a + 2.0 * a) / (1.0 + 2.0 * a))
    assert uneven_differences(frame) == pytest.approx([2.0, 2.0, 4.0])


def test_signed_offset_moment():
    frame = np.zeros((3, 6, 4))
    frame[0, 0, :] = 0.5          # 2 N on row 1 (fingertip): lever -3
    frame[1, 5, :] = 0.25         # 1 N on row 6 (palm): lever +3
    frame[2, 2:4, :] = 0.25       # centred on axis l: cancels
    assert offset_moments(frame) == pytest.approx([-6.0, 3.0, 0.0])
