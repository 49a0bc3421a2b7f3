"""The homing core on a small geometric stand-in world: closed forms and metamorphic properties.

The stand-in: point landmarks with fixed attributes (gradient sign and size, side intensities),
seen exactly from two places, so eq. 2.1 holds exactly and the crisp answer is the truth.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnihoming.method import fusion
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import pair_polar, wrap180
from omnihoming.method.match import feature_arrays, match
from omnihoming.method.solve import solve
from omnihoming.scanfile import Feature

# Landmarks: (x_mm, y_mm, g, i_l, i_r); gradients and intensities distinct enough to match.
LANDMARKS = [
    (3000, 500, 1.5, -0.8, 0.9), (2500, 2600, -1.2, 0.7, -0.6), (-400, 3100, 2.0, -1.1, 1.3),
    (-2800, 1500, -1.8, 1.0, -1.2), (-3000, -1200, 1.1, -0.2, 0.8), (-900, -2900, -1.4, 0.9, -0.4),
    (1600, -2700, 1.7, -1.3, 0.2), (3300, -1400, -1.0, 0.3, -0.9),
]


def view(pos_mm, landmarks=LANDMARKS, rotate_deg=0.0, scale=1.0):
    """Features of the landmarks seen from pos_mm (exact geometry), sorted by bearing.

    Exact ranges: no nearest-echo shortfall, so the constant-range region is the whole turn
    (w_c = 360°), which makes the fuzzification's expected range bias negligible.
    """
    x0, y0 = pos_mm
    raw = []
    for x, y, g, il, ir in landmarks:
        dx, dy = x * scale - x0 * scale, y * scale - y0 * scale
        raw.append(((math.degrees(math.atan2(dy, dx)) + rotate_deg) % 360.0, math.hypot(dx, dy), g, il, ir))
    raw.sort()
    out = []
    for k, (th, r, g, il, ir) in enumerate(raw):
        prev = raw[k - 1][0]
        nxt = raw[(k + 1) % len(raw)][0]
        out.append(Feature(theta_deg=th, r_mm=r, g=g, i_l=il, i_r=ir, wc_deg=360.0, wm_deg=0.0,
                           wsl_deg=(th - prev) % 360.0, wsr_deg=(nxt - th) % 360.0))
    return out


def truth(t, c):
    dx, dy = c[0] - t[0], c[1] - t[1]
    return math.hypot(dx, dy), math.degrees(math.atan2(dy, dx)) % 360.0


def dang(a, b):
    return wrap180(a - b)


T0, C0 = (0.0, 0.0), (-290.0, -600.0)  # |C − T| = 666.4 mm, α = 244.2° (the paper's 67 cm, 244°)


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


# --- matching, the five steps (§2.4) ---------------------------------------------------------------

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


# --- fusion closed forms (§3.4) --------------------------------------------------------------------

def test_paper_weights_closed_form():
    # (3.7): r_c + r_t = 6000 mm ≥ K_r' = 3000 → K_r = 0.5; 2000 < K_r' → 1.
    # (3.8): |Δθ| = 0 → (0 + 20)/40 = 0.5; 10 → 0.75; 25 ≥ 20 → 1.
    w = fusion.paper_weights(np.array([3000.0, 1000.0, 1000.0, 1000.0]),
                             np.array([3000.0, 1000.0, 1000.0, 1000.0]),
                             np.array([0.0, 0.0, 0.0, 355.0]), np.array([0.0, 10.0, 25.0, 5.0]))
    assert_allclose(w, [0.5 * 0.5, 0.75, 1.0, 0.75])


def test_circular_mean_of_359_and_1_is_0():
    a, R = fusion.circular_mean_deg(np.array([359.0, 1.0]), np.array([1.0, 1.0]))
    assert abs(dang(a, 0.0)) < 1e-9
    assert R == pytest.approx(math.cos(math.radians(1.0)))


def test_fuse_paper_skips_undefined_bearings_and_reports_none_when_all_are():
    ans = fusion.fuse_paper([100.0, 300.0], [10.0, np.nan], [1.0, 1.0])
    assert ans["l_mm"] == pytest.approx(200.0) and ans["alpha_deg"] == pytest.approx(10.0)
    none = fusion.fuse_paper([100.0], [np.nan], [1.0])
    assert not none["answerable"] and none["l_mm"] is None and "bearing" in none["reason"]


def test_robust_fusion_ignores_a_79cm_outlier():
    # Four pairs agree on (−290, −600) within 5 mm; one is 790 mm off (like the paper's (9, 8)).
    v = np.array([[-290.0, -600.0], [-295.0, -598.0], [-286.0, -603.0], [-291.0, -596.0],
                  [-290.0 - 790.0 * 0.44, -600.0 - 790.0 * 0.9]])
    cov = np.repeat(np.eye(2)[None] * 25.0, 5, axis=0)
    ans, w = fusion.fuse_robust(v, cov)
    assert w[4] == 0.0
    assert_allclose([ans["l_mm"] * math.cos(math.radians(ans["alpha_deg"])),
                     ans["l_mm"] * math.sin(math.radians(ans["alpha_deg"]))],
                    v[:4].mean(axis=0), atol=1.0)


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
