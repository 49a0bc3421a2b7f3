"""Exact cuts of the homing vector's components, fuzzy.xy_cuts."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnihoming import fuzzy

LEVELS = np.linspace(0.0, 1.0, 6)


def _tri(m, a, b=None):
    return np.array([[m, a, a if b is None else b]], float)


def _grid_extremes(rt, rc, tt, tc, h, n=801):
    """min/max of v_x, v_y over a dense grid of the level-h box (ranges: both ends suffice, as
    each component is linear in each range; bearings: n points including both ends)."""
    def cut(t):
        m, a, b = t[0]
        return m - (1 - h) * a, m + (1 - h) * b

    (rt0, rt1), (rc0, rc1), (tt0, tt1), (tc0, tc1) = map(cut, (rt, rc, tt, tc))
    rt_ = np.array([max(rt0, 0), rt1])[:, None, None, None]
    rc_ = np.array([max(rc0, 0), rc1])[None, :, None, None]
    tt_ = np.radians(np.linspace(tt0, tt1, n))[None, None, :, None]
    tc_ = np.radians(np.linspace(tc0, tc1, n))[None, None, None, :]
    x = rt_ * np.cos(tt_) - rc_ * np.cos(tc_)
    y = rt_ * np.sin(tt_) - rc_ * np.sin(tc_)
    return x.min(), x.max(), y.min(), y.max()


def test_crisp_inputs_give_the_crisp_components():
    # zero spreads: every cut is the point r_t·u(θ_t) − r_c·u(θ_c) (paper eq. 2.1)
    rt, rc, tt, tc = _tri(2000, 0), _tri(1500, 0), _tri(30, 0), _tri(75, 0)
    x_lo, x_hi, y_lo, y_hi = fuzzy.xy_cuts(rt, rc, tt, tc, LEVELS)
    x = 2000 * np.cos(np.radians(30)) - 1500 * np.cos(np.radians(75))
    y = 2000 * np.sin(np.radians(30)) - 1500 * np.sin(np.radians(75))
    assert_allclose(x_lo, x, atol=1e-9) and assert_allclose(x_hi, x, atol=1e-9)
    assert_allclose(y_lo, y, atol=1e-9) and assert_allclose(y_hi, y, atol=1e-9)


def test_bearing_cut_across_zero_reaches_the_full_range_in_x():
    # θ_t ∈ [−5°, 5°] at level 0 contains 0°, where cos θ = 1: max v_x = r_t,hi − min(r_c cos θ_c)
    rt, rc, tt, tc = _tri(1000, 10), _tri(800, 20), _tri(0, 5), _tri(90, 0)
    x_lo, x_hi, _, _ = fuzzy.xy_cuts(rt, rc, tt, tc, [0.0])
    # r_c cos 90° = 0 for every r_c, so v_x = r_t cos θ_t: max 1010·cos 0, min 990·cos 5°
    assert_allclose(x_hi[0, 0], 1010.0)
    assert_allclose(x_lo[0, 0], 990.0 * np.cos(np.radians(5.0)))


@pytest.mark.parametrize("seed", range(6))
def test_cuts_are_the_exact_range_over_the_box(seed):
    rng = np.random.default_rng(seed)
    rt = _tri(rng.uniform(500, 4000), rng.uniform(0, 300), rng.uniform(0, 300))
    rc = _tri(rng.uniform(500, 4000), rng.uniform(0, 300), rng.uniform(0, 300))
    # bearing centres anywhere (including across 0/90/180/270), spreads up to 40°
    tt = _tri(rng.uniform(-360, 720), rng.uniform(0, 40), rng.uniform(0, 40))
    tc = _tri(rng.uniform(-360, 720), rng.uniform(0, 40), rng.uniform(0, 40))
    x_lo, x_hi, y_lo, y_hi = fuzzy.xy_cuts(rt, rc, tt, tc, LEVELS)
    for k, h in enumerate(LEVELS):
        gx0, gx1, gy0, gy1 = _grid_extremes(rt, rc, tt, tc, h)
        # Nothing in the box beyond our ends; our ends within the grid's resolution of attained
        # values (a grid step of ≤ 0.1° moves r·cos θ by ≤ r·(0.1°)²/2 < 0.01 mm at an extremum).
        for ours, grid, side in ((x_lo[0, k], gx0, -1), (x_hi[0, k], gx1, 1),
                                 (y_lo[0, k], gy0, -1), (y_hi[0, k], gy1, 1)):
            assert side * (ours - grid) >= -1e-9
            assert abs(ours - grid) < 0.05


def test_cuts_are_nested():
    rng = np.random.default_rng(11)
    rt, rc, tt, tc = fuzzy.random_pairs(50, rng)
    x_lo, x_hi, y_lo, y_hi = fuzzy.xy_cuts(rt, rc, tt, tc, LEVELS)
    for lo, hi in ((x_lo, x_hi), (y_lo, y_hi)):
        assert (np.diff(lo, axis=1) >= -1e-9).all() and (np.diff(hi, axis=1) <= 1e-9).all()
        assert (lo <= hi + 1e-9).all()


def test_rotating_bearings_by_90_degrees_rotates_the_components():
    # u(θ + 90°) = (−sin θ, cos θ): v_x' = −v_y and v_y' = v_x, so x' cuts = −(y cuts) reversed.
    rng = np.random.default_rng(3)
    rt, rc, tt, tc = fuzzy.random_pairs(20, rng)
    shift = np.array([90.0, 0.0, 0.0])
    x_lo, x_hi, y_lo, y_hi = fuzzy.xy_cuts(rt, rc, tt, tc, LEVELS)
    rx_lo, rx_hi, ry_lo, ry_hi = fuzzy.xy_cuts(rt, rc, tt + shift, tc + shift, LEVELS)
    assert_allclose(rx_lo, -y_hi, atol=1e-6)
    assert_allclose(rx_hi, -y_lo, atol=1e-6)
    assert_allclose(ry_lo, x_lo, atol=1e-6)
    assert_allclose(ry_hi, x_hi, atol=1e-6)


def test_components_are_unbiased_at_zero_where_the_distance_is_not():
    # The same feature seen from the same place (v = 0) with symmetric uncertainty: by symmetry the
    # centres of area of x̃ and ỹ are 0, while l̃ ≥ 0 puts its centre of area well above 0.
    rt, rc, tt, tc = _tri(2000, 30), _tri(2000, 30), _tri(40, 1), _tri(40, 1)
    x_lo, x_hi, y_lo, y_hi = fuzzy.xy_cuts(rt, rc, tt, tc, LEVELS)
    assert_allclose(fuzzy.coa(LEVELS, x_lo, x_hi), 0.0, atol=1e-9)
    assert_allclose(fuzzy.coa(LEVELS, y_lo, y_hi), 0.0, atol=1e-9)
    l_lo, l_hi = fuzzy.l_cuts(rt, rc, tt, tc, LEVELS)
    assert fuzzy.coa(LEVELS, l_lo, l_hi)[0] > 20.0  # support of l̃ here is [0, ~110] mm
