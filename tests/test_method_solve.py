"""The solver (method/solve.py) on the geometric stand-in world (conftest): closed forms and
metamorphic properties; no answer rather than a number when the pairs cannot give one."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnihoming.method.geometry import pair_polar
from omnihoming.method.match import feature_arrays, match
from omnihoming.method.solve import solve
from omnihoming.scanfile import Feature

from conftest import C0, LANDMARKS, T0, dang, truth, view


def test_crisp_pair_closed_form():
    # P at (3000, 0) from T=(0,0): r_t=3000, θ_t=0; from C=(0,-400): r_c=√(3000²+400²), θ_c=atan2(400,3000)
    r_c = math.hypot(3000, 400)
    th_c = math.degrees(math.atan2(400, 3000))
    l, a = pair_polar(np.array([3000.0]), np.array([r_c]), np.array([0.0]), np.array([th_c]))
    assert_allclose(l, [400.0], atol=1e-9)
    assert_allclose(a, [270.0], atol=1e-9)  # C is straight below T


def test_measured_mode_recovers_exact_geometry():
    sol = solve(view(T0), view(C0), "measured")
    l_true, a_true = truth(T0, C0)
    assert sol.answerable
    assert len(sol.pairs) == len(LANDMARKS)
    assert sol.l_mm == pytest.approx(l_true, abs=1e-6)
    assert sol.alpha_deg == pytest.approx(a_true, abs=1e-6)
    assert sol.home_heading_deg == pytest.approx((a_true + 180.0) % 360.0, abs=1e-6)


def test_every_pair_is_the_true_landmark():
    tgt, cur = view(T0), view(C0)
    ic, it = match(feature_arrays(cur), feature_arrays(tgt))
    for i, j in zip(ic, it):
        assert (cur[i].g, cur[i].i_l) == (tgt[j].g, tgt[j].i_l)


@pytest.mark.parametrize("phi_deg", [37.0, 180.0, 359.0])
def test_rotating_all_bearings_rotates_alpha_and_keeps_l(phi_deg):
    base = solve(view(T0), view(C0), "measured")
    rot = solve(view(T0, rotate_deg=phi_deg), view(C0, rotate_deg=phi_deg), "measured")
    assert rot.l_mm == pytest.approx(base.l_mm, abs=1e-6)
    assert dang(rot.alpha_deg, base.alpha_deg + phi_deg) == pytest.approx(0.0, abs=1e-6)


def test_swapping_target_and_current_turns_alpha_by_180():
    fwd = solve(view(T0), view(C0), "measured")
    back = solve(view(C0), view(T0), "measured")
    assert back.l_mm == pytest.approx(fwd.l_mm, abs=1e-6)
    assert dang(back.alpha_deg, fwd.alpha_deg + 180.0) == pytest.approx(0.0, abs=1e-6)


def test_scaling_ranges_scales_l():
    # Scale the whole world by 1.5 (ranges scale, bearings stay): l scales by 1.5, α stays.
    # The baseline must stay within matching's reach: 0.4 m × 1.5.
    t, c = (0.0, 0.0), (300.0, -250.0)
    base = solve(view(t), view(c), "measured")
    big = solve(view(t, scale=1.5), view(c, scale=1.5), "measured")
    assert big.l_mm == pytest.approx(1.5 * base.l_mm, rel=1e-9)
    assert big.alpha_deg == pytest.approx(base.alpha_deg, abs=1e-6)


@pytest.mark.parametrize("mode", ["measured", "fuzzy", "robust"])
@pytest.mark.parametrize("c", [(500.0, -4.0), (500.0, 4.0), (-3.0, 400.0)])
def test_wrap_around_at_0_and_360(c, mode):
    # α just below 360° / just above 0°: the fused circular mean must not fall to 180°. Crisp
    # inputs are exact; the fuzzy ones have small spreads (≈ 1 mm shift of the COA at most here).
    sol = solve(view(T0), view(c), mode)
    l_true, a_true = truth(T0, c)
    tol_mm, tol_deg = (1e-6, 1e-6) if mode == "measured" else (3.0, 0.3)
    assert sol.l_mm == pytest.approx(l_true, abs=tol_mm)
    assert abs(dang(sol.alpha_deg, a_true)) < tol_deg
    assert 0.0 <= sol.alpha_deg < 360.0


def test_no_matches_is_no_answer_not_a_number():
    cur = view(C0)
    flipped = [Feature(**dict(f.__dict__, g=-f.g)) for f in view(T0)]  # every edge sign reversed
    sol = solve(flipped, cur, "measured")
    assert not sol.answerable
    assert sol.l_mm is None and sol.alpha_deg is None and sol.home_heading_deg is None
    assert "match" in sol.reason
    doc = sol.to_json()
    assert doc["answerable"] is False and doc["l_mm"] is None


def test_empty_scans_are_no_answer():
    sol = solve([], [], "measured")
    assert not sol.answerable and sol.l_mm is None


def test_robust_mode_shrugs_off_a_forced_mismatch_that_moves_the_paper_fusion():
    # The true eight pairs plus one forced wrong pair (current feature 0 with the target feature
    # of another landmark), as the paper's (9, 8): the paper's fusion moves, robust does not.
    tgt, cur = view(T0), view(C0)
    ic, it = match(cur, tgt)
    wrong_t = [j for j in range(len(tgt)) if j != it[list(ic).index(0)]][0]
    pairs = (list(ic) + [0], list(it) + [wrong_t])
    l_true, a_true = truth(T0, C0)
    paper = solve(tgt, cur, "measured", pairs=pairs)
    robust = solve(tgt, cur, "robust", pairs=pairs)
    paper_err = math.hypot(paper.l_mm * math.cos(math.radians(paper.alpha_deg)) - C0[0],
                           paper.l_mm * math.sin(math.radians(paper.alpha_deg)) - C0[1])
    assert paper_err > 50.0
    assert robust.l_mm == pytest.approx(l_true, abs=1.0)
    assert abs(dang(robust.alpha_deg, a_true)) < 0.1
    assert robust.pairs[-1].weight == 0.0  # the mismatch gets no say


def test_robust_reads_the_ranges_with_its_own_bias_gain_and_fuzzy_with_the_papers():
    # r̃'s long side is noise + gain × bias (fuzzify.range_number): robust's inputs carry
    # robust_bias_gain, the fuzzy path's fz_r_bias_gain, on the same pairs at the same turn.
    from omnihoming.method import fuzzify, rotation
    from omnihoming.method.config import DEFAULT
    cfg = DEFAULT.replace(robust_bias_gain=2.0, fz_r_bias_gain=1.5)
    tgt, cur = view(T0), view(C0)
    at0 = rotation.given(0.0)
    fz = solve(tgt, cur, "fuzzy", cfg=cfg, rotation=at0)
    rb = solve(tgt, cur, "robust", cfg=cfg, rotation=at0)
    arrays = feature_arrays(tgt)
    assert [p.target for p in fz.pairs] == [p.target for p in rb.pairs]
    assert min(fuzzify.range_bias_mm(arrays["r_mm"], arrays["wc_deg"], cfg)) > 1.0  # a bias to see
    for pf, pr in zip(fz.pairs, rb.pairs):
        bias = float(fuzzify.range_bias_mm(arrays["r_mm"][pf.target], arrays["wc_deg"][pf.target], cfg))
        m_f, a_f, b_f = pf.inputs["r_t"]
        m_r, a_r, b_r = pr.inputs["r_t"]
        assert (m_r, a_r) == (m_f, a_f)
        assert b_r - b_f == pytest.approx((2.0 - 1.5) * bias, abs=2e-4)  # the JSON rounds to 4 places
