"""Exactness of the cuts against the brute-force extension-principle oracle, and their witnesses.

"Exact" (docs/ENGINEERING-NOTES.md, "Fuzzy arithmetic") means: both ends attained by points of
the box (checked with ``oracle.cut_points``), nothing in the box beyond them (the oracle's grid
points never fall outside), cuts nested (test_method_fuzzy_cuts). The goal figure: every cut
within 0.5 % of its width of the oracle.
"""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
import pytest

from omnihoming.evaluation import oracle
from omnihoming.method import fuzzy
from omnihoming.method.geometry import wrap180

GOAL_FRAC = 0.005  # the project's exactness goal: every cut within 0.5 % of its width


def bearing_and_l(points):
    """l and bearing (degrees) at points (..., 4) = (r_t, r_c, θ_t, θ_c)."""
    rt, rc, tt, tc = (points[..., i] for i in range(4))
    vx = rt * np.cos(np.radians(tt)) - rc * np.cos(np.radians(tc))
    vy = rt * np.sin(np.radians(tt)) - rc * np.sin(np.radians(tc))
    return np.hypot(vx, vy), np.degrees(np.arctan2(vy, vx))




def in_box(points, args, levels):
    """Whether each point (P, K, 4) lies in its level's box (ranges clipped at 0, bearings mod 360)."""
    ok = np.ones(points.shape[:2], dtype=bool)
    for i, tri in enumerate(args):
        lo, hi = fuzzy.tri_cut(tri, levels)
        if i < 2:
            lo, hi = np.maximum(lo, 0), np.maximum(hi, 0)
            x = points[..., i]
            ok &= (x >= lo - 1e-9 * (1 + hi)) & (x <= hi + 1e-9 * (1 + hi))
        else:
            off = (points[..., i] - lo) % 360.0
            ok &= (off <= hi - lo + 1e-9) | (off >= 360.0 - 1e-9)
    return ok


def check_against_oracle(args, levels):
    lv = np.asarray(levels, float)
    lo, hi = fuzzy.l_cuts(*args, lv)
    alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
    o = oracle.sup_min_oracle(*args, lv)
    w = hi - lo
    tol = 1e-9 * (1.0 + hi)
    # nothing in the box beyond our ends
    assert np.all(o["l_lo"] >= lo - tol) and np.all(o["l_hi"] <= hi + tol)
    # and the oracle reaches our ends to within 0.5 % of the width
    assert np.all(np.abs(o["l_lo"] - lo) <= GOAL_FRAC * w + tol)
    assert np.all(np.abs(o["l_hi"] - hi) <= GOAL_FRAC * w + tol)
    # bearings, where the l-cut is clear of 0 (there a grid lifts bearings unambiguously)
    clear = d & o["defined"] & (o["l_lo"] > 0.01 * (o["l_hi"] - o["l_lo"]))
    aw = ahi - alo
    assert np.all((o["alpha_lo"] >= alo - 1e-9)[clear]) and np.all((o["alpha_hi"] <= ahi + 1e-9)[clear])
    assert np.all((np.abs(o["alpha_lo"] - alo) <= GOAL_FRAC * aw + 1e-9)[clear])
    assert np.all((np.abs(o["alpha_hi"] - ahi) <= GOAL_FRAC * aw + 1e-9)[clear])
    # where the oracle finds l = 0 clearly inside the box, we call the bearing undefined too
    assert not np.any(d & (o["l_lo"] <= 1e-9 * (1.0 + hi)))
    return clear


@st.composite
def fuzzy_pair(draw):
    r_t = draw(st.floats(100.0, 6000.0))
    ratio = draw(st.floats(0.5, 1.5))
    t_t = draw(st.floats(0.0, 360.0, exclude_max=True))
    d_theta = draw(st.floats(-40.0, 40.0))
    sp = st.floats(0.0, 1.0)
    r_c = r_t * ratio
    tri = lambda m, scale: (m, draw(sp) * scale, draw(sp) * scale)  # noqa: E731
    return [np.array([tri(r_t, 0.3 * r_t)]), np.array([tri(r_c, 0.3 * r_c)]),
            np.array([tri(t_t, 10.0)]), np.array([tri(t_t + d_theta, 10.0)])]


@pytest.mark.slow
@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(fuzzy_pair())
def test_random_boxes_agree_with_the_sup_min_oracle(args):
    check_against_oracle(args, [0.0, 0.5])


@pytest.mark.slow
def test_field_notes_cases_agree_with_the_oracle():
    sep = [np.array([t], float) for t in ((5, .5, .5), (4, .4, .4), (30, 5, 5), (40, 5, 5))]
    near = [np.array([t], float) for t in ((5, .5, .5), (5.2, .5, .5), (30, 5, 5), (31, 5, 5))]
    clear = check_against_oracle(sep, [0.0, 0.25, 0.5, 0.75])
    assert clear.all()  # the separated case's bearing was really compared
    check_against_oracle(near, [0.0, 0.5])


def test_every_cut_end_is_attained_by_a_point_of_the_box():
    rng = np.random.default_rng(21)
    args = oracle.random_pairs(90, rng)
    lv = np.linspace(0.0, 1.0, 6)
    pts = oracle.cut_points(*args, lv)
    lo, hi = fuzzy.l_cuts(*args, lv)
    alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
    for key in pts:
        assert in_box(pts[key], args, lv).all(), key
    assert_allclose(bearing_and_l(pts["l_lo"])[0], lo, rtol=1e-9, atol=1e-6)
    assert_allclose(bearing_and_l(pts["l_hi"])[0], hi, rtol=1e-9, atol=1e-6)
    assert d.any() and (~d).any()  # the set exercises both kinds of level
    for key, end in (("alpha_lo", alo), ("alpha_hi", ahi)):
        assert_allclose(wrap180(bearing_and_l(pts[key])[1] - end)[d], 0.0, atol=1e-7)


@pytest.mark.slow
def test_exactness_report_meets_the_goal():
    rep = oracle.exactness_report(24, np.random.default_rng(8))
    assert rep["pairs"] == 24 and rep["l_cuts"] == 24 * 4
    assert rep["alpha_cuts"] > 0
    assert rep["l_worst_gap_frac"] <= GOAL_FRAC
    assert rep["alpha_worst_gap_frac"] <= GOAL_FRAC
    assert rep["l_beyond_oracle"] == 0 and rep["alpha_beyond_oracle"] == 0
    assert rep["defined_disagree"] == 0


@pytest.mark.slow
def test_very_wide_bearing_cuts_are_followed_past_180_degrees_from_the_core():
    # With bearing spreads of tens of degrees and ranges of ±50 %, a bearing cut that excludes l = 0
    # can still reach beyond ±180° of the core bearing (the set of v curls around the origin).
    # A single unwrap around α₀ then folds it; alpha_cuts follows such cuts level by level from the
    # core.  The oracle lifts by continuity on its grid, independently of that rule.
    rng = np.random.default_rng(0)
    P = 4000
    rt = rng.uniform(1, 10, P)
    rc = rt * rng.uniform(0.3, 1.7, P)
    tt = rng.uniform(0, 360, P)
    tc = tt + rng.uniform(-90, 90, P)
    tri = lambda m, s: np.stack([m, rng.uniform(0, 1, P) * s, rng.uniform(0, 1, P) * s], 1)  # noqa: E731
    args = [tri(rt, 0.5 * rt), tri(rc, 0.5 * rc), tri(tt, 80.0), tri(tc, 80.0)]
    lv = np.linspace(0.0, 1.0, 21)
    alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
    llo, lhi = fuzzy.l_cuts(*args, lv)
    a0 = alo[:, -1:]
    # l clear of 0 (by 5 % of its width), so a grid lifts the oracle's bearings unambiguously
    past = d & ((ahi - a0 > 180.0) | (a0 - alo > 180.0)) & (llo > 0.05 * (lhi - llo))
    picked = np.where(past.any(axis=1))[0][:8]
    assert len(picked) == 8  # the generator does reach such cuts
    for i in picked:
        k = np.where(past[i])[0][:2]
        sub = [a[i:i + 1] for a in args]
        o = oracle.sup_min_oracle(*sub, lv[k])
        w = ahi[i, k] - alo[i, k]
        assert np.all(w > 180.0)
        assert np.all(np.abs(o["alpha_lo"][0] - alo[i, k]) <= GOAL_FRAC * w)
        assert np.all(np.abs(o["alpha_hi"][0] - ahi[i, k]) <= GOAL_FRAC * w)


def test_core_distance_bound_covers_every_point_of_the_box():
    # The single unwrap around α₀ is trusted where |v − v₀| ≤ bound < |v₀| on the whole box; check
    # the bound against random points of random boxes (it must never be exceeded).
    rng = np.random.default_rng(17)
    args = oracle.random_pairs(60, rng)
    lv = np.array([0.0, 0.4, 0.8])
    tris, box = fuzzy.input_boxes(*args, lv)
    bound = fuzzy._core_distance_bound(tris, box)
    core = np.stack([np.maximum(args[0][:, 0], 0), np.maximum(args[1][:, 0], 0), args[2][:, 0], args[3][:, 0]], -1)
    v0 = np.stack(_v(core), -1)[:, None]
    u = rng.uniform(size=(500,) + box.shape[2:] + (4,))
    pts = box[:, 0].transpose(1, 2, 0) + u * (box[:, 1] - box[:, 0]).transpose(1, 2, 0)
    d = np.hypot(*(np.stack(_v(pts), -1) - v0).transpose(3, 0, 1, 2))
    assert np.all(d <= bound[None] * (1 + 1e-12) + 1e-9)
    assert np.any(d > 0.5 * bound[None])  # and it is not absurdly loose


def _v(points):
    rt, rc, tt, tc = (points[..., i] for i in range(4))
    return (rt * np.cos(np.radians(tt)) - rc * np.cos(np.radians(tc)),
            rt * np.sin(np.radians(tt)) - rc * np.sin(np.radians(tc)))


def test_no_point_of_the_support_has_a_value_outside_the_cut_at_its_own_membership():
    # The extension principle read literally: a point x of the inputs' support has membership
    # m(x) = min_i μ_i(x_i), so f(x) must lie in the output's cut at level m(x).  Checked on a 9⁴
    # grid over each pair's support (levels = the grid's memberships, thousands of them).
    args = oracle.random_pairs(9, np.random.default_rng(31))
    for p in range(9):
        tri = [a[p] for a in args]
        axes = [np.linspace(m - a, m + b, 9) for m, a, b in tri]
        mu = [np.clip(np.where(x < m, 1 - (m - x) / max(a, 1e-300), 1 - (x - m) / max(b, 1e-300)), 0, 1)
              for x, (m, a, b) in zip(axes, tri)]
        g = np.meshgrid(*axes, indexing="ij")
        gm = np.minimum.reduce(np.meshgrid(*mu, indexing="ij"))
        pts = np.stack([np.maximum(g[0], 0), np.maximum(g[1], 0), g[2], g[3]], -1).reshape(-1, 4)
        m_x = gm.reshape(-1)
        levels, inv = np.unique(m_x, return_inverse=True)
        sub = [a[p:p + 1] for a in args]
        lo, hi = fuzzy.l_cuts(*sub, levels)
        alo, ahi, d = fuzzy.alpha_cuts(*sub, levels)
        ll, aa = bearing_and_l(pts)
        tol = 1e-9 * (1 + hi[0, inv])
        assert np.all(ll >= lo[0, inv] - tol) and np.all(ll <= hi[0, inv] + tol)
        dd = d[0, inv] & (ahi[0, inv] - alo[0, inv] < 359.0)
        off = (aa - alo[0, inv]) % 360.0
        assert np.all((off <= ahi[0, inv] - alo[0, inv] + 1e-7)[dd] | (off >= 360 - 1e-7)[dd])
