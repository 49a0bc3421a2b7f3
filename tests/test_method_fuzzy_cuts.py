"""Exact α-cuts of l and α (host/omnihoming/method/fuzzy.py): closed forms, the regression
cases of docs/ENGINEERING-NOTES.md,
metamorphic properties and wrap-around.

Inputs are triangular (m, a, b); levels are membership levels h.  The cut of (m, a, b) at h is
[m − (1−h)a, m + (1−h)b].
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnihoming.errors import BadInput
from omnihoming.evaluation import oracle
from omnihoming.method import fuzzy
from omnihoming.method.geometry import wrap180

LEVELS = np.linspace(0.0, 1.0, 11)


def one(*tris):
    """Four (m, a, b) triples as (1, 3) arrays."""
    return [np.array([t], dtype=float) for t in tris]


def crisp_eq21(r_t, r_c, theta_t, theta_c):
    """Paper eq. 2.1 / 3.1 on crisp values: (l, α in degrees)."""
    tt, tc = np.radians(theta_t), np.radians(theta_c)
    vx = r_t * np.cos(tt) - r_c * np.cos(tc)
    vy = r_t * np.sin(tt) - r_c * np.sin(tc)
    return np.hypot(vx, vy), np.degrees(np.arctan2(vy, vx))




# ---------------------------------------------------------------------------------------------
# tri_cut


def test_tri_cut_is_linear_between_support_and_core():
    lo, hi = fuzzy.tri_cut([[10.0, 2.0, 5.0]], [0.0, 0.5, 1.0])
    assert_allclose(lo, [[8.0, 9.0, 10.0]])
    assert_allclose(hi, [[15.0, 12.5, 10.0]])


@pytest.mark.parametrize("bad", [[[1.0, -0.1, 0.0]], [[1.0, 2.0]], [[np.nan, 0.0, 0.0]]])
def test_bad_triangle_is_refused_with_badinput(bad):
    with pytest.raises(BadInput):
        fuzzy.tri_cut(bad, [0.0, 1.0])


def test_levels_outside_unit_interval_are_refused():
    with pytest.raises(BadInput):
        fuzzy.l_cuts(*one((5, 0, 0), (4, 0, 0), (0, 0, 0), (0, 0, 0)), [0.0, 1.5])


def test_mismatched_pair_shapes_are_refused():
    with pytest.raises(BadInput):
        fuzzy.l_cuts(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((2, 3)), [0.0])


# ---------------------------------------------------------------------------------------------
# closed forms


def test_crisp_inputs_give_eq_2_1_at_every_level():
    rng = np.random.default_rng(11)
    P = 25
    r_t, r_c = rng.uniform(100, 8000, P), rng.uniform(100, 8000, P)
    t_t, t_c = rng.uniform(0, 360, P), rng.uniform(0, 360, P)
    z = np.zeros(P)
    args = [np.stack([x, z, z], axis=1) for x in (r_t, r_c, t_t, t_c)]
    l_exp, a_exp = crisp_eq21(r_t, r_c, t_t, t_c)
    lo, hi = fuzzy.l_cuts(*args, LEVELS)
    alo, ahi, d = fuzzy.alpha_cuts(*args, LEVELS)
    assert_allclose(lo, np.repeat(l_exp[:, None], len(LEVELS), 1), rtol=1e-12)
    assert_allclose(hi, lo, rtol=0, atol=0)
    assert d.all()
    assert_allclose(wrap180(alo - a_exp[:, None]), 0.0, atol=1e-9)
    assert_allclose(ahi - alo, 0.0, atol=1e-9)


def test_collinear_same_bearing_l_is_range_difference_and_alpha_is_the_bearing():
    # θ_t = θ_c = 70° crisp ⇒ v = (r_t − r_c)·u(70°): l = |r_t − r_c| with r_t ∈ [m−(1−h)a, m+(1−h)b],
    # r_c = 1000; r_t > r_c throughout, so l-cut = [r_t,lo − 1000, r_t,hi − 1000] and α ≡ 70°.
    args = one((3000, 200, 400), (1000, 0, 0), (70, 0, 0), (70, 0, 0))
    lo, hi = fuzzy.l_cuts(*args, LEVELS)
    s = 1.0 - LEVELS
    assert_allclose(lo[0], 2000 - 200 * s, rtol=1e-12)
    assert_allclose(hi[0], 2000 + 400 * s, rtol=1e-12)
    alo, ahi, d = fuzzy.alpha_cuts(*args, LEVELS)
    assert d.all()
    assert_allclose(alo[0], 70.0, atol=1e-9)
    assert_allclose(ahi[0], 70.0, atol=1e-9)


def test_collinear_opposite_bearings_l_is_range_sum():
    # θ_c = θ_t + 180° ⇒ v = (r_t + r_c)·u(θ_t): l-cut = sum of the range cuts, α = θ_t.
    args = one((3000, 200, 400), (1000, 50, 100), (10, 0, 0), (190, 0, 0))
    lo, hi = fuzzy.l_cuts(*args, LEVELS)
    s = 1.0 - LEVELS
    assert_allclose(lo[0], 4000 - 250 * s, rtol=1e-12)
    assert_allclose(hi[0], 4000 + 500 * s, rtol=1e-12)
    alo, ahi, _ = fuzzy.alpha_cuts(*args, LEVELS)
    assert_allclose(alo[0], 10.0, atol=1e-9)
    assert_allclose(ahi[0], 10.0, atol=1e-9)


def test_symmetric_chord_by_hand():
    # r_t = r_c = R crisp, θ_c = −β crisp, θ_t = (β, w, w).  u(a) − u(b) = 2 sin((a−b)/2)·u((a+b)/2 + 90°),
    # so l = 2R·sin((θ_t + β)/2) (increasing while θ_t + β < 180°) and α = θ_t/2 − β/2 + 90°.
    # At level h, θ_t ∈ [β − (1−h)w, β + (1−h)w], hence
    #   l ∈ [2R sin(β − (1−h)w/2), 2R sin(β + (1−h)w/2)],  α ∈ [90° − (1−h)w/2, 90° + (1−h)w/2].
    R, beta, w = 2500.0, 30.0, 8.0
    args = one((R, 0, 0), (R, 0, 0), (beta, w, w), (-beta, 0, 0))
    s = 1.0 - LEVELS
    lo, hi = fuzzy.l_cuts(*args, LEVELS)
    assert_allclose(lo[0], 2 * R * np.sin(np.radians(beta - s * w / 2)), rtol=1e-12)
    assert_allclose(hi[0], 2 * R * np.sin(np.radians(beta + s * w / 2)), rtol=1e-12)
    alo, ahi, d = fuzzy.alpha_cuts(*args, LEVELS)
    assert d.all()
    assert_allclose(alo[0], 90 - s * w / 2, atol=1e-9)
    assert_allclose(ahi[0], 90 + s * w / 2, atol=1e-9)


def test_equal_fuzzy_ranges_same_bearing_min_is_interior_zero():
    # r_t = r_c = (R, a, a), bearings equal and crisp: v = (r_t − r_c)·u(θ); the minimum 0 is on the
    # diagonal r_t = r_c, inside the box (no corner gives it); max = 2(1−h)a at the corners.
    # Every cut contains l = 0 (the core too), so the bearing is undefined at every level.
    args = one((4000, 100, 100), (4000, 100, 100), (45, 0, 0), (45, 0, 0))
    lo, hi = fuzzy.l_cuts(*args, LEVELS)
    assert_allclose(lo[0], 0.0, atol=1e-9)
    assert_allclose(hi[0], 200 * (1 - LEVELS), rtol=1e-12, atol=1e-9)
    _, _, d = fuzzy.alpha_cuts(*args, LEVELS)
    assert not d.any()


def test_tangent_ray_gives_interior_bearing_minimum():
    # r_t = 1, r_c = 2 crisp, θ_c = 0: as θ_t varies v traces the unit circle about (−2, 0).  The ray
    # from the origin touches it where v ⊥ u(θ_t): r_t = r_c cos θ_t ⇒ θ_t = 60°, v = (−1.5, √3/2),
    # bearing 150° — the smallest bearing on the circle.  With θ_t = (60, 10, 10) the minimum is that
    # interior tangency at every level (150° exactly) and the maximum is at an end of the θ_t cut.
    args = one((1, 0, 0), (2, 0, 0), (60, 10, 10), (0, 0, 0))
    alo, ahi, d = fuzzy.alpha_cuts(*args, LEVELS)
    assert d.all()
    assert_allclose(alo[0], 150.0, atol=1e-9)
    s = 1.0 - LEVELS
    ends = np.stack([crisp_eq21(1.0, 2.0, 60 + sgn * 10 * s, 0.0)[1] for sgn in (-1, 1)])
    assert_allclose(ahi[0], ends.max(axis=0), atol=1e-9)
    assert np.all(ahi[0][:-1] > 150.0)


# ---------------------------------------------------------------------------------------------
# regression cases of docs/ENGINEERING-NOTES.md "Fuzzy arithmetic" (α = 0 cut, i.e. level h = 0)


SEPARATED = ((5, .5, .5), (4, .4, .4), (30, 5, 5), (40, 5, 5))
NEAR = ((5, .5, .5), (5.2, .5, .5), (30, 5, 5), (31, 5, 5))


def test_separated_case_matches_field_notes_and_hand_derivation():
    # Support box: r_t ∈ [4.5, 5.5], r_c ∈ [3.6, 4.4], θ_t ∈ [25, 35], θ_c ∈ [35, 45].
    # min l: the sectors touch at 35° with a radial gap 4.5 − 4.4 = 0.1.
    # max l: widest angle Δ = 20°, r-corner (5.5, 3.6): √(5.5² + 3.6² − 2·5.5·3.6·cos 20°) = 2.44912.
    # max α: θ_t = θ_c = 35°, v = (r_t − r_c)·u(35°) ⇒ 35°.
    # min α: tangency with θ_c free at θ_t = 25°, r_t = 4.5, r_c = 4.4: r_c = r_t cos Δ ⇒
    #   Δ = acos(4.4/4.5) = 12.101°, θ_c = 37.101° (inside [35, 45]), α = θ_c − 90° = −52.899°.
    lo, hi = fuzzy.l_cuts(*one(*SEPARATED), [0.0])
    assert_allclose(lo[0, 0], 0.1, atol=1e-12)
    assert_allclose(hi[0, 0], np.sqrt(5.5**2 + 3.6**2 - 2 * 5.5 * 3.6 * np.cos(np.radians(20))), rtol=1e-12)
    assert_allclose([lo[0, 0], hi[0, 0]], [0.1000, 2.4491], atol=5e-5)  # the notes' 4 decimals
    alo, ahi, d = fuzzy.alpha_cuts(*one(*SEPARATED), [0.0])
    assert d[0, 0]
    assert_allclose(alo[0, 0], 25 + np.degrees(np.arccos(4.4 / 4.5)) - 90, atol=1e-9)
    assert_allclose([alo[0, 0], ahi[0, 0]], [-52.899, 35.000], atol=5e-4)  # the notes' 3 decimals


def test_near_coincident_case_matches_field_notes():
    # r_t ∈ [4.5, 5.5] and r_c ∈ [4.7, 5.7] overlap, θ ranges [25, 35] and [26, 36] overlap: the
    # sectors intersect, min l = 0 and the bearing is the whole circle (undefined).
    # max l: Δ ∈ [25 − 36, 35 − 26] = [−11°, 9°], widest |Δ| = 11°; r-corners (4.5, 5.7) and
    # (5.5, 4.7) give √(4.5² + 5.7² − 2·4.5·5.7·cos 11°) = 1.5435 and 1.26, so the first.
    lo, hi = fuzzy.l_cuts(*one(*NEAR), [0.0])
    assert lo[0, 0] == 0.0
    assert_allclose(hi[0, 0], np.sqrt(4.5**2 + 5.7**2 - 2 * 4.5 * 5.7 * np.cos(np.radians(11))), rtol=1e-12)
    assert_allclose(hi[0, 0], 1.5435, atol=5e-5)  # the notes' near-coincident case
    alo, ahi, d = fuzzy.alpha_cuts(*one(*NEAR), [0.0])
    assert not d[0, 0]
    assert_allclose(ahi[0, 0] - alo[0, 0], 360.0)


# ---------------------------------------------------------------------------------------------
# metamorphic properties, on random scene-like and harsh pairs


@pytest.fixture(scope="module")
def pairs():
    return oracle.random_pairs(60, np.random.default_rng(5))


def test_rotating_all_bearings_shifts_alpha_and_keeps_l(pairs):
    r_t, r_c, t_t, t_c = pairs
    phi = 123.4
    rot = lambda t: t + np.array([phi, 0.0, 0.0])  # noqa: E731
    lo, hi = fuzzy.l_cuts(r_t, r_c, t_t, t_c, LEVELS)
    lo2, hi2 = fuzzy.l_cuts(r_t, r_c, rot(t_t), rot(t_c), LEVELS)
    assert_allclose(lo2, lo, rtol=1e-9, atol=1e-7)
    assert_allclose(hi2, hi, rtol=1e-9, atol=1e-7)
    alo, ahi, d = fuzzy.alpha_cuts(r_t, r_c, t_t, t_c, LEVELS)
    alo2, ahi2, d2 = fuzzy.alpha_cuts(r_t, r_c, rot(t_t), rot(t_c), LEVELS)
    assert np.array_equal(d, d2)
    assert_allclose(wrap180(alo2 - alo - phi)[d], 0.0, atol=1e-7)
    assert_allclose((ahi2 - alo2)[d], (ahi - alo)[d], atol=1e-7)


def test_swapping_target_and_current_adds_180_degrees(pairs):
    r_t, r_c, t_t, t_c = pairs
    lo, hi = fuzzy.l_cuts(r_t, r_c, t_t, t_c, LEVELS)
    lo2, hi2 = fuzzy.l_cuts(r_c, r_t, t_c, t_t, LEVELS)
    assert_allclose(lo2, lo, rtol=1e-9, atol=1e-7)
    assert_allclose(hi2, hi, rtol=1e-9, atol=1e-7)
    alo, ahi, d = fuzzy.alpha_cuts(r_t, r_c, t_t, t_c, LEVELS)
    alo2, ahi2, d2 = fuzzy.alpha_cuts(r_c, r_t, t_c, t_t, LEVELS)
    assert np.array_equal(d, d2)
    assert_allclose(wrap180(alo2 - alo - 180.0)[d], 0.0, atol=1e-7)
    assert_allclose(wrap180(ahi2 - ahi - 180.0)[d], 0.0, atol=1e-7)


def test_scaling_ranges_scales_l_and_keeps_alpha(pairs):
    r_t, r_c, t_t, t_c = pairs
    k = 0.37
    lo, hi = fuzzy.l_cuts(r_t, r_c, t_t, t_c, LEVELS)
    lo2, hi2 = fuzzy.l_cuts(k * r_t, k * r_c, t_t, t_c, LEVELS)
    assert_allclose(lo2, k * lo, rtol=1e-9, atol=1e-7)
    assert_allclose(hi2, k * hi, rtol=1e-9, atol=1e-7)
    alo, ahi, d = fuzzy.alpha_cuts(r_t, r_c, t_t, t_c, LEVELS)
    alo2, ahi2, d2 = fuzzy.alpha_cuts(k * r_t, k * r_c, t_t, t_c, LEVELS)
    assert np.array_equal(d, d2)
    assert_allclose(alo2[d], alo[d], atol=1e-7)
    assert_allclose(ahi2[d], ahi[d], atol=1e-7)


def test_zero_spreads_give_the_crisp_answer_and_match_the_core_level(pairs):
    r_t, r_c, t_t, t_c = pairs
    crisp = [np.concatenate([x[:, :1], np.zeros((len(x), 2))], axis=1) for x in pairs]
    lo, hi = fuzzy.l_cuts(*crisp, LEVELS)
    l_exp, a_exp = crisp_eq21(r_t[:, 0], r_c[:, 0], t_t[:, 0], t_c[:, 0])
    assert_allclose(lo, np.broadcast_to(l_exp[:, None], lo.shape), rtol=1e-12)
    assert_allclose(hi, lo, rtol=1e-12)
    # the full fuzzy numbers' level-1 cut is the same crisp point
    flo, fhi = fuzzy.l_cuts(r_t, r_c, t_t, t_c, [1.0])
    assert_allclose(flo[:, 0], l_exp, rtol=1e-12)
    alo, _, d = fuzzy.alpha_cuts(r_t, r_c, t_t, t_c, [1.0])
    assert_allclose(wrap180(alo[:, 0] - a_exp)[d[:, 0]], 0.0, atol=1e-9)


def test_cuts_are_nested(pairs):
    # levels increasing ⇒ lo non-decreasing and hi non-increasing (cuts shrink towards the core)
    lo, hi = fuzzy.l_cuts(*pairs, LEVELS)
    assert np.all(np.diff(lo, axis=1) >= -1e-9)
    assert np.all(np.diff(hi, axis=1) <= 1e-9)
    assert np.all(hi >= lo)
    alo, ahi, d = fuzzy.alpha_cuts(*pairs, LEVELS)
    # once defined at a level, defined at every higher level
    assert np.all(np.diff(d.astype(int), axis=1) >= 0)
    both = d[:, :-1] & d[:, 1:]
    assert np.all(np.diff(alo, axis=1)[both] >= -1e-9)
    assert np.all(np.diff(ahi, axis=1)[both] <= 1e-9)
    # the core bearing lies in every defined cut
    a0 = alo[:, -1:]
    assert np.all((alo <= a0 + 1e-9)[d]) and np.all((ahi >= a0 - 1e-9)[d])


# ---------------------------------------------------------------------------------------------
# wrap-around at 0°/360°


def test_bearings_straddling_zero_behave_like_shifted_ones():
    # θ_t ≈ 359.5°, θ_c ≈ 0.5° (straddling 0°) versus the same scene rotated by +10° (9.5°, 10.5°):
    # identical l-cuts, α-cuts 10° apart (mod 360), and 360° added to one input changes nothing.
    wrapped = one((3000, 50, 80), (3100, 60, 40), (359.5, 2, 2), (0.5, 1, 3))
    shifted = one((3000, 50, 80), (3100, 60, 40), (9.5, 2, 2), (10.5, 1, 3))
    plus360 = one((3000, 50, 80), (3100, 60, 40), (359.5, 2, 2), (360.5, 1, 3))
    l_w, l_s, l_p = (fuzzy.l_cuts(*a, LEVELS) for a in (wrapped, shifted, plus360))
    assert_allclose(l_w, l_s, rtol=1e-9)
    assert_allclose(l_w, l_p, rtol=1e-9)
    a_w, a_s, a_p = (fuzzy.alpha_cuts(*a, LEVELS) for a in (wrapped, shifted, plus360))
    d = a_w[2]
    assert d.any() and np.array_equal(d, a_s[2]) and np.array_equal(d, a_p[2])
    assert_allclose(wrap180(a_s[0] - a_w[0] - 10.0)[d], 0.0, atol=1e-7)
    assert_allclose((a_s[1] - a_s[0])[d], (a_w[1] - a_w[0])[d], atol=1e-7)
    assert_allclose(wrap180(a_p[0] - a_w[0])[d], 0.0, atol=1e-7)


def test_alpha_cuts_are_unwrapped_around_the_core():
    # core bearing near 180° (the atan2 branch cut): the cut must be one interval around it, not
    # split into [−180, x] ∪ [y, 180].  Feature behind both places at bearing 180°: v ∥ u(180°).
    args = one((3000, 50, 50), (2000, 50, 50), (180, 3, 3), (180, 3, 3))
    alo, ahi, d = fuzzy.alpha_cuts(*args, LEVELS)
    assert d.all()
    a0 = alo[0, -1]
    assert_allclose(wrap180(a0 - 180.0), 0.0, atol=1e-9)
    assert np.all(alo[0] <= a0) and np.all(ahi[0] >= a0)
    assert np.all(ahi[0] - alo[0] < 90.0)


def test_bearing_cuts_180_degrees_wide_say_nothing_about_alpha():
    # θ_t = (10, 100, 100): its cut is 200(1−h)° wide, ≥ 180° for h ≤ 0.1.  There v may wind round
    # the origin, so those levels are undefined even though l stays > 0; above them the bearing is
    # defined.  l is exact at every level regardless: at h = 0, r_t ∈ [990, 1010], r_c ∈ [490, 510],
    # Δ ∈ [−90 − 21, 110 − 19] = [−111°, 91°] contains 0 ⇒ min l = 990 − 510 = 480, and the widest
    # |Δ| = 111° at the corner (1010, 510) gives max l = √(1010² + 510² − 2·1010·510·cos 111°).
    args = one((1000, 10, 10), (500, 10, 10), (10, 100, 100), (20, 1, 1))
    lv = np.array([0.0, 0.1, 0.11, 0.5, 1.0])
    lo, hi = fuzzy.l_cuts(*args, lv)
    assert_allclose(lo[0, 0], 480.0, rtol=1e-12)
    assert_allclose(hi[0, 0], np.sqrt(1010**2 + 510**2 - 2 * 1010 * 510 * np.cos(np.radians(111))), rtol=1e-12)
    alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
    assert d[0].tolist() == [False, False, True, True, True]


def test_range_cuts_below_zero_are_clipped_like_a_physical_range():
    # r_t = (50, 200, 10): its cut reaches −150 mm at h = 0; ranges are ≥ 0, so the cut is [0, 60].
    # With r_c = 1000 crisp and equal crisp bearings: l = |r_t − r_c| ∈ [940, 1000] and α = 10° + 180°
    # (v = (r_t − r_c)·u(10°) points backwards), the same as for r_t = (50, 50, 10).
    clipped = one((50, 200, 10), (1000, 0, 0), (10, 0, 0), (10, 0, 0))
    lo, hi = fuzzy.l_cuts(*clipped, [0.0])
    assert_allclose([lo[0, 0], hi[0, 0]], [940.0, 1000.0], rtol=1e-12)
    alo, ahi, d = fuzzy.alpha_cuts(*clipped, [0.0, 1.0])
    assert d.all()
    assert_allclose(wrap180(alo[0] - 190.0), 0.0, atol=1e-9)
    assert_allclose(wrap180(ahi[0] - 190.0), 0.0, atol=1e-9)
    # a negative centre is clipped too: the core point is the origin-side end of the range
    lo, hi = fuzzy.l_cuts(*one((-20, 0, 30), (1000, 0, 0), (10, 0, 0), (10, 0, 0)), [0.0, 1.0])
    assert_allclose(lo[0], [990.0, 1000.0])
    assert_allclose(hi[0], [1000.0, 1000.0])
