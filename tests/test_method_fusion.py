"""Fusion (method/fusion.py): the paper's weights and circular mean in closed form (§3.4), undefined
bearings, and the robust fusion's indifference to an outlier."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnihoming.method import fusion

from conftest import dang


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


def test_pair_covariance_with_correlated_ranges_closed_form():
    # Ranges only (bearing σ 0, no floor), σ_rt = σ_rc = σ: the vector r_t·u(θ_t) − r_c·u(θ_c) errs
    # by e_t·u(θ_t) − e_c·u(θ_c), so with corr(e_t, e_c) = ρ:
    #   same direction (θ_c = θ_t = 0): var_x = σ²(1 + 1 − 2ρ), var_y = 0;
    #   opposite (θ_c = 180°):            var_x = σ²(1 + 1 + 2ρ);
    #   θ_c = 90°: Jacobians (1, 0) and −(0, 1), cov = σ²·[[1, −ρ], [−ρ, 1]].
    s, rho = 40.0, 0.6
    one = np.ones(3)
    cov = fusion.pair_covariances(2000.0 * one, 1500.0 * one, np.zeros(3), np.array([0.0, 180.0, 90.0]),
                                  (s * one, s * one, 0 * one, 0 * one), range_corr=rho)
    assert_allclose(cov[0], [[s * s * (2 - 2 * rho), 0.0], [0.0, 0.0]], atol=1e-6)
    assert_allclose(cov[1], [[s * s * (2 + 2 * rho), 0.0], [0.0, 0.0]], atol=1e-6)
    assert_allclose(cov[2], s * s * np.array([[1.0, -rho], [-rho, 1.0]]), atol=1e-6)
    # ρ = 0 is the independent case the paper's pairs were fused with
    indep = fusion.pair_covariances(2000.0 * one, 1500.0 * one, np.zeros(3), np.array([0.0, 180.0, 90.0]),
                                    (s * one, s * one, 0 * one, 0 * one))
    assert_allclose(indep[:, 0, 0], [2 * s * s, 2 * s * s, s * s])


def test_pair_covariance_matches_monte_carlo_of_correlated_inputs():
    # Draw (e_rt, e_rc) with correlation ρ and independent bearing errors, push them through
    # eq. 2.1 exactly, and compare the sample covariance of the vectors with the linearised one.
    rng = np.random.default_rng(7)
    r_t, r_c, th_t, th_c = 2500.0, 1800.0, 30.0, 52.0
    s_rt, s_rc, s_tt, s_tc, rho = 50.0, 40.0, 0.05, 0.08, 0.6
    n = 200_000
    z1, z2 = rng.standard_normal(n), rng.standard_normal(n)
    e_rt = s_rt * z1
    e_rc = s_rc * (rho * z1 + math.sqrt(1 - rho * rho) * z2)
    a_t = np.radians(th_t + s_tt * rng.standard_normal(n))
    a_c = np.radians(th_c + s_tc * rng.standard_normal(n))
    v = np.stack([(r_t + e_rt) * np.cos(a_t) - (r_c + e_rc) * np.cos(a_c),
                  (r_t + e_rt) * np.sin(a_t) - (r_c + e_rc) * np.sin(a_c)], axis=1)
    cov = fusion.pair_covariances(np.array([r_t]), np.array([r_c]), np.array([th_t]), np.array([th_c]),
                                  tuple(np.array([x]) for x in (s_rt, s_rc, s_tt, s_tc)), range_corr=rho)[0]
    # a sample covariance of 2·10⁵ draws is good to ~0.5 % (σ² · √(2/n)); the linearisation's own
    # error at these σ is far below that
    assert_allclose(np.cov(v.T), cov, rtol=0.02, atol=0.02 * cov[0, 0])
