"""The brute-force check of the exact α-cut arithmetic (:mod:`omnihoming.method.fuzzy`).

:func:`sup_min_oracle` computes each cut of l̃ and α̃ by searching the box of the four input cuts
on a grid, zoomed in and polished by a local optimiser — the definition of the extension principle,
slow and independent of the closed-form candidates ``fuzzy`` evaluates. :func:`random_pairs` draws
pair inputs where the difficult cases live, :func:`exactness_report` (a ``homing bench`` figure)
gives the worst gap between the two, and :func:`cut_points` returns the box points that attain each
cut end (the witnesses that the cuts are not too wide).
"""

import numpy as np

from omnihoming.errors import BadInput
# fuzzy's own box construction and bearing helpers: the oracle searches the same boxes
from omnihoming.method.fuzzy import (DEG, alpha_cuts, core_alpha, input_boxes, l_cuts, l_squared, mod360,
                                     wrap180_rint)


def _grid_f(rt, rc, tt, tc):
    """v's components on a broadcast grid of (r_t, r_c, θ_t, θ_c) (degrees)."""
    vx = rt * np.cos(DEG * tt) - rc * np.cos(DEG * tc)
    vy = rt * np.sin(DEG * tt) - rc * np.sin(DEG * tc)
    return vx, vy


def _lift_grid(rel):
    """Unwrap bearings (degrees) on a 4-D grid by continuity from its first corner."""
    p = np.deg2rad(rel)
    p[:, 0, 0, 0] = np.unwrap(p[:, 0, 0, 0])
    p[:, :, 0, 0] = np.unwrap(p[:, :, 0, 0], axis=1)
    p[:, :, :, 0] = np.unwrap(p[:, :, :, 0], axis=2)
    p = np.unwrap(p, axis=3)
    return np.rad2deg(p)


def _zoom(box, idx, n):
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


def _polish(key, sgn, best, x0, box, alpha0):
    """Improve one oracle extreme by a bounded local descent from x0; returns the better value.

    The objective is f itself (l, or the bearing lifted next to ``best``) with its plain calculus
    gradient: ∂v/∂r_t = u(θ_t), ∂v/∂r_c = −u(θ_c), ∂v/∂θ_t = r_t·u(θ_t + 90°), ∂v/∂θ_c =
    −r_c·u(θ_c + 90°) (per radian); ∂l = v·∂v/l, ∂α = (v × ∂v)/l².
    """
    from scipy.optimize import minimize  # a test-only dependency: imported when used

    lo = np.array([b[0] for b in box])
    hi = np.array([b[1] for b in box])
    span = hi - lo
    if not np.all(span > 0):
        return best

    def f(u):
        rt, rc, tt, tc = lo + u * span
        ct, st = np.cos(DEG * tt), np.sin(DEG * tt)
        cc, sc = np.cos(DEG * tc), np.sin(DEG * tc)
        vx, vy = rt * ct - rc * cc, rt * st - rc * sc
        dvx = np.array([ct, -cc, -rt * st * DEG, rc * sc * DEG]) * span
        dvy = np.array([st, -sc, rt * ct * DEG, -rc * cc * DEG]) * span
        l2 = vx * vx + vy * vy
        if key.startswith("l"):
            ll = np.sqrt(l2)
            g = (vx * dvx + vy * dvy) / ll if ll > 0 else np.zeros(4)
            return sgn * ll, sgn * g
        a = np.arctan2(vy, vx) / DEG - alpha0
        val = best + wrap180_rint(a - best)
        g = (vx * dvy - vy * dvx) / l2 / DEG if l2 > 0 else np.zeros(4)
        return sgn * val, sgn * g

    res = minimize(f, np.clip((np.asarray(x0) - lo) / span, 0.0, 1.0), jac=True,
                   method="TNC", bounds=[(0.0, 1.0)] * 4, options={"maxfun": 200})
    val = sgn * f(np.clip(res.x, 0.0, 1.0))[0]
    return val if sgn * val < sgn * best else best


def sup_min_oracle(r_t, r_c, theta_t, theta_c, levels, n=11, zoom_n=7, zooms=8, polish=("l_lo", "l_hi", "alpha_lo", "alpha_hi")):
    """Brute-force extension-principle cuts, to check :func:`l_cuts` and :func:`alpha_cuts`.

    By the extension principle (paper eq. 3.4) the output membership at y is the sup over
    f⁻¹(y) of min_i μ_i(x_i); its cut at level h is therefore f over the set {x : min_i μ_i(x_i) ≥ h},
    which for triangular inputs is exactly the box of the four input cuts.  This oracle searches that
    box exhaustively: f on an ``n``⁴ grid (ends included), then ``zooms`` rounds of a ``zoom_n``⁴
    grid one step around each extreme found, then, for the ends named in ``polish``, a bounded
    truncated-Newton descent (scipy TNC, analytic gradient) from the best point: the minimum of l
    can sit in a narrow valley along r_t ≈ r_c·cos Δ that a zooming grid cannot follow (it stalls
    up to ~0.2 % of the width short).  Every value it
    reports is f at a point of the box, so its cuts lie inside the exact ones; it knows nothing of
    tangencies or projections.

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
    polish : collection of str
        Which ends ("l_lo", "l_hi", "alpha_lo", "alpha_hi") to finish with a local descent.

    Returns
    -------
    dict of ndarray, shape (P, K)
        ``l_lo``, ``l_hi`` (mm), ``alpha_lo``, ``alpha_hi`` (degrees, unwrapped around α₀),
        ``defined`` (False where the searched l-minimum is 0 within 1e-6 of the ranges' scale).
    """
    tris, cuts = input_boxes(r_t, r_c, theta_t, theta_c, levels)
    alpha0, _ = core_alpha(tris)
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
            rel = np.arctan2(vy * np.cos(DEG * u0[p]) - vx * np.sin(DEG * u0[p]),
                             vx * np.cos(DEG * u0[p]) + vy * np.sin(DEG * u0[p])) / DEG
            lifted = _lift_grid(rel)
            near = tuple(int(np.argmin(np.abs(a - c))) for a, c in zip(ax, core))
            lifted -= 360.0 * np.round(lifted[near] / 360.0)
            res = {}
            for key, val, sgn in (("l_lo", ll, 1), ("l_hi", ll, -1),
                                  ("alpha_lo", lifted, 1), ("alpha_hi", lifted, -1)):
                flat = int(np.argmin(sgn * val))
                best = val.flat[flat]
                idx = np.unravel_index(flat, val.shape)
                best_x = [a[i] for a, i in zip(ax, idx)]
                sub, sub_n = box, [n] * 4
                for _ in range(zooms):
                    sub = _zoom(sub, idx, sub_n)
                    sub_n = [zoom_n] * 4
                    z_ax = _axes(sub, zoom_n)
                    zx, zy = _grid_f(*np.meshgrid(*z_ax, indexing="ij"))
                    if key.startswith("l"):
                        zv = np.hypot(zx, zy)
                    else:
                        za = np.arctan2(zy, zx) / DEG - u0[p]
                        zv = best + wrap180_rint(za - best)
                    flat = int(np.argmin(sgn * zv))
                    idx = np.unravel_index(flat, zv.shape)
                    if sgn * zv.flat[flat] < sgn * best:
                        best = zv.flat[flat]
                        best_x = [a[i] for a, i in zip(z_ax, idx)]
                if key in polish:
                    best = _polish(key, sgn, best, best_x, box, u0[p])
                res[key] = best
            for key in res:
                out[key][p, k] = res[key]
            scale = box[0][1] + box[1][1]
            out["defined"][p, k] = res["l_lo"] > 1e-6 * scale
    out["alpha_lo"] += alpha0[:, None]
    out["alpha_hi"] += alpha0[:, None]
    return out


def _homing_geometry(n, rng):
    """Crisp (r_t, r_c, θ_t, θ_c) for target at the origin, current 0.3–1.5 m away, feature 0.5–6 m."""
    base = rng.uniform(300.0, 1500.0, n)
    dirn = rng.uniform(0.0, 2 * np.pi, n)
    cx, cy = base * np.cos(dirn), base * np.sin(dirn)
    dist = rng.uniform(500.0, 6000.0, n)
    fdir = rng.uniform(0.0, 2 * np.pi, n)
    fx, fy = dist * np.cos(fdir), dist * np.sin(fdir)
    return (np.hypot(fx, fy), np.hypot(fx - cx, fy - cy),
            np.degrees(np.arctan2(fy, fx)) % 360.0, np.degrees(np.arctan2(fy - cy, fx - cx)) % 360.0)


def random_pairs(n_pairs, rng, kind="mixed"):
    """Random fuzzy pair inputs (r_t, r_c, θ_t, θ_c), each (P, 3) as (m, a, b) in mm / degrees.

    kind:
      ``"scene"`` — homing geometry (target at the origin, current 0.3–1.5 m away, feature 0.5–6 m
      from the target) with spreads like the fuzzifier's (docs/CALIBRATION.md): 10–100 mm of range,
      0.05–1° of bearing, asymmetric.
      ``"wide"`` — the same geometry with spreads up to 15 % of the range and 8° of bearing.
      ``"near"`` — the two sightings nearly coincide (r_c ≈ r_t, θ_c ≈ θ_t) with wide spreads, where
      interior extrema, tangencies and undefined bearings appear.
      ``"mixed"`` — a third of each.
    """
    P = int(n_pairs)
    if kind == "mixed":
        n1, n2 = P // 3, P // 3
        parts = [random_pairs(n1, rng, "scene"), random_pairs(n2, rng, "wide"),
                 random_pairs(P - n1 - n2, rng, "near")]
        return tuple(np.concatenate([p[i] for p in parts]) for i in range(4))
    if kind in ("scene", "wide"):
        rt_m, rc_m, tt_m, tc_m = _homing_geometry(P, rng)
    elif kind == "near":
        rt_m = rng.uniform(500.0, 6000.0, P)
        rc_m = rt_m * (1.0 + rng.normal(0.0, 0.03, P))
        tt_m = rng.uniform(0.0, 360.0, P)
        tc_m = (tt_m + rng.normal(0.0, 3.0, P)) % 360.0
    else:
        raise BadInput("unknown kind of random pairs: %r" % (kind,))

    def tri(mv, lo, hi):
        return np.stack([mv, rng.uniform(lo, hi, P), rng.uniform(lo, hi, P)], axis=1)

    if kind == "scene":
        return tri(rt_m, 10.0, 100.0), tri(rc_m, 10.0, 100.0), tri(tt_m, 0.05, 1.0), tri(tc_m, 0.05, 1.0)
    return tri(rt_m, 0.0, 0.15 * rt_m), tri(rc_m, 0.0, 0.15 * rc_m), tri(tt_m, 0.0, 8.0), tri(tc_m, 0.0, 8.0)


def exactness_report(n_random, rng, levels=(0.0, 0.3, 0.6, 0.9)):
    """Worst gap between :func:`l_cuts`/:func:`alpha_cuts` and :func:`sup_min_oracle`, for the bench.

    Each cut's gap is max(|lo − lo_oracle|, |hi − hi_oracle|) divided by the cut's width (the goal is
    ≤ 0.5 %).  Bearing cuts are compared where both sides call them defined and the oracle's l-cut
    stays clear of 0 (by 1 % of its width), where lifting on a grid is unambiguous.

    Parameters
    ----------
    n_random : int
        Number of random pairs (:func:`random_pairs`).
    rng : numpy.random.Generator or int
        The random source (an int seeds a new generator).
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
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(rng)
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


def _best_ranges(points, s, pick):
    """The (r_t, r_c) of ``points`` (per-box arrays) whose l² at sin²(Δ/2) = ``s`` ``pick``
    (np.argmax / np.argmin) chooses, box by box."""
    i = pick(np.stack([l_squared(a, b, s) for a, b in points]), axis=0)
    return np.choose(i, [a for a, _ in points]), np.choose(i, [b for _, b in points])


def _place_delta(delta, tt_lo, tc_lo):
    """(θ_t, θ_c) in the box with θ_t − θ_c = delta, for delta in [θ_t,lo − θ_c,hi, θ_t,hi − θ_c,lo]."""
    tt = np.maximum(tt_lo, delta + tc_lo)
    return tt, tt - delta


def cut_points(r_t, r_c, theta_t, theta_c, levels):
    """Points of the box that attain each cut end: the witnesses that the cuts are not too wide.

    Parameters
    ----------
    r_t, r_c, theta_t, theta_c : array_like, shape (P, 3)
        As for :func:`l_cuts` (mm, degrees).
    levels : array_like, shape (K,)

    Returns
    -------
    dict of ndarray, shape (P, K, 4)
        ``l_lo``, ``l_hi``, ``alpha_lo``, ``alpha_hi``: for each cut end a point
        (r_t, r_c, θ_t, θ_c) of that level's box where l (or the bearing, modulo 360°) equals it.
        For undefined bearing levels the α points are the core point.
    """
    tris, cuts = input_boxes(r_t, r_c, theta_t, theta_c, levels)
    (rt_lo, rt_hi), (rc_lo, rc_hi), (tt_lo, tt_hi), (tc_lo, tc_hi) = cuts
    d_lo, d_hi = tt_lo - tc_hi, tt_hi - tc_lo
    s_lo, s_hi = np.sin(0.5 * DEG * d_lo) ** 2, np.sin(0.5 * DEG * d_hi) ** 2
    k0 = np.ceil(d_lo / 360.0) * 360.0
    k180 = np.ceil((d_lo - 180.0) / 360.0) * 360.0 + 180.0
    d_min = np.where(k0 <= d_hi, k0, np.where(s_lo <= s_hi, d_lo, d_hi))
    d_max = np.where(k180 <= d_hi, k180, np.where(s_lo >= s_hi, d_lo, d_hi))
    s_min, s_max = np.sin(0.5 * DEG * d_min) ** 2, np.sin(0.5 * DEG * d_max) ** 2
    out = {}
    # l max: the best r-corner at d_max.
    corners = [(rt_lo, rc_lo), (rt_lo, rc_hi), (rt_hi, rc_lo), (rt_hi, rc_hi)]
    rts, rcs = _best_ranges(corners, s_max, np.argmax)
    tt, tc = _place_delta(d_max, tt_lo, tc_lo)
    out["l_hi"] = np.stack([rts, rcs, tt, tc], axis=-1)
    # l min: the best edge projection at d_min.
    c = 1.0 - 2.0 * s_min
    edges = [(rt_lo, np.clip(c * rt_lo, rc_lo, rc_hi)), (rt_hi, np.clip(c * rt_hi, rc_lo, rc_hi)),
             (np.clip(c * rc_lo, rt_lo, rt_hi), rc_lo), (np.clip(c * rc_hi, rt_lo, rt_hi), rc_hi)]
    rts, rcs = _best_ranges(edges, s_min, np.argmin)
    tt, tc = _place_delta(d_min, tt_lo, tc_lo)
    out["l_lo"] = np.stack([rts, rcs, tt, tc], axis=-1)

    # α: every candidate's point, then the one whose bearing is the cut end (mod 360°).
    alpha0, _ = core_alpha(tris)
    a_lo, a_hi, defined = alpha_cuts(r_t, r_c, theta_t, theta_c, levels)
    P, K = rt_lo.shape
    pts = []
    for rt in (rt_lo, rt_hi):
        for rc in (rc_lo, rc_hi):
            for tt in (tt_lo, tt_hi):
                for tc in (tc_lo, tc_hi):
                    pts.append((rt, rc, tt, tc))
    for kind in ("a", "b"):
        for sign in (1.0, -1.0):
            for rt in (rt_lo, rt_hi):
                for rc in (rc_lo, rc_hi):
                    for bound in (0, 1):
                        big, small = np.maximum(rt, rc), np.minimum(rt, rc)
                        with np.errstate(divide="ignore", invalid="ignore"):
                            dl = np.arccos(np.where(big > 0, small / big, 1.0)) / DEG
                        if kind == "a":  # θ_t free, θ_c at a bound
                            tc = (tc_lo, tc_hi)[bound]
                            tt = tt_lo + mod360(tc + sign * dl - tt_lo)
                            ok = (tt <= tt_hi) & (rt <= rc)
                        else:
                            tt = (tt_lo, tt_hi)[bound]
                            tc = tc_lo + mod360(tt - sign * dl - tc_lo)
                            ok = (tc <= tc_hi) & (rc <= rt)
                        pts.append(tuple(np.where(ok, x, np.nan) for x in (rt, rc, tt, tc)))
    pts = np.stack([np.stack(p, axis=-1) for p in pts])  # (48, P, K, 4)
    vx = pts[..., 0] * np.cos(DEG * pts[..., 2]) - pts[..., 1] * np.cos(DEG * pts[..., 3])
    vy = pts[..., 0] * np.sin(DEG * pts[..., 2]) - pts[..., 1] * np.sin(DEG * pts[..., 3])
    bearing = np.arctan2(vy, vx) / DEG
    core = np.stack([np.broadcast_to(np.maximum(t[:, 0, None], 0.0) if j < 2 else t[:, 0, None], (P, K))
                     for j, t in enumerate(tris)], axis=-1)
    for key, end in (("alpha_lo", a_lo), ("alpha_hi", a_hi)):
        miss = np.abs(wrap180_rint(bearing - end[None]))
        miss = np.where(np.isnan(miss), np.inf, miss)
        i = np.argmin(miss, axis=0)
        best = np.take_along_axis(pts, i[None, ..., None], axis=0)[0]
        use_core = ~defined | (np.take_along_axis(miss, i[None], axis=0)[0] > 1e-6)
        out[key] = np.where(use_core[..., None], core, best)
    return out
