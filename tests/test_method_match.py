"""Matching (method/match.py): the paper's five steps one by one, and the consensus check that drops
a mismatched pair."""

import pytest

from omnihoming.method.config import DEFAULT
from omnihoming.method.match import match
from omnihoming.method.solve import solve
from omnihoming.scanfile import Feature

from conftest import C0, LANDMARKS, T0, truth, view


def F(theta, r=3000.0, g=1.0, il=0.0, ir=0.0):
    return Feature(theta_deg=theta, r_mm=r, g=g, i_l=il, i_r=ir, wc_deg=10.0, wm_deg=0.0,
                   wsl_deg=5.0, wsr_deg=5.0)


NOCONS = DEFAULT.replace(match_consensus_tol_mm=0.0)  # the paper's five steps alone


def pairs_of(cur, tgt, cfg=NOCONS):
    ic, it = match(cur, tgt, cfg)
    return sorted(zip(ic.tolist(), it.tolist()))


def test_step1_bearing_window_is_30_deg_inclusive_and_circular():
    assert pairs_of([F(10.0)], [F(40.0)]) == [(0, 0)]  # |Δθ| = 30 ≤ 30
    assert pairs_of([F(10.0)], [F(40.5)]) == []
    assert pairs_of([F(355.0)], [F(20.0)]) == [(0, 0)]  # across 0°: |Δθ| = 25


def test_step1_and_5_range_limits():
    assert pairs_of([F(10.0)], [F(12.0, r=10000.0)]) == []  # r_t < 10 m is strict
    assert pairs_of([F(10.0, r=0.0)], [F(12.0, r=0.0)]) == []  # no echo never matches
    assert pairs_of([F(10.0, r=10000.0)], [F(12.0, r=9990.0)]) == []  # step 5: r_c < 10 m


def test_step2_gradient_difference_and_sign():
    d = NOCONS.match_delta_g
    assert pairs_of([F(10.0, g=1.0)], [F(12.0, g=1.0 + 0.9 * d)]) == [(0, 0)]
    assert pairs_of([F(10.0, g=1.0)], [F(12.0, g=1.0 + 1.1 * d)]) == []
    assert pairs_of([F(10.0, g=0.1)], [F(12.0, g=-0.1)]) == []  # opposite edge sign


def test_step3_range_plus_intensity():
    cfg = NOCONS
    half = cfg.match_epsilon / 2.0
    # |Δr|/scale + |ΔI_l| + |ΔI_r| = 0.9 ε passes, 1.1 ε fails.
    ok = F(12.0, r=3000.0 + 0.9 * half * cfg.match_r_scale_mm, il=0.9 * half)
    bad = F(12.0, r=3000.0 + 1.1 * half * cfg.match_r_scale_mm, il=1.1 * half)
    assert pairs_of([F(10.0)], [ok]) == [(0, 0)]
    assert pairs_of([F(10.0)], [bad]) == []


def test_step4_nearest_bearing_wins_and_one_current_per_target():
    assert pairs_of([F(10.0)], [F(25.0), F(4.0), F(30.0)]) == [(0, 1)]
    # Two current features want target 0; the nearer one (|Δθ| 1 vs 3) keeps it.
    assert pairs_of([F(13.0), F(11.0)], [F(10.0)]) == [(1, 0)]


def test_consensus_drops_a_mismatched_pair():
    # Eight true pairs plus one target feature whose range is 800 mm short: with the paper's steps
    # it is matched (within ε) and pulls the answer; the consensus check drops it.
    tgt, cur = view(T0), view(C0)
    j = 3
    tgt[j] = Feature(**dict(tgt[j].__dict__, r_mm=tgt[j].r_mm - 800.0))
    plain = solve(tgt, cur, "measured", cfg=NOCONS)
    checked = solve(tgt, cur, "measured")
    l_true, _ = truth(T0, C0)
    assert len(plain.pairs) == len(LANDMARKS)
    assert len(checked.pairs) == len(LANDMARKS) - 1
    assert abs(plain.l_mm - l_true) > 20.0
    assert checked.l_mm == pytest.approx(l_true, abs=1e-6)
