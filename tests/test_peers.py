"""The peers run beside ours by ``homing bench`` really are different methods (and behave as the
literature says): the vertex method is too narrow when an extremum is interior, scikit-fuzzy's
chained operations are too wide because each variable appears several times."""

import numpy as np
from numpy.testing import assert_allclose
import pytest

from omnihoming.evaluation import oracle
from omnihoming.method import fuzzy
from omnihoming.peers import skfuzzy_chain, vertex

SEPARATED = [np.array([t], float) for t in ((5, .5, .5), (4, .4, .4), (30, 5, 5), (40, 5, 5))]
NEAR = [np.array([t], float) for t in ((5, .5, .5), (5.2, .5, .5), (30, 5, 5), (31, 5, 5))]


def test_vertex_method_is_narrower_on_the_near_coincident_case():
    # docs/ENGINEERING-NOTES.md: the sectors overlap, so min l = 0 (interior), but no corner of the box gives it:
    # the vertex method says 0.2155.
    v = vertex.cuts(*NEAR, [0.0])
    lo, hi = fuzzy.l_cuts(*NEAR, [0.0])
    assert lo[0, 0] == 0.0
    assert_allclose(v["l_lo"][0, 0], 0.2155, atol=5e-5)
    assert_allclose(v["l_hi"][0, 0], hi[0, 0], rtol=1e-12)  # the maximum is at a corner: same


def test_vertex_method_misses_the_tangent_bearing_of_the_separated_case():
    # min α = −52.899° sits where a ray is tangent (θ_c = 37.1°, not a corner); corners reach −52.68°.
    v = vertex.cuts(*SEPARATED, [0.0])
    alo, ahi, _ = fuzzy.alpha_cuts(*SEPARATED, [0.0])
    assert v["alpha_lo"][0, 0] > alo[0, 0] + 0.1
    assert_allclose(v["alpha_hi"][0, 0], ahi[0, 0], atol=1e-9)


def test_vertex_cuts_lie_inside_ours_on_random_pairs():
    # Every corner is a point of the box, so the vertex cuts can never exceed the exact ones.
    args = oracle.random_pairs(60, np.random.default_rng(2))
    lv = np.linspace(0, 1, 6)
    v = vertex.cuts(*args, lv)
    lo, hi = fuzzy.l_cuts(*args, lv)
    alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
    assert np.all(v["l_lo"] >= lo - 1e-9) and np.all(v["l_hi"] <= hi + 1e-9)
    inner = d & (ahi - alo < 170)
    assert np.all((v["alpha_lo"] >= alo - 1e-9)[inner]) and np.all((v["alpha_hi"] <= ahi + 1e-9)[inner])
    assert np.any(v["l_lo"] > lo + 1e-6)  # and it is strictly narrower somewhere


@pytest.mark.slow
def test_skfuzzy_chain_is_wider_on_the_separated_case():
    # Chained law of cosines with independent operands = naive interval arithmetic at level 0:
    # l² ∈ [4.5² + 3.6² − 2·5.5·4.4·1, 5.5² + 4.4² − 2·4.5·3.6·cos 20°] = [−15.15, 19.17] ⇒ l ∈ [0, 4.378]
    # (docs/ENGINEERING-NOTES.md: [0, 4.38]); on a 41-point universe the chain's support ends a little inside that.
    naive_hi = np.sqrt(5.5**2 + 4.4**2 - 2 * 4.5 * 3.6 * np.cos(np.radians(20)))
    out = skfuzzy_chain.pair(*(t[0] for t in SEPARATED), [0.0, 0.5], n=41)
    lo, hi = fuzzy.l_cuts(*SEPARATED, [0.0, 0.5])
    assert out["l_lo"][0] == 0.0 < lo[0, 0]
    assert hi[0, 0] + 1.5 < out["l_hi"][0] <= naive_hi + 1e-9
    assert out["l_hi"][1] > hi[0, 1]  # wider at the middle level too
    # its bearing support is wider than the exact one as well
    alo, ahi, _ = fuzzy.alpha_cuts(*SEPARATED, [0.0])
    assert out["alpha_lo"][0] < alo[0, 0] and out["alpha_hi"][0] > ahi[0, 0]


@pytest.mark.slow
def test_skfuzzy_chain_on_a_crisp_pair_gives_eq_2_1():
    # Zero spreads: every universe is one point, the chain is plain arithmetic.
    args = ((3000.0, 0, 0), (2500.0, 0, 0), (40.0, 0, 0), (75.0, 0, 0))
    out = skfuzzy_chain.pair(*args, [0.0, 1.0], n=21)
    tt, tc = np.radians(40.0), np.radians(75.0)
    vx, vy = 3000 * np.cos(tt) - 2500 * np.cos(tc), 3000 * np.sin(tt) - 2500 * np.sin(tc)
    assert_allclose(out["l"], np.hypot(vx, vy), rtol=1e-9)
    assert_allclose(out["alpha_deg"], np.degrees(np.arctan2(vy, vx)) % 360, atol=1e-9)


@pytest.mark.slow
def test_on_a_scene_like_pair_vertex_agrees_and_skfuzzy_is_biased():
    # Narrow, non-overlapping inputs: r_t ∈ [2970, 3050], r_c ∈ [2570, 2650], Δ ∈ [−9°, −7°]; l and α
    # are monotone over the box, so the corners carry the extremes and the vertex method is exact.
    # scikit-fuzzy's chain treats r_t², r_c², 2·r_t·r_c·cos Δ as independent: its support balloons
    # (to ~[0, 1080] mm against the exact [469, 651]) and its centroid moves away from the crisp
    # answer (eq. 2.1, 560 mm) by tens of mm where ours stays within 1 mm of it.
    args = [np.array([t], float) for t in ((3000, 30, 50), (2600, 30, 50), (40, 0.5, 0.5), (48, 0.5, 0.5))]
    lv = np.linspace(0, 1, 21)
    lo, hi = fuzzy.l_cuts(*args, lv)
    alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
    l_ours, a_ours = fuzzy.coa(lv, lo, hi)[0], fuzzy.coa_angle(lv, alo, ahi, d)[0]
    v = vertex.cuts(*args, lv)
    assert_allclose(v["l_lo"], lo, rtol=1e-12)
    assert_allclose(v["l_hi"], hi, rtol=1e-12)
    assert_allclose(v["alpha_lo"], alo, atol=1e-9)
    assert_allclose(v["alpha_hi"], ahi, atol=1e-9)
    tt, tc = np.radians(40.0), np.radians(48.0)
    l_crisp = np.hypot(3000 * np.cos(tt) - 2600 * np.cos(tc), 3000 * np.sin(tt) - 2600 * np.sin(tc))
    out = skfuzzy_chain.pair(*(t[0] for t in args), lv, n=31)
    assert abs(l_ours - l_crisp) < 1.0
    assert abs(out["l"] - l_crisp) > 20.0
    assert out["l_hi"][0] - out["l_lo"][0] > 2.0 * (hi[0, 0] - lo[0, 0])
    assert abs((out["alpha_deg"] - a_ours + 180) % 360 - 180) < 3.0  # same direction, roughly
