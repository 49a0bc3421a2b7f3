"""Exact α-cut arithmetic for the homing vector of one matched feature pair (paper eq. 3.2).

A feature P is seen from the target place T at range r_t, bearing θ_t and from the current place C
at r_c, θ_c. The vector from target to current is (DESIGN, paper eq. 2.1)::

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
* α: at an extremum of the bearing over the box, any free range coordinate can be slid to its bound
  without changing α (∂α/∂r_t ∝ r_c·sin Δ: where it vanishes v is parallel to u(θ_t) and sliding r_t
  keeps the direction), so r_t, r_c sit at bounds.  With both bearings free the only critical point
  is v = 0.  With one bearing free the ray from the origin is tangent to the arc that bearing traces:
  θ_t free ⇒ r_t = r_c·cos Δ (then v ⊥ u(θ_t) and α = θ_t ± 90°); θ_c free ⇒ r_c = r_t·cos Δ
  (v ⊥ u(θ_c), α = θ_c ± 90°).  So the candidates per level are 16 vertices plus 32 tangencies.

α is unwrapped around the core value α₀ (level 1).  A level whose l-cut contains 0 says nothing about
α: such a cut is marked undefined (the whole circle).

Ranges are physical and non-negative: a range cut that reaches below 0 is intersected with [0, ∞)
(the membership of a negative range is 0).  All functions are pure and vectorised over pairs P and
levels K; units are whatever the caller uses for ranges (mm in this project) and degrees for angles.
"""

import numpy as np

from omnihoming.errors import BadInput

_DEG = np.pi / 180.0
# l-cut ends below this fraction of the ranges' scale count as 0: rounding in l² near a touching
# pair of sectors is ~1e-16 relative, so 1e-9 keeps "touching" and "just apart" distinguishable.
_ZERO_L_REL = 1e-9
# Bearing ranges reaching further than this from the core are re-unwrapped level by level (see
# _unwrap_by_levels); below it the single unwrap around α₀ is certainly consistent.
_WIDE_REL_DEG = 90.0


def _as_levels(levels):
    h = np.asarray(levels, dtype=float)
    if h.ndim != 1 or h.size == 0:
        raise BadInput("levels must be a non-empty 1-D sequence, got shape %s" % (h.shape,))
    if not np.all((h >= 0.0) & (h <= 1.0)):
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


def _boxes(r_t, r_c, theta_t, theta_c, levels):
    """The four input cuts per pair and level, each (lo, hi) of shape (P, K); ranges clipped at 0."""
    h = _as_levels(levels)
    tris = [_as_tri(x, n) for x, n in ((r_t, "r_t"), (r_c, "r_c"), (theta_t, "theta_t"), (theta_c, "theta_c"))]
    shape = tris[0].shape
    if len(shape) != 2 or any(t.shape != shape for t in tris):
        raise BadInput("r_t, r_c, theta_t, theta_c must all have shape (P, 3), got %s"
                       % [t.shape for t in tris])
    s = 1.0 - h
    cuts = []
    for i, t in enumerate(tris):
        m = t[:, 0, None]
        lo, hi = m - s * t[:, 1, None], m + s * t[:, 2, None]
        if i < 2:
            lo, hi = np.maximum(lo, 0.0), np.maximum(hi, 0.0)
        cuts.append((lo, hi))
    return tris, cuts


def _sin2_half_range(d_lo, d_hi):
    """Exact [min, max] of sin²(Δ/2) for Δ in [d_lo, d_hi] degrees (elementwise)."""
    s_lo = np.sin(0.5 * _DEG * d_lo) ** 2
    s_hi = np.sin(0.5 * _DEG * d_hi) ** 2
    # sin²(Δ/2) is 0 at multiples of 360° and 1 at 180° + multiples of 360°.
    has_0 = np.ceil(d_lo / 360.0) * 360.0 <= d_hi
    has_180 = np.ceil((d_lo - 180.0) / 360.0) * 360.0 + 180.0 <= d_hi
    s_min = np.where(has_0, 0.0, np.minimum(s_lo, s_hi))
    s_max = np.where(has_180, 1.0, np.maximum(s_lo, s_hi))
    return s_min, s_max


def _l2(rt, rc, s):
    # l² = (r_t − r_c)² + 4 r_t r_c sin²(Δ/2): the law of cosines without cancellation near l = 0.
    return (rt - rc) ** 2 + 4.0 * rt * rc * s


def _l_extremes(cuts):
    (rt_lo, rt_hi), (rc_lo, rc_hi), (tt_lo, tt_hi), (tc_lo, tc_hi) = cuts
    s_min, s_max = _sin2_half_range(tt_lo - tc_hi, tt_hi - tc_lo)
    # max: convex in each range ⇒ an r-corner, at the widest angle.
    hi2 = np.maximum(np.maximum(_l2(rt_lo, rc_lo, s_max), _l2(rt_lo, rc_hi, s_max)),
                     np.maximum(_l2(rt_hi, rc_lo, s_max), _l2(rt_hi, rc_hi, s_max)))
    # min: convex quadratic over the r-box at the narrowest angle ⇒ on an edge, at the projection
    # of the fixed coordinate onto the other one (cos Δ·r), clamped to the box.
    c = 1.0 - 2.0 * s_min
    e1 = _l2(rt_lo, np.clip(c * rt_lo, rc_lo, rc_hi), s_min)
    e2 = _l2(rt_hi, np.clip(c * rt_hi, rc_lo, rc_hi), s_min)
    e3 = _l2(np.clip(c * rc_lo, rt_lo, rt_hi), rc_lo, s_min)
    e4 = _l2(np.clip(c * rc_hi, rt_lo, rt_hi), rc_hi, s_min)
    lo2 = np.minimum(np.minimum(e1, e2), np.minimum(e3, e4))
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
    _, cuts = _boxes(r_t, r_c, theta_t, theta_c, levels)
    return _l_extremes(cuts)


def _wrap180(x):
    """x wrapped into [−180, 180) degrees."""
    return (x + 180.0) % 360.0 - 180.0


def _alpha_rel_candidates(cuts, alpha0):
    """Bearing candidates relative to α₀ (wrapped to [−180, 180)), shape (48, P, K), NaN if absent."""
    (rt_lo, rt_hi), (rc_lo, rc_hi), (tt_lo, tt_hi), (tc_lo, tc_hi) = cuts
    a0 = alpha0[:, None]
    rts = np.stack([rt_lo, rt_hi])  # (2, P, K)
    rcs = np.stack([rc_lo, rc_hi])
    tts = np.stack([tt_lo, tt_hi]) - a0  # bearings in the frame where α₀ is the x axis
    tcs = np.stack([tc_lo, tc_hi]) - a0
    ct, st = np.cos(_DEG * tts), np.sin(_DEG * tts)
    cc, sc = np.cos(_DEG * tcs), np.sin(_DEG * tcs)
    # 16 vertices: index order (r_t, r_c, θ_t, θ_c).
    vx = rts[:, None, None, None] * ct[None, None, :, None] - rcs[None, :, None, None] * cc[None, None, None, :]
    vy = rts[:, None, None, None] * st[None, None, :, None] - rcs[None, :, None, None] * sc[None, None, None, :]
    vert = np.arctan2(vy, vx).reshape(16, *rt_lo.shape) / _DEG

    # Tangencies. θ_t free, θ_c at a bound: r_t = r_c cos Δ, Δ = ±δ, δ = acos(r_t/r_c) (needs r_t ≤ r_c);
    # θ_t = θ_c + Δ and α = θ_t ± 90° (the sign of Δ).  θ_c free: r_c = r_t cos Δ, θ_c = θ_t − Δ,
    # α = θ_c ± 90° = θ_t ∓ δ ± 90°.
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio_a = rts[:, None] / rcs[None, :]  # (2, 2, P, K): r_t / r_c
        ratio_b = rcs[None, :] / rts[:, None]  # r_c / r_t
    delta_a = np.where(ratio_a <= 1.0, np.arccos(np.minimum(ratio_a, 1.0)), np.nan) / _DEG
    delta_b = np.where(ratio_b <= 1.0, np.arccos(np.minimum(ratio_b, 1.0)), np.nan) / _DEG
    sign = np.array([1.0, -1.0])[:, None, None, None, None, None]  # (2 signs, 2 r_t, 2 r_c, 2 bound, P, K)
    tt_w = (tt_hi - tt_lo)[None, None, None, None]
    tc_w = (tc_hi - tc_lo)[None, None, None, None]
    # θ_t free
    tt_cand = tcs[None, None, None] + sign * delta_a[None, :, :, None]
    ok_a = np.mod(tt_cand - tts[0][None, None, None, None], 360.0) <= tt_w
    rel_a = np.where(ok_a, tt_cand + sign * 90.0, np.nan)
    # θ_c free
    tc_cand = tts[None, None, None] - sign * delta_b[None, :, :, None]
    ok_b = np.mod(tc_cand - tcs[0][None, None, None, None], 360.0) <= tc_w
    rel_b = np.where(ok_b, tc_cand + sign * 90.0, np.nan)
    tang = np.concatenate([rel_a.reshape(16, *rt_lo.shape), rel_b.reshape(16, *rt_lo.shape)])
    return np.concatenate([vert, _wrap180(tang)])


def _core_alpha(tris):
    rt, rc, tt, tc = (t[:, 0] for t in tris)
    vx = rt * np.cos(_DEG * tt) - rc * np.cos(_DEG * tc)
    vy = rt * np.sin(_DEG * tt) - rc * np.sin(_DEG * tc)
    return np.arctan2(vy, vx) / _DEG, np.hypot(vx, vy)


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
        r = centre + _wrap180(rel[:, :, k] - centre)
        lo[:, k] = np.nanmin(r, axis=0)
        hi[:, k] = np.nanmax(r, axis=0)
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
        False where the l-cut contains 0: the box contains v = 0 and says nothing about α.
    """
    tris, cuts = _boxes(r_t, r_c, theta_t, theta_c, levels)
    h = _as_levels(levels)
    alpha0, l0 = _core_alpha(tris)
    l_lo, _ = _l_extremes(cuts)
    scale = cuts[0][1] + cuts[1][1]
    defined = l_lo > _ZERO_L_REL * scale
    rel = _alpha_rel_candidates(cuts, alpha0)
    with np.errstate(invalid="ignore"):
        lo = np.nanmin(rel, axis=0)
        hi = np.nanmax(rel, axis=0)
    wide = np.any(defined & ((lo < -_WIDE_REL_DEG) | (hi > _WIDE_REL_DEG)), axis=1)
    if np.any(wide):
        # Undefined levels of a wide pair must not steer the chain: give them the core value only.
        rel_w = np.where(defined[wide][None], rel[:, wide], np.nan)
        rel_w[0] = np.where(defined[wide], rel_w[0], 0.0)
        lo_w, hi_w = _unwrap_by_levels(rel_w, h)
        lo[wide], hi[wide] = lo_w, hi_w
    # A range that wraps onto itself (≥ 360°) is the whole circle too.
    defined = defined & (hi - lo < 360.0)
    lo = np.where(defined, lo, -180.0)
    hi = np.where(defined, hi, 180.0)
    a0 = alpha0[:, None]
    return a0 + lo, a0 + hi, defined


def coa(levels, lo, hi):
    """Centre of area of fuzzy numbers given by their cuts (layer-cake form, FIELD-NOTES).

    COA = ∫(R² − L²) dh / (2 ∫(R − L) dh), integrated by the trapezoid rule over the given levels
    (sorted internally).  Where the width integral is zero (crisp numbers), the centre of the highest
    level's cut is returned — the core value.

    Parameters
    ----------
    levels : array_like, shape (K,)
        Membership levels h in [0, 1].
    lo, hi : array_like, shape (..., K)
        Cut ends at those levels (any unit).

    Returns
    -------
    ndarray, shape (...)
        The centre of area, same unit as the cuts.
    """
    h = _as_levels(levels)
    order = np.argsort(h, kind="stable")
    h = h[order]
    L = np.asarray(lo, dtype=float)[..., order]
    R = np.asarray(hi, dtype=float)[..., order]
    dh = np.diff(h)
    num = R * R - L * L
    den = R - L
    num_i = np.sum(0.5 * (num[..., 1:] + num[..., :-1]) * dh, axis=-1)
    den_i = np.sum(0.5 * (den[..., 1:] + den[..., :-1]) * dh, axis=-1)
    core = 0.5 * (L[..., -1] + R[..., -1])
    # Relative zero test: widths that vanish against the values' magnitude are crisp.
    tiny = 1e-12 * (np.abs(core) + 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = num_i / (2.0 * den_i)
    return np.where(den_i > tiny, c, core)


def coa_angle(levels, lo, hi, defined):
    """Circular centre of area of fuzzy bearings given by their cuts.

    The first circular moment ∫μ(x)·e^{ix} dx in layer-cake form is
    ∫ 2·sin(w/2)·e^{i·c} dh over the levels, with w = R − L and c = (R + L)/2 (radians); its argument
    is the centre.  Undefined levels (the whole circle) add nothing to that moment, so they are left
    out.  Crisp cuts (w = 0 everywhere) give the core value.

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
    order = np.argsort(h, kind="stable")
    h = h[order]
    L = np.asarray(lo, dtype=float)[..., order]
    R = np.asarray(hi, dtype=float)[..., order]
    d = np.asarray(defined, dtype=bool)[..., order]
    w = (R - L) * _DEG
    c = 0.5 * (R + L) * _DEG
    mag = np.where(d, 2.0 * np.sin(0.5 * np.minimum(w, 2 * np.pi)), 0.0)
    zx, zy = mag * np.cos(c), mag * np.sin(c)
    dh = np.diff(h)
    sx = np.sum(0.5 * (zx[..., 1:] + zx[..., :-1]) * dh, axis=-1)
    sy = np.sum(0.5 * (zy[..., 1:] + zy[..., :-1]) * dh, axis=-1)
    # Crisp (zero-width) numbers: the moment vanishes, use the centre of the highest defined level.
    top = np.where(d, np.arange(d.shape[-1]), -1).max(axis=-1)
    any_def = top >= 0
    top_c = np.take_along_axis(c, np.maximum(top, 0)[..., None], axis=-1)[..., 0]
    crisp = np.hypot(sx, sy) <= 1e-12
    ang = np.where(crisp, top_c, np.arctan2(sy, sx)) / _DEG
    return np.where(any_def, np.mod(ang, 360.0), np.nan)


def _grid_f(rt, rc, tt, tc):
    """v's components on a broadcast grid of (r_t, r_c, θ_t, θ_c) (degrees)."""
    vx = rt * np.cos(_DEG * tt) - rc * np.cos(_DEG * tc)
    vy = rt * np.sin(_DEG * tt) - rc * np.sin(_DEG * tc)
    return vx, vy


def _lift_grid(rel):
    """Unwrap bearings (degrees) on a 4-D grid by continuity from its first corner."""
    p = np.deg2rad(rel)
    p[:, 0, 0, 0] = np.unwrap(p[:, 0, 0, 0])
    p[:, :, 0, 0] = np.unwrap(p[:, :, 0, 0], axis=1)
    p[:, :, :, 0] = np.unwrap(p[:, :, :, 0], axis=2)
    p = np.unwrap(p, axis=3)
    return np.rad2deg(p)


def _zoom(box, idx, n, step_frac):
    """A finer grid around grid index ``idx`` of ``box`` (list of (lo, hi)), one step either side."""
    axes = []
    for (lo, hi), i, nn in zip(box, idx, n):
        step = (hi - lo) / max(nn - 1, 1)
        x = lo + i * step
        a, b = max(lo, x - step), min(hi, x + step)
        axes.append((a, b))
    return axes


def _axes(box, n):
    return [np.linspace(lo, hi, n) for lo, hi in box]


def sup_min_oracle(r_t, r_c, theta_t, theta_c, levels, n=11, zoom_n=7, zooms=8):
    """Brute-force extension-principle cuts, to check :func:`l_cuts` and :func:`alpha_cuts`.

    By the extension principle (paper eq. 3.4) the output membership at y is the sup over
    f⁻¹(y) of min_i μ_i(x_i); its cut at level h is therefore f over the set {x : min_i μ_i(x_i) ≥ h},
    which for triangular inputs is exactly the box of the four input cuts.  This oracle searches that
    box exhaustively: f on an ``n``⁴ grid (ends included), then ``zooms`` rounds of a ``zoom_n``⁴
    grid one step around each extreme found.  Every value it reports is f at a point of the box, so
    its cuts lie inside the exact ones; it knows nothing of tangencies or projections.

    Bearings are lifted by continuity over the grid (not by the candidates' rule) and placed so the
    grid point nearest the core lies within ±180° of the core bearing α₀.

    Parameters
    ----------
    r_t, r_c, theta_t, theta_c : array_like, shape (P, 3)
        As for :func:`l_cuts` (mm, degrees).
    levels : array_like, shape (K,)
        Membership levels in [0, 1].
    n, zoom_n, zooms : int
        Grid sizes and the number of refinement rounds.

    Returns
    -------
    dict of ndarray, shape (P, K)
        ``l_lo``, ``l_hi`` (mm), ``alpha_lo``, ``alpha_hi`` (degrees, unwrapped around α₀),
        ``defined`` (False where the searched l-minimum is 0 within 1e-6 of the ranges' scale).
    """
    tris, cuts = _boxes(r_t, r_c, theta_t, theta_c, levels)
    alpha0, _ = _core_alpha(tris)
    P, K = cuts[0][0].shape
    out = {k: np.empty((P, K)) for k in ("l_lo", "l_hi", "alpha_lo", "alpha_hi")}
    out["defined"] = np.empty((P, K), dtype=bool)
    u0 = alpha0
    for p in range(P):
        core = [t[p, 0] for t in tris]
        core = [max(core[0], 0.0), max(core[1], 0.0), core[2], core[3]]
        for k in range(K):
            box = [(c[0][p, k], c[1][p, k]) for c in cuts]
            ax = _axes(box, n)
            g = np.meshgrid(*ax, indexing="ij")
            vx, vy = _grid_f(*g)
            ll = np.hypot(vx, vy)
            rel = np.arctan2(vy * np.cos(_DEG * u0[p]) - vx * np.sin(_DEG * u0[p]),
                             vx * np.cos(_DEG * u0[p]) + vy * np.sin(_DEG * u0[p])) / _DEG
            lifted = _lift_grid(rel)
            near = tuple(int(np.argmin(np.abs(a - c))) for a, c in zip(ax, core))
            lifted -= 360.0 * np.round(lifted[near] / 360.0)
            res = {}
            for key, val, sgn in (("l_lo", ll, 1), ("l_hi", ll, -1),
                                  ("alpha_lo", lifted, 1), ("alpha_hi", lifted, -1)):
                flat = int(np.argmin(sgn * val))
                best = val.flat[flat]
                idx = np.unravel_index(flat, val.shape)
                sub, sub_n = box, [n] * 4
                for _ in range(zooms):
                    sub = _zoom(sub, idx, sub_n, None)
                    sub_n = [zoom_n] * 4
                    zg = np.meshgrid(*_axes(sub, zoom_n), indexing="ij")
                    zx, zy = _grid_f(*zg)
                    if key.startswith("l"):
                        zv = np.hypot(zx, zy)
                    else:
                        za = np.arctan2(zy, zx) / _DEG - u0[p]
                        zv = best + _wrap180(za - best)
                    flat = int(np.argmin(sgn * zv))
                    idx = np.unravel_index(flat, zv.shape)
                    if sgn * zv.flat[flat] < sgn * best:
                        best = zv.flat[flat]
                res[key] = best
            for key in res:
                out[key][p, k] = res[key]
            scale = box[0][1] + box[1][1]
            out["defined"][p, k] = res["l_lo"] > 1e-6 * scale
    out["alpha_lo"] += alpha0[:, None]
    out["alpha_hi"] += alpha0[:, None]
    return out


def random_pairs(n_pairs, rng):
    """Random fuzzy pair inputs for exactness checks: half from plausible homing geometry, half harsh.

    Plausible: target at the origin, current 0.3–1.5 m away in any direction, a feature 0.5–6 m from
    the target; spreads up to 15 % of the range and up to 8° of bearing, asymmetric.  Harsh: the two
    sightings nearly coincide (r_c ≈ r_t, θ_c ≈ θ_t), where interior extrema and undefined bearings
    appear.  Returns r_t, r_c, theta_t, theta_c, each (P, 3) as (m, a, b) in mm / degrees.
    """
    P = int(n_pairs)
    half = P // 2
    base = rng.uniform(300.0, 1500.0, half)
    dirn = rng.uniform(0.0, 2 * np.pi, half)
    C = np.stack([base * np.cos(dirn), base * np.sin(dirn)], axis=1)
    dist = rng.uniform(500.0, 6000.0, half)
    fdir = rng.uniform(0.0, 2 * np.pi, half)
    F = np.stack([dist * np.cos(fdir), dist * np.sin(fdir)], axis=1)
    rt_m = np.hypot(*F.T)
    rc_m = np.hypot(*(F - C).T)
    tt_m = np.degrees(np.arctan2(F[:, 1], F[:, 0])) % 360.0
    tc_m = np.degrees(np.arctan2(F[:, 1] - C[:, 1], F[:, 0] - C[:, 0])) % 360.0
    m = P - half
    rt2 = rng.uniform(500.0, 6000.0, m)
    rc2 = rt2 * (1.0 + rng.normal(0.0, 0.03, m))
    tt2 = rng.uniform(0.0, 360.0, m)
    tc2 = (tt2 + rng.normal(0.0, 3.0, m)) % 360.0
    rt_m, rc_m = np.concatenate([rt_m, rt2]), np.concatenate([rc_m, rc2])
    tt_m, tc_m = np.concatenate([tt_m, tt2]), np.concatenate([tc_m, tc2])

    def tri(mv, spread_max):
        return np.stack([mv, rng.uniform(0.0, 1.0, P) * spread_max, rng.uniform(0.0, 1.0, P) * spread_max], axis=1)

    return tri(rt_m, 0.15 * rt_m), tri(rc_m, 0.15 * rc_m), tri(tt_m, 8.0), tri(tc_m, 8.0)


def exactness_report(n_random, rng, levels=(0.0, 0.3, 0.6, 0.9)):
    """Worst gap between :func:`l_cuts`/:func:`alpha_cuts` and :func:`sup_min_oracle`, for the bench.

    Each cut's gap is max(|lo − lo_oracle|, |hi − hi_oracle|) divided by the cut's width (the goal is
    ≤ 0.5 %).  Bearing cuts are compared where both sides call them defined and the oracle's l-cut
    stays clear of 0 (by 1 % of its width), where lifting on a grid is unambiguous.

    Parameters
    ----------
    n_random : int
        Number of random pairs (:func:`random_pairs`).
    rng : numpy.random.Generator
    levels : sequence of float
        Levels to compare (level 1 has zero width and is left out by default).

    Returns
    -------
    dict
        ``pairs``, ``l_cuts``, ``alpha_cuts`` (numbers compared), ``l_worst_gap_frac``,
        ``alpha_worst_gap_frac``, ``l_beyond_oracle`` / ``alpha_beyond_oracle`` (cuts where the
        oracle found a value outside ours: ours too narrow), ``defined_disagree`` (levels where our
        and the oracle's "l-cut contains 0" differ, counted only away from the tolerance band).
    """
    rt, rc, tt, tc = random_pairs(n_random, rng)
    lv = np.asarray(levels, dtype=float)
    llo, lhi = l_cuts(rt, rc, tt, tc, lv)
    alo, ahi, dfn = alpha_cuts(rt, rc, tt, tc, lv)
    o = sup_min_oracle(rt, rc, tt, tc, lv)
    w = np.maximum(lhi - llo, 1e-12)
    lgap = np.maximum(np.abs(llo - o["l_lo"]), np.abs(lhi - o["l_hi"])) / w
    tol_l = 1e-9 * (lhi + 1.0)
    l_beyond = (o["l_lo"] < llo - tol_l) | (o["l_hi"] > lhi + tol_l)
    comp = dfn & o["defined"] & (o["l_lo"] > 0.01 * (o["l_hi"] - o["l_lo"]))
    aw = np.maximum(ahi - alo, 1e-12)
    agap = np.maximum(np.abs(alo - o["alpha_lo"]), np.abs(ahi - o["alpha_hi"])) / aw
    a_beyond = comp & ((o["alpha_lo"] < alo - 1e-9) | (o["alpha_hi"] > ahi + 1e-9))
    clear = o["l_lo"] > 1e-3 * (o["l_hi"] + 1.0)
    disagree = (dfn != o["defined"]) & (clear | (llo > 1e-3 * (lhi + 1.0)))
    return {
        "pairs": int(len(rt)),
        "levels": [float(x) for x in lv],
        "l_cuts": int(lgap.size),
        "alpha_cuts": int(comp.sum()),
        "l_worst_gap_frac": float(lgap.max()),
        "alpha_worst_gap_frac": float(agap[comp].max()) if comp.any() else None,
        "l_beyond_oracle": int(l_beyond.sum()),
        "alpha_beyond_oracle": int(a_beyond.sum()),
        "defined_disagree": int(disagree.sum()),
    }
