"""Fusion of the per-pair answers (paper §3.4) and a robust vector fusion (beyond the paper).

Paper fusion, eqs. 3.6–3.8: a weighted average of the pairs' distances l_ij, and of their bearings
α_ij — the bearing as a weighted *circular* mean (a plain mean of 359° and 1° is 180°). The weight
of a pair is K_r·K_θ:

    K_r = K_r' / (r_c + r_t)                 if r_c + r_t ≥ K_r', else 1           (3.7)
    K_θ = (|θ_c − θ_t| + K_θ') / K_θ''       if |θ_c − θ_t| < K_θ', else 1         (3.8)

Robust fusion: each pair's vector C − T (from its inputs' centroids) gets a 2×2 covariance from its
fuzzy spreads through the Jacobian of eq. 2.1; the fused vector is the generalised least-squares
estimate, iteratively reweighted with Tukey's biweight on each pair's Mahalanobis residual, so a
mismatched pair (the paper's (9, 8), off by 79 cm) gets weight 0 instead of pulling the answer.

Both return a dict with the answer and its uncertainty (see ``_answer``).
"""

import math

import numpy as np

from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.match import geometric_median


def paper_weights(r_t_mm, r_c_mm, theta_t_deg, theta_c_deg, cfg=DEFAULT):
    """K_r·K_θ per pair (eqs. 3.7, 3.8); ranges in mm, angles in degrees."""
    rsum = np.asarray(r_t_mm, float) + np.asarray(r_c_mm, float)
    k_r = np.where(rsum >= cfg.k_r_mm, cfg.k_r_mm / np.maximum(rsum, 1e-9), 1.0)  # (3.7)
    dth = np.abs(wrap180(np.asarray(theta_c_deg, float) - np.asarray(theta_t_deg, float)))
    k_t = np.where(dth < cfg.k_theta1_deg, (dth + cfg.k_theta1_deg) / cfg.k_theta2_deg, 1.0)  # (3.8)
    return k_r * k_t


def circular_mean_deg(alpha_deg, w):
    """Weighted circular mean (degrees, [0, 360)) and mean resultant length R in [0, 1]."""
    a = np.radians(alpha_deg)
    s = float(np.sum(w * np.sin(a)))
    c = float(np.sum(w * np.cos(a)))
    total = float(np.sum(w))
    if total <= 0:
        return None, 0.0
    R = math.hypot(s, c) / total
    if R < 1e-12:
        return None, 0.0
    return math.degrees(math.atan2(s, c)) % 360.0, R


def _n_eff(w):
    s = float(np.sum(w))
    s2 = float(np.sum(w * w))
    return s * s / s2 if s2 > 0 else 0.0


def fuse_paper(l_mm, alpha_deg, weights, l_sigma_mm=None, alpha_sigma_deg=None, spread_weights=False,
               sigma_floor_mm=1.0, sigma_floor_deg=0.01):
    """Eq. 3.6 with a circular mean for α; pairs whose α is NaN (undefined) are left out of α.

    ``l_sigma_mm`` / ``alpha_sigma_deg`` are each pair's own spread (from its cuts). They enter the
    uncertainty; with ``spread_weights`` they also scale each pair's weight K_r·K_θ by 1/σ² (l and
    α separately): the fuzzy output's own width as its reliability. Returns the answer dict
    (``_answer``), ``None`` fields when not answerable.
    """
    l_mm = np.asarray(l_mm, float)
    alpha_deg = np.asarray(alpha_deg, float)
    w = np.asarray(weights, float)
    w_a = w
    if spread_weights and l_sigma_mm is not None and alpha_sigma_deg is not None:
        w_l = w / np.maximum(np.asarray(l_sigma_mm, float), sigma_floor_mm) ** 2
        s_a = np.asarray(alpha_sigma_deg, float)
        w_a = w / np.maximum(np.where(np.isfinite(s_a), s_a, np.inf), sigma_floor_deg) ** 2
        w = w_l
    ok_l = np.isfinite(l_mm) & (w > 0)
    ok_a = ok_l & np.isfinite(alpha_deg) & (w_a > 0)
    if not ok_a.any():
        return _answer(None, None, None, None, 0.0, 0, 0.0,
                       "no pair has a defined bearing (every distance cut reaches 0:"
                       " the places may coincide)" if ok_l.any() else "no matched pairs")
    wl = w[ok_l]
    l = float(np.sum(wl * l_mm[ok_l]) / np.sum(wl))  # (3.6), l_R
    wa = w_a[ok_a]
    alpha, R = circular_mean_deg(alpha_deg[ok_a], wa)  # (3.6), α_R, circularly
    if alpha is None:
        return _answer(None, None, None, None, 0.0, int(ok_a.sum()), 0.0,
                       "the pairs' bearings cancel out")
    # Uncertainty: spread between pairs plus each pair's own cut spread, over the effective count.
    var_l = float(np.sum(wl * (l_mm[ok_l] - l) ** 2) / np.sum(wl))
    if l_sigma_mm is not None:
        var_l += float(np.sum(wl * np.asarray(l_sigma_mm, float)[ok_l] ** 2) / np.sum(wl))
    dev = wrap180(alpha_deg[ok_a] - alpha)
    var_a = float(np.sum(wa * dev ** 2) / np.sum(wa))
    if alpha_sigma_deg is not None:
        var_a += float(np.sum(wa * np.asarray(alpha_sigma_deg, float)[ok_a] ** 2) / np.sum(wa))
    n_l = _n_eff(wl)
    n_a = _n_eff(wa)
    return _answer(l, alpha, math.sqrt(var_l / n_l), math.sqrt(var_a / n_a), R, int(ok_a.sum()),
                   n_a, None)


def pair_covariances(r_t, r_c, theta_t, theta_c, sigmas, floor_mm=0.0, range_corr=0.0):
    """2×2 covariance of each pair's vector C − T from input σ's (eq. 2.1 linearised).

    ``r_*`` in mm, ``theta_*`` in degrees (centres); ``sigmas`` = (σ_rt, σ_rc, σ_θt, σ_θc) arrays in
    mm and degrees; ``range_corr`` the correlation ρ of the two range errors (the bearings' are
    independent). Returns (n, 2, 2).
    """
    tt = np.radians(theta_t)
    tc = np.radians(theta_c)
    s_rt, s_rc, s_tt, s_tc = (np.asarray(s, float) for s in sigmas)
    # Columns of the Jacobian of d = r_t u(θ_t) − r_c u(θ_c) w.r.t. r_t, r_c, θ_t, θ_c (rad).
    ct, st, cc, sc = np.cos(tt), np.sin(tt), np.cos(tc), np.sin(tc)
    cols = [
        (ct, st, s_rt),
        (-cc, -sc, s_rc),
        (-r_t * st, r_t * ct, np.radians(s_tt)),
        (r_c * sc, -r_c * cc, np.radians(s_tc)),
    ]
    n = len(tt)
    # summed on contiguous arrays in the columns' order, then laid out (n, 2, 2)
    c00, c01, c11 = np.zeros(n), np.zeros(n), np.zeros(n)
    for jx, jy, s in cols:
        v = s * s
        c00 += jx * jx * v
        c01 += jx * jy * v
        c11 += jy * jy * v
    if range_corr:
        # the cross term ρ·σ_rt·σ_rc·(J_rt J_rcᵀ + J_rc J_rtᵀ), J_rt = u(θ_t), J_rc = −u(θ_c)
        v = range_corr * s_rt * s_rc
        c00 -= 2.0 * ct * cc * v
        c01 -= (ct * sc + st * cc) * v
        c11 -= 2.0 * st * sc * v
    c00 += floor_mm ** 2
    c11 += floor_mm ** 2
    cov = np.empty((n, 2, 2))
    cov[:, 0, 0] = c00
    cov[:, 0, 1] = cov[:, 1, 0] = c01
    cov[:, 1, 1] = c11
    return cov


def inverse_2x2(cov):
    """The inverses of a stack of 2×2 matrices, shape (N, 2, 2), in closed form."""
    det = cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] * cov[:, 1, 0]
    inv = np.empty_like(cov)
    inv[:, 0, 0] = cov[:, 1, 1] / det
    inv[:, 1, 1] = cov[:, 0, 0] / det
    inv[:, 0, 1] = -cov[:, 0, 1] / det
    inv[:, 1, 0] = -cov[:, 1, 0] / det
    return inv


def fuse_robust(vectors_mm, covs, cfg=DEFAULT):
    """IRLS-GLS (Tukey biweight) fusion of per-pair vectors C − T with covariances (n, 2, 2).

    Returns (answer dict, final per-pair weights in [0, 1]).
    """
    v = np.asarray(vectors_mm, float)
    ok = np.all(np.isfinite(v), axis=1)
    n = int(ok.sum())
    w_out = np.zeros(len(v))
    if n == 0:
        return _answer(None, None, None, None, 0.0, 0, 0.0, "no pair has a defined vector"), w_out
    v = v[ok]
    info = inverse_2x2(covs[ok])
    # Start from the geometric median (50% breakdown), then reweight.
    x = geometric_median(v)
    rw = np.ones(n)
    for _ in range(cfg.robust_iters):
        res = v - x
        m2 = np.einsum("ni,nij,nj->n", res, info, res)
        u = np.sqrt(m2) / cfg.robust_c
        rw = np.where(u < 1.0, (1.0 - u * u) ** 2, 0.0)
        if rw.sum() <= 0:
            rw = np.ones(n)
        A = np.einsum("n,nij->ij", rw, info)
        b = np.einsum("n,nij,nj->i", rw, info, v)
        x_new = np.linalg.solve(A, b)
        if np.hypot(*(x_new - x)) < 1e-3:
            x = x_new
            break
        x = x_new
    A = np.einsum("n,nij->ij", rw, info)
    cov_x = np.linalg.inv(A)
    # Scale by the residuals' reduced χ² when the pairs scatter more than their spreads say.
    res = v - x
    m2 = np.einsum("ni,nij,nj->n", res, info, res)
    dof = max(float(rw.sum()) - 2.0, 1.0)
    chi2 = float(np.sum(rw * m2)) / dof
    cov_x = cov_x * max(chi2, 1.0) * cfg.robust_sigma_scale ** 2
    l, alpha, s_l, s_a = polar(x, cov_x)
    w_out[np.nonzero(ok)[0]] = rw
    return _answer(l, alpha, s_l, s_a, float(rw.sum()) / n, int((rw > 0).sum()),
                   _n_eff(rw), None), w_out


def polar(x, cov):
    """A homing vector ``x`` (C − T, mm) and its 2×2 covariance as (l mm, α degrees in [0, 360),
    σ_l mm, σ_α degrees): σ_l along the vector, σ_α across it (small-angle), at most 180°."""
    x = np.asarray(x, float)
    l = float(np.hypot(x[0], x[1]))
    alpha = math.degrees(math.atan2(x[1], x[0])) % 360.0
    u_r = x / max(l, 1e-9)
    u_t = np.array([-u_r[1], u_r[0]])
    s_l = math.sqrt(max(float(u_r @ cov @ u_r), 0.0))
    s_a = math.degrees(math.sqrt(max(float(u_t @ cov @ u_t), 0.0)) / max(l, 1e-9))
    return l, alpha, s_l, min(s_a, 180.0)


def _answer(l_mm, alpha_deg, l_sigma_mm, alpha_sigma_deg, agreement, n_used, n_eff, reason):
    """The fused answer: ``None`` values and a ``reason`` when it cannot be given."""
    return {
        "l_mm": l_mm,
        "alpha_deg": alpha_deg,
        "l_sigma_mm": l_sigma_mm,
        "alpha_sigma_deg": alpha_sigma_deg,
        # paper fusion: mean resultant length of the bearings; robust: mean biweight of the pairs
        "agreement": agreement,
        "pairs_used": n_used,
        "pairs_effective": n_eff,
        "answerable": reason is None,
        "reason": reason,
    }
