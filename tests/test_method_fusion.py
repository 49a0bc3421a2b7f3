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
