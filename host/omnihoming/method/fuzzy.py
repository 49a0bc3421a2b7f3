"""Exact α-cut arithmetic for the homing vector of one matched feature pair (paper eq. 3.2).

A feature P is seen from the target place T at range r_t, bearing θ_t and from the current place C
at r_c, θ_c. The vector from target to current is (paper eq. 2.1, docs/METHOD.md)::

    v = r_t·u(θ_t) − r_c·u(θ_c) = C − T,    u(θ) = (cos θ, sin θ)
    l = |v|,                                α = atan2(v_y, v_x)

The four inputs are triangular fuzzy numbers ``(m, a, b)`` (centre, left spread, right spread; paper
eq. 3.3), whose cut at level h is ``[m − (1−h)·a, m + (1−h)·b]``. By the extension principle (paper
eq. 3.4) for continuous f and non-interactive inputs, the cut of f(X̃) at level h is the range of f
over the *box* of the four input cuts (Nguyen 1978). This module computes that range exactly — both
ends are values of f at points of the box, and no point of the box gives a value beyond them — by
evaluating f only at the points where an extremum can sit:

* l depends on the bearings only through Δ = θ_t − θ_c, and
  l² = (r_t − r_c)² + 4·r_t·r_c·sin²(Δ/2).  The exact Δ range is [θ_t,lo − θ_c,hi, θ_t,hi − θ_c,lo];
  l² is increasing in sin²(Δ/2) (ranges are ≥ 0) and, for fixed Δ, a convex quadratic in (r_t, r_c).
  So max l sits at an r-corner with sin²(Δ/2) maximal, and min l at the minimum of a convex
  quadratic over the r-box with sin²(Δ/2) minimal: on an edge, at the projection
  r_c = clamp(r_t·cos Δ) (or r_t = clamp(r_c·cos Δ)).  0 when the two annular sectors overlap.
* α: ∂α/∂r_t = −r_c·sin Δ/l² and ∂α/∂r_c = r_t·sin Δ/l², so for fixed bearings α is monotone in
  each range, in a direction set by the sign of sin Δ alone: at each of the 4 bearing corners one
  range corner gives the minimum and one the maximum (8 of the 16 vertices).  With both bearings
  free the only critical point is v = 0.  With one bearing free the ray from the origin is tangent to the arc
  that bearing traces: θ_t free ⇒ r_t = r_c·cos Δ (v ⊥ u(θ_t), α = θ_t ± 90°), θ_c free ⇒
  r_c = r_t·cos Δ (v ⊥ u(θ_c), α = θ_c ± 90°), and the same monotonicity fixes the range corner of
  each (8 tangencies).  So 8 candidates per level for l, and for α 8 tangencies plus the vertices
  (all 16 are evaluated: cheaper in numpy than choosing the 8 that matter).

α is unwrapped around the core value α₀ (level 1).  A level whose l-cut contains 0 says nothing about
α: such a cut is marked undefined (the whole circle); so is a level where a bearing cut is 180° wide
or more (no unwrapping is safe when v may wind round the origin).

Ranges are physical and non-negative: a range cut that reaches below 0 is intersected with [0, ∞)
(the membership of a negative range is 0).  All functions are pure and vectorised over pairs P and
levels K; units are whatever the caller uses for ranges (mm in this project) and degrees for angles.

Functions: :func:`tri_cut`; :func:`l_cuts`, :func:`alpha_cuts` and :func:`pair_cuts` (both at once,
sharing the work — the one to call per solve); :func:`coa`, :func:`coa_angle` (defuzzification,
paper eq. 3.5 in layer-cake form). The brute-force check of these cuts (the sup-min oracle, random
pairs, the exactness report, the box points attaining each cut end) is
:mod:`omnihoming.evaluation.oracle`.
"""

import numpy as np

from omnihoming.errors import BadInput

DEG = np.pi / 180.0
# l-cut ends below this fraction of the ranges' scale count as 0: rounding in l² near a touching
# pair of sectors is ~1e-16 relative, so 1e-9 keeps "touching" and "just apart" distinguishable.
_ZERO_L_REL = 1e-9
# Levels where a bearing cut is at least this wide are marked undefined (see _alpha_from).
_MAX_THETA_WIDTH_DEG = 180.0


def _as_levels(levels):
    h = np.asarray(levels, dtype=float)
    if h.ndim != 1 or h.size == 0:
        raise BadInput("levels must be a non-empty 1-D sequence, got shape %s" % (h.shape,))
    if not (h.min() >= 0.0 and h.max() <= 1.0):  # NaN fails both
        raise BadInput("levels must lie in [0, 1], got %s" % (h[(h < 0) | (h > 1) | np.isnan(h)][:3],))
    return h


def _as_tri(tri, name):
    t = np.asarray(tri, dtype=float)
    if t.shape[-1:] != (3,):
        raise BadInput("%s must have shape (..., 3) as (m, a, b), got %s" % (name, t.shape))
    if not np.all(np.isfinite(t)):
        raise BadInput("%s has a non-finite value" % name)
    if np.any(t[..., 1:] < 0):
        raise BadInput("%s has a negative spread (a, b must be >= 0)" % name)
    return t


def tri_cut(tri, levels):
    """Cuts of triangular fuzzy numbers at the given membership levels.

    Parameters
    ----------
    tri : array_like, shape (..., 3)
        Triangular numbers as (m, a, b): centre, left spread, right spread (paper eq. 3.3), any unit.
    levels : array_like, shape (K,)
        Membership levels h in [0, 1].

    Returns
    -------
    lo, hi : ndarray, shape (..., K)
        ``m − (1−h)·a`` and ``m + (1−h)·b``.
    """
    t = _as_tri(tri, "tri")
    h = _as_levels(levels)
    s = 1.0 - h
    m = t[..., 0, None]
    return m - s * t[..., 1, None], m + s * t[..., 2, None]


def input_boxes(r_t, r_c, theta_t, theta_c, levels):
    """The four input cuts per pair and level; ranges clipped at 0.

    Returns (tris, box): tris the four (P, 3) inputs; box an array (4, 2, P, K) — input (r_t, r_c,
    θ_t, θ_c) × end (lo, hi) — so ``(rt_lo, rt_hi), (rc_lo, rc_hi), … = box`` unpacks it and
    ``box[0]`` is the (2, P, K) stack of r_t's ends without a copy.
    """
    h = _as_levels(levels)
    try:
        t4 = np.stack([np.asarray(x, dtype=float) for x in (r_t, r_c, theta_t, theta_c)])
    except ValueError:
        raise BadInput("r_t, r_c, theta_t, theta_c must all have shape (P, 3), got %s"
                       % [np.shape(x) for x in (r_t, r_c, theta_t, theta_c)]) from None
    if t4.ndim != 3 or t4.shape[2] != 3:
        raise BadInput("r_t, r_c, theta_t, theta_c must all have shape (P, 3), got %s" % (t4.shape[1:],))
    if not np.isfinite(t4).all():
        raise BadInput("a fuzzy input has a non-finite value")
    if (t4[:, :, 1:] < 0).any():
        raise BadInput("a fuzzy input has a negative spread (a, b must be >= 0)")
    spread = np.stack([-t4[:, :, 1], t4[:, :, 2]], axis=1)[..., None]  # (4, 2, P, 1)
    box = t4[:, None, :, 0, None] + spread * (1.0 - h)  # (4, 2, P, K)
    # ranges are physical: membership 0 below 0 (see the module docstring)
    np.maximum(box[:2], 0.0, out=box[:2])
    return list(t4), box


def _sin2_half_range(d_lo, d_hi):
    """Exact [min, max] of sin²(Δ/2) for Δ in [d_lo, d_hi] degrees (elementwise)."""
    s_lo = np.sin(0.5 * DEG * d_lo) ** 2
    s_hi = np.sin(0.5 * DEG * d_hi) ** 2
    # sin²(Δ/2) is 0 at multiples of 360° and 1 at 180° + multiples of 360°.
    has_0 = np.ceil(d_lo / 360.0) * 360.0 <= d_hi
    has_180 = np.ceil((d_lo - 180.0) / 360.0) * 360.0 + 180.0 <= d_hi
    s_min = np.where(has_0, 0.0, np.minimum(s_lo, s_hi))
    s_max = np.where(has_180, 1.0, np.maximum(s_lo, s_hi))
    return s_min, s_max


def l_squared(rt, rc, s):
    """l² from the ranges and s = sin²(Δ/2): (r_t − r_c)² + 4 r_t r_c s, the law of cosines without
    cancellation near l = 0."""
    return (rt - rc) ** 2 + 4.0 * rt * rc * s


def _l_extremes(box):
    """Exact (min, max) of l per pair and level from the box (4, 2, P, K)."""
    rts, rcs = box[0], box[1]  # (2, P, K): (lo, hi)
    s_min, s_max = _sin2_half_range(box[2, 0] - box[3, 1], box[2, 1] - box[3, 0])
    # max: convex in each range ⇒ an r-corner, at the widest angle.
    hi2 = l_squared(rts[:, None], rcs[None, :], s_max).reshape((4,) + s_max.shape).max(axis=0)
    # min: convex quadratic over the r-box at the narrowest angle ⇒ on an edge, at the projection
    # of the fixed coordinate onto the other one (cos Δ·r), clamped to the box.
    c = 1.0 - 2.0 * s_min
    e_rc = l_squared(rts, np.clip(c * rts, rcs[0], rcs[1]), s_min)  # r_t at a bound, r_c projected
    e_rt = l_squared(np.clip(c * rcs, rts[0], rts[1]), rcs, s_min)  # r_c at a bound, r_t projected
    lo2 = np.minimum(e_rc.min(axis=0), e_rt.min(axis=0))
    return np.sqrt(np.maximum(lo2, 0.0)), np.sqrt(hi2)


def l_cuts(r_t, r_c, theta_t, theta_c, levels):
    """Exact cuts of the fuzzy distance l̃ = |r̃_t·u(θ̃_t) − r̃_c·u(θ̃_c)| (paper eq. 3.2).

    Parameters
    ----------
    r_t, r_c : array_like, shape (P, 3)
        Ranges of each pair's feature from the target and the current place, triangular (m, a, b),
        in mm (any length unit; the result is in the same unit).
    theta_t, theta_c : array_like, shape (P, 3)
        Bearings of the feature from target and current, triangular (m, a, b), in degrees.
    levels : array_like, shape (K,)
        Membership levels h in [0, 1].

    Returns
    -------
    lo, hi : ndarray, shape (P, K)
        The exact [min, max] of l over the box of the inputs' cuts at each level.
    """
    _, cuts = input_boxes(r_t, r_c, theta_t, theta_c, levels)
    return _l_extremes(cuts)


def wrap180_rint(x):
    """x wrapped into [−180, 180] degrees (rint, not mod: several times faster in numpy)."""
    return x - 360.0 * np.rint(x * (1.0 / 360.0))


def mod360(x):
    """x reduced into [0, 360) degrees."""
    return x - 360.0 * np.floor(x * (1.0 / 360.0))


def _alpha_candidates(cuts, alpha0):
    """The bearings, relative to α₀, of the points per level where an extreme can sit: (24, P, K).

    Monotonicity in the ranges: ∂α/∂r_t = −r_c·sin Δ/l² and ∂α/∂r_c = r_t·sin Δ/l², so for fixed
    bearings α falls with r_t and rises with r_c when sin Δ > 0 (and the reverse when sin Δ < 0):
    extremes have both ranges at bounds.  The 16 corners of the box are candidates (of them only
    (r_t,hi, r_c,lo) and (r_t,lo, r_c,hi) can matter at each bearing corner, but evaluating all 16 is
    cheaper than choosing).

    Tangencies.  θ_t free, θ_c at a bound: v traces a circle of radius r_t about −r_c·u(θ_c); a ray
    from the origin touches it where r_t = r_c·cos Δ, Δ = ±δ, δ = acos(r_t/r_c), there v ⊥ u(θ_t)
    and α = θ_t ± 90° (v·u(θ_t + 90°) = r_c·sin Δ).  Along θ_t, Δ = +δ is a minimum and Δ = −δ a
    maximum of α, and with sin Δ of that sign the range monotonicity puts both at (r_t,hi, r_c,lo):
    so this kind needs r_t,hi ≤ r_c,lo.  θ_c free: r_c = r_t·cos Δ, θ_c = θ_t − Δ,
    α = θ_c ± 90° (v·u(θ_c + 90°) = r_t·sin Δ); Δ = +δ is a maximum along θ_c, −δ a minimum, both at
    (r_t,lo, r_c,hi), needing r_c,hi ≤ r_t,lo.  2 kinds × 2 signs × 2 bounds = 8 tangencies.

    A tangency whose point is not in the box is replaced by 0: the core point is in every box with
    relative bearing 0, so that stand-in never moves [min, max].
    """
    (rt_lo, rt_hi), (rc_lo, rc_hi), (tt_lo, tt_hi), (tc_lo, tc_hi) = cuts
    P_K = rt_lo.shape
    th = cuts[2:] - alpha0[:, None]  # (θ_t|θ_c, lo|hi, P, K), degrees, in the frame of α₀
    rad = DEG * th
    C, S = np.cos(rad), np.sin(rad)
    # All 16 corners: cheaper in numpy than selecting the 8 that matter (no where/stack), and a
    # superset is as exact.  Index order (r_t, r_c, θ_t, θ_c).
    rts = cuts[0][:, None, None, None]
    rcs = cuts[1][None, :, None, None]
    vx = rts * C[0][None, None, :, None] - rcs * C[1][None, None, None, :]
    vy = rts * S[0][None, None, :, None] - rcs * S[1][None, None, None, :]
    out = np.empty((24,) + P_K)
    out[:16] = np.arctan2(vy, vx).reshape((16,) + P_K) * (1.0 / DEG)
    out[16:] = _tangent_candidates(rt_lo, rt_hi, rc_lo, rc_hi, th[0], th[1], tt_hi - tt_lo, tc_hi - tc_lo)
    return out


def _tangent_candidates(rt_lo, rt_hi, rc_lo, rc_hi, tts, tcs, tt_w, tc_w):
    """The 8 tangency bearings (see :func:`_alpha_candidates`), relative to α₀: (8,) + shape.

    tts, tcs: (2,) + shape, the bearing cut ends in the α₀ frame (degrees); tt_w, tc_w their widths.
    """
    shape = rt_lo.shape
    sign = np.array([1.0, -1.0]).reshape((2, 1) + (1,) * len(shape))  # Δ = sign·δ; (sign, bound, ...)
    with np.errstate(divide="ignore", invalid="ignore"):
        d_a = np.arccos(np.where(rc_lo > 0, np.minimum(rt_hi / rc_lo, 1.0), 1.0)) * (1.0 / DEG)
        d_b = np.arccos(np.where(rt_lo > 0, np.minimum(rc_hi / rt_lo, 1.0), 1.0)) * (1.0 / DEG)
    out = np.empty((8,) + shape)
    # θ_t free at (r_t,hi, r_c,lo): θ_t = θ_c + Δ
    tt_t = tcs[None] + sign * d_a
    ok = (mod360(tt_t - tts[0]) <= tt_w) & (rt_hi <= rc_lo)
    out[:4] = np.where(ok, wrap180_rint(tt_t + sign * 90.0), 0.0).reshape((4,) + shape)
    # θ_c free at (r_t,lo, r_c,hi): θ_c = θ_t − Δ
    tc_t = tts[None] - sign * d_b
    ok = (mod360(tc_t - tcs[0]) <= tc_w) & (rc_hi <= rt_lo)
    out[4:] = np.where(ok, wrap180_rint(tc_t + sign * 90.0), 0.0).reshape((4,) + shape)
    return out


def core_alpha(tris):
    """Bearing (degrees) and length of v at the core point (the centres; ranges clipped at 0)."""
    rt, rc, tt, tc = (t[:, 0] for t in tris)
    rt, rc = np.maximum(rt, 0.0), np.maximum(rc, 0.0)
    vx = rt * np.cos(DEG * tt) - rc * np.cos(DEG * tc)
    vy = rt * np.sin(DEG * tt) - rc * np.sin(DEG * tc)
    return np.arctan2(vy, vx) / DEG, np.hypot(vx, vy)


def _unwrap_by_levels(rel, levels):
    """Re-unwrap candidates level by level, from the core outwards, for pairs with wide bearing cuts.

    The cut at a lower level contains the cut above it, so each level's candidates are wrapped
    around the centre of the next higher level's range instead of around α₀; this follows a range
    that grows beyond ±180° of the core without a jump.  rel: (C, P', K); returns (lo, hi) (P', K).
    """
    order = np.argsort(-levels, kind="stable")
    lo = np.empty(rel.shape[1:])
    hi = np.empty(rel.shape[1:])
    centre = np.zeros(rel.shape[1])
    for k in order:
        r = centre + wrap180_rint(rel[:, :, k] - centre)
        lo[:, k] = r.min(axis=0)
        hi[:, k] = r.max(axis=0)
        centre = 0.5 * (lo[:, k] + hi[:, k])
    return lo, hi


def alpha_cuts(r_t, r_c, theta_t, theta_c, levels):
    """Exact cuts of the fuzzy bearing α̃ = atan2(v_y, v_x) of v = r̃_t·u(θ̃_t) − r̃_c·u(θ̃_c).

    Parameters
    ----------
    r_t, r_c : array_like, shape (P, 3)
        Ranges, triangular (m, a, b), in mm (any length unit).
    theta_t, theta_c : array_like, shape (P, 3)
        Bearings, triangular (m, a, b), in degrees.
    levels : array_like, shape (K,)
        Membership levels h in [0, 1].

    Returns
    -------
    lo, hi : ndarray, shape (P, K)
        The exact [min, max] of the bearing over the box of the inputs' cuts, in degrees, unwrapped
        around the core bearing α₀ (so lo ≤ α₀ ≤ hi, and lo may be negative or hi ≥ 360).
        Where ``defined`` is False they are α₀ − 180 and α₀ + 180 (the whole circle).
    defined : ndarray of bool, shape (P, K)
        False where the l-cut contains 0: the box contains v = 0 and says nothing about α.  Also
        False where the θ_t or θ_c cut is 180° wide or more (the bearing of v can then wind round
        the origin), and where the bearing range would reach 360°.

    Notes
    -----
    The candidates are wrapped around α₀.  That is certainly right where the box's set of v lies in
    a disc about the core vector v₀ that excludes the origin (bound: |r − r₀| + r·|θ − θ₀| per
    sighting), as in ordinary homing scenes.  A pair with a defined level outside that certificate
    is re-wrapped level by level from the core outwards (each level around the centre of the cut
    above it), which follows cuts that grow past ±180° of the core; that rule is checked against a
    grid oracle lifting bearings by continuity (tests/test_evaluation_oracle.py), for bearing spreads up
    to 89° a side.
    """
    tris, cuts = input_boxes(r_t, r_c, theta_t, theta_c, levels)
    l_lo, _ = _l_extremes(cuts)
    return _alpha_from(tris, cuts, _as_levels(levels), l_lo)


def _core_distance_bound(tris, cuts):
    """An upper bound on |v − v₀| over each level's box, v₀ the core vector: (P, K).

    For one sighting, |r·u(θ) − r₀·u(θ₀)| ≤ |r − r₀| + r·|θ − θ₀| (radians): the chord is shorter
    than the arc.  Summed over the target and the current sighting.
    """
    bound = 0.0
    for i in (0, 1):
        r0 = np.maximum(tris[i][:, 0], 0.0)[:, None]
        th0 = tris[i + 2][:, 0, None]
        dr = np.maximum(r0 - cuts[i, 0], cuts[i, 1] - r0)
        dth = np.maximum(th0 - cuts[i + 2, 0], cuts[i + 2, 1] - th0)
        bound = bound + dr + cuts[i, 1] * dth * DEG
    return bound


def _alpha_from(tris, cuts, h, l_lo):
    alpha0, l0 = core_alpha(tris)
    scale = cuts[0][1] + cuts[1][1]
    defined = l_lo > _ZERO_L_REL * scale
    # Bearing cuts 180° wide or more: the set of v can wind around the origin and no unwrapping
    # rule is safe; such a level says nothing useful about α either.
    defined &= (cuts[2][1] - cuts[2][0] < _MAX_THETA_WIDTH_DEG) & (cuts[3][1] - cuts[3][0] < _MAX_THETA_WIDTH_DEG)
    rel = _alpha_candidates(cuts, alpha0)
    lo, hi = rel.min(axis=0), rel.max(axis=0)
    # Wrapping around α₀ is certainly right where the whole set of v lies in a disc about the core
    # vector v₀ that excludes the origin: then every bearing is within 90° of α₀.  Elsewhere the
    # pair's cuts are re-wrapped level by level from the core outwards.
    wide = (defined & (_core_distance_bound(tris, cuts) >= l0[:, None])).any(axis=1)
    if wide.any():
        # Undefined levels of a wide pair must not steer the chain: give them the core value only.
        d_w = defined[wide]
        lo_w = np.where(d_w, lo[wide], 0.0)
        hi_w = np.where(d_w, hi[wide], 0.0)
        # The level-by-level rule moves a candidate only when it lies 180° or more from the centre
        # of the cut above; every centre lies in [min, max] of the pair's candidates over its
        # defined levels and 0 (the core, and the stand-in of undefined levels).  So where that
        # span is below 180° the rule changes nothing and the cuts around α₀ stand as they are.
        span = np.maximum(hi_w.max(axis=1), 0.0) - np.minimum(lo_w.min(axis=1), 0.0)
        need = np.nonzero(wide)[0][span >= 180.0]
        if need.size:
            rel_w = np.where(defined[need][None], rel[:, need], 0.0)
            lo[need], hi[need] = _unwrap_by_levels(rel_w, h)
    # A range that wraps onto itself (≥ 360°) is the whole circle too.
    defined &= hi - lo < 360.0
    a0 = alpha0[:, None]
    return np.where(defined, a0 + lo, a0 - 180.0), np.where(defined, a0 + hi, a0 + 180.0), defined


def pair_cuts(r_t, r_c, theta_t, theta_c, levels):
    """:func:`l_cuts` and :func:`alpha_cuts` in one call, sharing the boxes and the l extremes.

    Returns
    -------
    l_lo, l_hi, alpha_lo, alpha_hi : ndarray, shape (P, K)
        As from :func:`l_cuts` (mm) and :func:`alpha_cuts` (degrees, unwrapped around the core).
    defined : ndarray of bool, shape (P, K)
        As from :func:`alpha_cuts`.
    """
    tris, cuts = input_boxes(r_t, r_c, theta_t, theta_c, levels)
    l_lo, l_hi = _l_extremes(cuts)
    a_lo, a_hi, defined = _alpha_from(tris, cuts, _as_levels(levels), l_lo)
    return l_lo, l_hi, a_lo, a_hi, defined


def coa(levels, lo, hi):
    """Centre of area of fuzzy numbers given by their cuts (layer-cake form, docs/ENGINEERING-NOTES.md).

    COA = ∫(R² − L²) dh / (2 ∫(R − L) dh) over the given levels (in any order), integrated
    exactly for cut ends that are linear in h between consecutive levels (∫R² dh over a step is
    Δh·(R₀² + R₀R₁ + R₁²)/3) — so a triangular number gives its centroid m + (b − a)/3 exactly, where
    the trapezoid rule would be biased by O(Δh²).  Where the width integral is zero (crisp numbers),
    the centre of the highest level's cut is returned — the core value.

    Parameters
    ----------
    levels : array_like, shape (K,)
        Membership levels h in [0, 1]; they should span [0, 1] (e.g. ``np.linspace(0, 1, 21)``),
        as the integrals run over the levels given.
    lo, hi : array_like, shape (..., K)
        Cut ends at those levels (any unit).

    Returns
    -------
    ndarray, shape (...)
        The centre of area, same unit as the cuts.
    """
    h = _as_levels(levels)
    L, R = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    dh = np.diff(h)
    if (dh < 0).any():  # levels out of order: sort them with their cuts
        order = np.argsort(h, kind="stable")
        h, L, R = h[order], L[..., order], R[..., order]
        dh = np.diff(h)
    R0, R1, L0, L1 = R[..., :-1], R[..., 1:], L[..., :-1], L[..., 1:]
    num_i = np.sum((R0 * R0 + R0 * R1 + R1 * R1 - L0 * L0 - L0 * L1 - L1 * L1) * dh, axis=-1) / 3.0
    den_i = np.sum(0.5 * ((R0 - L0) + (R1 - L1)) * dh, axis=-1)
    core = 0.5 * (L[..., -1] + R[..., -1])
    # Relative zero test: widths that vanish against the values' magnitude are crisp.
    tiny = 1e-12 * (np.abs(core) + 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = num_i / (2.0 * den_i)
    return np.where(den_i > tiny, c, core)


def _mean_expi(ca, sa, cb, sb, d):
    """Mean of e^{ix} over [a, b] (radians) from cos/sin at the ends and d = b − a, as (re, im).

    (e^{ib} − e^{ia})/(i·d); for |d| < 1e-6 the midpoint rule (e^{ia} + e^{ib})/2, whose error
    O(d²) is below rounding there, avoids dividing a cancelled difference by a tiny d.
    """
    small = np.abs(d) < 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(small, 0.0, 1.0 / d)
    re = np.where(small, 0.5 * (ca + cb), (sb - sa) * inv)
    im = np.where(small, 0.5 * (sa + sb), (ca - cb) * inv)
    return re, im


def coa_angle(levels, lo, hi, defined):
    """Circular centre of area of fuzzy bearings given by their cuts.

    The centre is the argument of the first circular moment ∫μ(x)·e^{ix} dx, which in layer-cake
    form is ∫ (e^{iR(h)} − e^{iL(h)})/i dh.  Between two defined levels the cut ends are taken
    linear in h and that integral is exact (∫e^{iR(h)} dh = Δh·e^{i(R₀+R₁)/2}·sinc((R₁−R₀)/2));
    an undefined level (the whole circle) adds nothing to the moment, so a step with one undefined
    end counts half of its defined end's layer.  Crisp cuts (zero width) give the core value.

    Parameters
    ----------
    levels : array_like, shape (K,)
        Membership levels h in [0, 1].
    lo, hi : array_like, shape (..., K)
        Bearing cut ends in degrees (unwrapped, as from :func:`alpha_cuts`).
    defined : array_like of bool, shape (..., K)
        Which levels carry a bearing.

    Returns
    -------
    ndarray, shape (...)
        The centre in degrees in [0, 360); NaN where no level is defined.
    """
    h = _as_levels(levels)
    L = np.asarray(lo, dtype=float) * DEG
    R = np.asarray(hi, dtype=float) * DEG
    d = np.asarray(defined, dtype=bool)
    dh = np.diff(h)
    if (dh < 0).any():  # levels out of order: sort them with their cuts
        order = np.argsort(h, kind="stable")
        h, L, R, d = h[order], L[..., order], R[..., order], d[..., order]
        dh = np.diff(h)
    cL, sL, cR, sR = np.cos(L), np.sin(L), np.cos(R), np.sin(R)
    # exact layer moments for steps with both ends defined: Δh·(mean e^{iR} − mean e^{iL})/i
    rRe, rIm = _mean_expi(cR[..., :-1], sR[..., :-1], cR[..., 1:], sR[..., 1:], R[..., 1:] - R[..., :-1])
    lRe, lIm = _mean_expi(cL[..., :-1], sL[..., :-1], cL[..., 1:], sL[..., 1:], L[..., 1:] - L[..., :-1])
    # (x + iy)/i = y − ix
    step_re, step_im = (rIm - lIm) * dh, -(rRe - lRe) * dh
    K = d.shape[-1]
    if d.all():  # the common case: every level carries a bearing
        m_re, m_im = step_re.sum(axis=-1), step_im.sum(axis=-1)
        top = np.full(d.shape[:-1], K - 1)
        any_def = np.ones(d.shape[:-1], dtype=bool)
    else:
        # one defined end: half a step of that level's layer (e^{iR} − e^{iL})/i
        lay_re = np.where(d, sR - sL, 0.0)
        lay_im = np.where(d, cL - cR, 0.0)
        half_re = 0.5 * dh * (lay_re[..., 1:] + lay_re[..., :-1])
        half_im = 0.5 * dh * (lay_im[..., 1:] + lay_im[..., :-1])
        both = d[..., 1:] & d[..., :-1]
        m_re = np.sum(np.where(both, step_re, half_re), axis=-1)
        m_im = np.sum(np.where(both, step_im, half_im), axis=-1)
        # the highest defined level: the last True along the (ascending) levels
        top = K - 1 - np.argmax(d[..., ::-1], axis=-1)
        any_def = d.any(axis=-1)
    # Crisp (zero-width) numbers: the moment vanishes, use the centre of the highest defined level.
    mid = (0.5 * (L + R)).reshape(-1, K)
    top_c = mid[np.arange(mid.shape[0]), top.reshape(-1)].reshape(top.shape)
    crisp = np.hypot(m_re, m_im) <= 1e-12
    ang = np.where(crisp, top_c, np.arctan2(m_im, m_re)) / DEG
    ang = np.mod(ang, 360.0)
    ang = np.where(ang >= 360.0, 0.0, ang)
    return np.where(any_def, ang, np.nan)
