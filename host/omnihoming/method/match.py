"""Matching current to target features (paper §2.4), plus a consensus check against mismatches.

The paper's five steps, for each current feature F_ci:

1. candidates F_tj with |θ_ci − θ_tj| ≤ 30° (circular) and r_tj < 10 m;
2. keep those with |g_ci − g_tj| < δ (and the same edge sign);
3. keep those with |Δr| / r_scale + |ΔI_l| + |ΔI_r| < ε;
4. of those, the one with the smallest |Δθ|;
5. match if r_ci < 10 m (and has an echo).

One target feature per current feature; when two current features pick the same target, the one
with the smaller |Δθ| keeps it (a landmark is one point).

Beyond the paper (on unless ``match_consensus_tol_mm`` is 0): every candidate of steps 1–3 votes
for its vector C − T (eq. 3.1); the vector most candidates agree on predicts where each target
landmark appears from the current place, steps 1–4 run again against those predictions (which
recovers the pairs "nearest θ" gets wrong at long baselines), and pairs whose vector lies farther
than ``match_consensus_tol_mm`` from the geometric median of the guided pairs are dropped (a
mismatch like the paper's (9, 8), off by 79 cm).
"""

import operator

import numpy as np

from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import pair_vectors_mm, wrap180

FIELDS = ("theta_deg", "r_mm", "g", "i_l", "i_r", "wc_deg", "wm_deg", "wsl_deg", "wsr_deg")


def feature_arrays(features):
    """A dict of float arrays (one per Feature attribute) for a list of Features."""
    if len(features) == 0:
        return {name: np.zeros(0) for name in FIELDS}
    row = operator.attrgetter(*FIELDS)  # one call per feature (a getattr per field is most of the cost)
    table = np.array([row(f) for f in features], dtype=float)
    return {name: table[:, k] for k, name in enumerate(FIELDS)}


def appearance(cur, tgt, cfg):
    """What steps 1–3 and 5 ask of each pair whatever the bearings and the predicted ranges:
    (both ranges within reach and the gradients alike (steps 1, 2 and 5), |ΔI_l|, |ΔI_r|), each
    (n_c, n_t) — ``admissible``'s own parts, taken once for several of its calls on the same
    features (``alike``; the current's bearings may be turned between them)."""
    ok = ((tgt["r_mm"] > 0) & (tgt["r_mm"] < cfg.match_r_max_mm))[None, :]  # step 1: r_t < 10 m
    ok = ok & ((cur["r_mm"] > 0) & (cur["r_mm"] < cfg.match_r_max_mm))[:, None]  # step 5: r_c < 10 m
    g_c = cur["g"][:, None]
    g_t = tgt["g"][None, :]
    ok &= (np.abs(g_c - g_t) < cfg.match_delta_g) & (g_c * g_t > 0)  # step 2
    return (ok, np.abs(cur["i_l"][:, None] - tgt["i_l"][None, :]),
            np.abs(cur["i_r"][:, None] - tgt["i_r"][None, :]))


def admissible(cur, tgt, cfg, theta_pred=None, r_pred=None, bearings=True, alike=None):
    """Boolean (n_c, n_t) matrix of steps 1–3 and 5, and the |Δθ| used by step 4.

    ``bearings`` false leaves out step 1's bearing window (pairs alike in appearance at any
    heading) and returns None for |Δθ|, which is then not computed. ``alike``: ``appearance`` of
    these features, when taken already (the same matrix as without it)."""
    theta_t = tgt["theta_deg"] if theta_pred is None else theta_pred
    r_t_cmp = tgt["r_mm"] if r_pred is None else r_pred
    ok, d_il, d_ir = appearance(cur, tgt, cfg) if alike is None else alike
    dtheta = None
    if bearings:
        dtheta = np.abs(wrap180(cur["theta_deg"][:, None] - theta_t[None, :]))
        ok = ok & (dtheta <= cfg.match_dtheta_max_deg)  # step 1
    cost = np.abs(cur["r_mm"][:, None] - r_t_cmp[None, :]) / cfg.match_r_scale_mm + d_il + d_ir
    return ok & (cost < cfg.match_epsilon), dtheta  # step 3


def _pick(ok, dtheta):
    """Steps 4 and uniqueness: (current index, target index) arrays."""
    n_c, n_t = ok.shape
    if n_c == 0 or n_t == 0:
        return np.zeros(0, int), np.zeros(0, int)
    # (the arrays' own methods where numpy's functions are Python wrappers of them)
    score = np.where(ok, dtheta, np.inf)
    j = score.argmin(axis=1)  # step 4: nearest θ
    best = score[np.arange(n_c), j]
    i = np.isfinite(best).nonzero()[0]
    j = j[i]
    best = best[i]
    # One current feature per target feature: the nearer in θ keeps the target.
    order = np.lexsort((best, j))
    j_sorted = j[order]
    first = np.ones(len(order), bool)
    np.not_equal(j_sorted[1:], j_sorted[:-1], first[1:])
    keep = order[first]
    keep.sort()
    return i[keep], j[keep]


_add_reduce = np.add.reduce


def geometric_median(points, iters=12, tol_mm=0.5):
    """Weiszfeld's geometric median of (n, 2) points: a 50%-breakdown consensus vector.

    Computed on complex numbers (fewer array operations: the pipeline's budget is ~2 ms).
    """
    z = points[:, 0] + 1j * points[:, 1]
    # the coordinate-wise median (as np.median: the middle value, or the mean of the two middle
    # ones), from one sort (np.median's overhead is most of the cost on a few dozen points)
    n = len(points)
    srt = np.sort(points, axis=0)
    if n == 0 or np.isnan(srt[-1]).any():
        mx, my = np.median(points, axis=0)
    else:
        h = n // 2
        mx, my = srt[h] if n % 2 else (srt[h - 1] + srt[h]) / 2.0
    m = complex(mx, my)
    # each step's arrays written into ones made once, w's sum as ``w.sum()`` takes it (the same
    # pairwise sum, without the method's Python wrapper)
    dz, w = np.empty(n, complex), np.empty(n)
    for _ in range(iters):
        np.abs(np.subtract(z, m, dz), w)
        np.divide(1.0, np.maximum(w, 1e-6, w), w)
        nxt = complex(np.dot(z, w) / _add_reduce(w))
        if abs(nxt - m) < tol_mm:
            m = nxt
            break
        m = nxt
    return np.array([m.real, m.imag])


def box_offsets(side):
    """Flat-index offsets of a cell's 3×3 neighbourhood on a ``side``-wide grid, shape (9, 1)."""
    d = np.array([-1, 0, 1])
    return (d[:, None] * side + d[None, :]).reshape(9, 1)


def vote_vector_mm(cur, tgt, ok, cfg=DEFAULT):
    """The vector C − T supported by the most candidate pairs (steps 1–3), or None.

    Each candidate votes for its eq. 3.1 vector on a grid of ``match_vote_cell_mm`` cells over
    ±``match_vote_reach_mm`` (and for the 8 neighbouring cells, so a cluster split by a cell border
    still peaks). The candidates within one cell of the peak give the vector (their geometric
    median).
    """
    ci, tj = np.nonzero(ok)
    if len(ci) == 0:
        return None
    vec = pair_vectors_mm(tgt["r_mm"][tj], cur["r_mm"][ci], tgt["theta_deg"][tj], cur["theta_deg"][ci])
    cell = cfg.match_vote_cell_mm
    half = int(np.ceil(cfg.match_vote_reach_mm / cell)) + 1
    side = 2 * half + 1
    ij = np.floor(vec / cell).astype(np.int64) + half
    inside = np.all((ij >= 1) & (ij < side - 1), axis=1)
    if not inside.any():
        return None
    flat = ij[inside, 0] * side + ij[inside, 1]
    # 3×3 box sum of the votes: each candidate counts for its cell and its 8 neighbours (all on
    # the grid: ``inside`` keeps the border ring free), counted in one bincount.
    box = np.bincount((flat[None, :] + box_offsets(side)).ravel(), minlength=side * side)
    bx, by = divmod(int(np.argmax(box)), side)
    near = (np.abs(ij[:, 0] - bx) <= 1) & (np.abs(ij[:, 1] - by) <= 1)
    return geometric_median(vec[near])


def match(current, target, cfg=DEFAULT, guide_mm=None, dropped=False, alike=None):
    """Matched pairs as (current indices, target indices), int arrays of equal length.

    ``current`` and ``target`` are ``feature_arrays`` dicts (or lists of Features). With
    ``match_consensus_tol_mm`` 0 this is the paper's five steps alone; otherwise the steps run
    guided by the vector most candidates agree on (``vote_vector_mm``), or by ``guide_mm`` (a
    vector C − T known from elsewhere: the rotation's joint fit), and pairs far from the consensus
    of the guided pairs are dropped. With ``dropped`` the answer is ((current, target), (current,
    target, off_mm)): the pairs, and the guided pairs dropped with how far each one's vector lies
    from the consensus. ``alike``: ``appearance`` of these features, when taken already.
    """
    none = np.zeros(0, int), np.zeros(0, int)
    if not dropped:
        return _match(current, target, cfg, guide_mm, alike)[0]
    got, drop = _match(current, target, cfg, guide_mm, alike)
    return got, (drop if drop is not None else none + (np.zeros(0),))


def _match(current, target, cfg, guide_mm, alike=None):
    """``match``'s pairs and its dropped pairs (current, target, off_mm) or None."""
    if not isinstance(current, dict):
        current = feature_arrays(current)
    if not isinstance(target, dict):
        target = feature_arrays(target)
    if cfg.match_consensus_tol_mm <= 0:
        return _pick(*admissible(current, target, cfg, alike=alike)), None
    if guide_mm is None:
        d = vote_vector_mm(current, target, admissible(current, target, cfg, alike=alike)[0], cfg)
    else:
        d = np.asarray(guide_mm, float)
    if d is None:
        return (np.zeros(0, int), np.zeros(0, int)), None
    # Guided re-match: where each target landmark P = r_t·u(θ_t) appears from C = T + d.
    tt = np.radians(target["theta_deg"])
    px = target["r_mm"] * np.cos(tt) - d[0]
    py = target["r_mm"] * np.sin(tt) - d[1]
    theta_pred = np.degrees(np.arctan2(py, px)) % 360.0
    r_pred = np.hypot(px, py)
    ok2, dpred = admissible(current, target, cfg, theta_pred=theta_pred, r_pred=r_pred, alike=alike)
    ok2 &= dpred <= cfg.match_guided_dtheta_deg
    ic2, it2 = _pick(ok2, dpred)
    if len(ic2) == 0:
        return (ic2, it2), None
    vec2 = pair_vectors_mm(target["r_mm"][it2], current["r_mm"][ic2],
                           target["theta_deg"][it2], current["theta_deg"][ic2])
    d2 = geometric_median(vec2) if len(ic2) >= cfg.match_consensus_min_pairs else d
    off = np.hypot(*(vec2 - d2).T)
    keep = off <= cfg.match_consensus_tol_mm
    return (ic2[keep], it2[keep]), (ic2[~keep], it2[~keep], off[~keep])
