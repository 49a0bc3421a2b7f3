"""The rotation φ of the current scan's frame against the target's, from the two scans alone.

A landmark at world bearing β is seen at θ_t = β − h_t from the target and at θ_c = β − h_c from
here (h: the world bearing of each scan's index mark), so θ_c + φ is its bearing in the target's
frame, φ = h_c − h_t (counter-clockwise, degrees, [0, 360)). No heading sensor, no odometry, no guess
(docs/ROTATION.md says why this method and what it costs):

1. **Basins.** Candidate values of φ from a vote over (φ, C − T): every pair of alike features
   (same edge sign, similar gradient, intensities and range: matching's steps 2–3) votes, for each
   φ on a 2° grid, for the vector r_t·u(θ_t) − r_c·u(θ_c + φ); the pairs of true landmarks agree
   on one cell only near the true φ and translation, so the vote is not biased by parallax (a
   compass that correlates the profiles is). Features alone suffice (a file may hold only those).
2. **Joint fit in each basin.** The current features are turned by the candidate, matched as for an
   aligned pair (``match.match``) but guided by the vote's C − T for that basin, and (φ, C − T)
   are fitted together over the matched pairs: each pair says
   r_t·u(θ_t) − r_c·u(θ_c + φ) = C − T, with the pair's covariance from its fuzzy
   spreads (as in robust fusion), iteratively reweighted with Tukey's biweight (cut-off annealed
   from wide to ``robust_c``). Bearings are precise to ~0.05°, ranges to centimetres: the
   covariance weighs them so. Then matching (guided by the fitted C − T) and fit run once more at
   the fitted φ; the better of the two rounds stays.
   Where the scans carry range profiles, a pose check (each sonar profile moved into the other's
   pose, parallax included) also picks ``rot_pose_basins`` of the vote's weaker peaks to fit.
3. **Choice.** The basin whose fit keeps the most consistent pairs (sum of biweights) wins, unless
   a distinct fit with at least ``rot_pose_support`` of its pairs passes the pose check clearly
   better (``rot_pose_ratio``, ``rot_pose_margin``). When
   distinct basins (farther apart than ``rot_distinct_deg``) keep nearly as many
   (``rot_ambiguity_ratio``), the profiles decide if they can: the tied φ at which the intensity
   and range profiles correlate clearly best (by ``rot_profile_margin``). Otherwise the scans
   cannot fix φ (a symmetric corridor seen from its middle): the answer says so and carries no φ.
   Fewer than ``rot_min_pairs`` consistent pairs cannot fix it either.

φ̃ is a symmetric fuzzy number: centre φ̂, σ from the fit's covariance (scaled by the residuals' χ²
and ``rot_sigma_scale``); ``solve`` adds it to every θ_c's spread.

A turn known from elsewhere (``estimate(…, prior=(φ₀, σ₀))``, ``homing solve --rotation``) is one
more basin and one more equation in each fit within its reach; σ₀ = 0 holds φ at φ₀.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from omnihoming.method import fusion, fuzzify
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.match import admissible, box_offsets, geometric_median, match


@dataclass
class Rotation:
    """φ of the current frame against the target's, or why the scans cannot fix it."""

    phi_deg: float | None
    sigma_deg: float | None
    fixed: bool
    reason: str | None = None
    support: float = 0.0  # consistent pairs of the chosen basin (sum of biweights)
    alternative_deg: float | None = None  # the best distinct basin
    alternative_support: float = 0.0
    candidates: int = 0
    pairs: tuple | None = None  # (current, target) indices matched at φ̂

    def to_json(self):
        def r(v, nd=4):
            return None if v is None else round(float(v), nd)

        return {"rotation_deg": r(self.phi_deg), "rotation_sigma_deg": r(self.sigma_deg),
                "rotation_fixed": self.fixed, "rotation_reason": self.reason,
                "rotation": {"support_pairs": r(self.support, 2),
                             "alternative_deg": r(self.alternative_deg),
                             "alternative_support_pairs": r(self.alternative_support, 2),
                             "basins_tried": self.candidates}}


def given(phi_deg, sigma_deg=0.0):
    """A rotation known from elsewhere (a compass, or 0 for scans known to be aligned)."""
    return Rotation(phi_deg=float(phi_deg) % 360.0, sigma_deg=float(sigma_deg), fixed=True)


def turn_features(arrays, phi_deg):
    """A copy of ``match.feature_arrays`` with every bearing turned by φ (into the target's frame)."""
    out = dict(arrays)
    out["theta_deg"] = (np.asarray(arrays["theta_deg"], float) + phi_deg) % 360.0
    return out


# --- 1. basins ---------------------------------------------------------------------------------


def circular_xcorr(a, b):
    """c[s] = Σ_i a[i]·b[i + s] (circular), by FFT; a and b of equal length."""
    n = len(a)
    return np.fft.irfft(np.conj(np.fft.rfft(a)) * np.fft.rfft(b), n=n)


def _normalised(x):
    x = np.asarray(x, float)
    x = x - x.mean()
    s = x.std()
    return x / s if s > 0 else None


def _peaks(score, step_deg, n_peaks, sep_deg):
    """The ``n_peaks`` highest local maxima of a circular score, at least ``sep_deg`` apart:
    [(φ_deg, score / max score)]."""
    score = np.asarray(score, float)
    top = float(score.max())
    if not math.isfinite(top) or top <= 0:
        return []
    n = len(score)
    is_max = (score >= np.roll(score, 1)) & (score >= np.roll(score, -1))
    idx = np.nonzero(is_max)[0]
    idx = idx[np.argsort(score[idx])[::-1]]
    out, chosen = [], []
    for k in idx.tolist():
        phi = (k * step_deg) % 360.0
        # wrap180 on Python floats, inlined: this loop runs over every local maximum
        if all(abs((phi - p + 180.0) % 360.0 - 180.0) >= sep_deg for p in chosen):
            out.append((phi, float(score[k]) / top))
            chosen.append(phi)
            if len(out) >= n_peaks:
                break
    return out if n else []


def compass(target_scan, current_scan):
    """The visual-compass rotation: the peak of the intensity profiles' circular cross-correlation
    (degrees, [0, 360)), or None when either scan has no intensity profile."""
    got = _profile_peaks(target_scan, current_scan, "intensity", 1, 1.0)
    return got[0][0] if got else None


def _profile(scan, kind):
    if scan is None or isinstance(scan, dict) or not hasattr(scan, "intensity"):
        return None, None
    if kind == "intensity":
        return scan.intensity, scan.intensity_step_deg
    if scan.ranges_mm is None:
        return None, None
    r = np.asarray(scan.ranges_mm, float)
    # no echo reads as the sonar's maximum; log range weighs near and far structure alike
    r = np.where(r > 0, r, float(scan.max_mm))
    return np.log(np.maximum(r, 1.0)), scan.range_step_deg


def _profile_peaks(target_scan, current_scan, kind, n_peaks, sep_deg):
    pt, st = _profile(target_scan, kind)
    pc, sc = _profile(current_scan, kind)
    if pt is None or pc is None or len(pt) != len(pc) or abs(st - sc) > 1e-9:
        return []
    a = _normalised(pc)
    b = _normalised(pt)
    if a is None or b is None:
        return []
    return _peaks(circular_xcorr(a, b), st, n_peaks, sep_deg)


def _profile_evidence(target_scan, current_scan):
    """φ ↦ the sum of the intensity and range profiles' correlation coefficients at φ (each in
    [−1, 1]), or None when the scans carry no profiles."""
    parts = []
    for kind in ("intensity", "range"):
        pt, st = _profile(target_scan, kind)
        pc, sc = _profile(current_scan, kind)
        if pt is None or pc is None or len(pt) != len(pc) or abs(st - sc) > 1e-9:
            continue
        a, b = _normalised(pc), _normalised(pt)
        if a is None or b is None:
            continue
        parts.append((circular_xcorr(a, b) / len(a), st))
    if not parts:
        return None

    def at(phi):
        return sum(float(c[int(round(phi / st)) % len(c)]) for c, st in parts)

    return at


def _hough_peaks(tgt, cur, cfg):
    """Basins from a vote over (φ, C − T): every pair of alike features (matching's steps 2–3
    without the bearing window) votes, at each φ of a ``rot_hough_step_deg`` grid, for the vector
    r_t·u(θ_t) − r_c·u(θ_c + φ) on matching's vote grid; a φ's score is its best 3×3-cell vote
    (pairs of one landmark agree only near the true φ and C − T: parallax-free)."""
    if len(tgt["theta_deg"]) == 0 or len(cur["theta_deg"]) == 0:
        return []
    ok, _ = admissible(cur, tgt, cfg, bearings=False)
    ci, tj = np.nonzero(ok)
    if len(ci) == 0:
        return []
    tt = np.radians(tgt["theta_deg"][tj])
    px = tgt["r_mm"][tj] * np.cos(tt)
    py = tgt["r_mm"][tj] * np.sin(tt)
    rc = cur["r_mm"][ci]
    k_phi = int(round(360.0 / cfg.rot_hough_step_deg))
    phis = np.arange(k_phi) * (360.0 / k_phi)
    a = np.radians(cur["theta_deg"][ci])[None, :] + np.radians(phis)[:, None]
    cell = cfg.match_vote_cell_mm
    half = int(np.ceil(cfg.match_vote_reach_mm / cell)) + 1
    side = 2 * half + 1
    vx = px[None, :] - rc[None, :] * np.cos(a)
    vy = py[None, :] - rc[None, :] * np.sin(a)
    ix = np.floor(vx / cell).astype(np.int64) + half
    iy = np.floor(vy / cell).astype(np.int64) + half
    inside = (ix >= 1) & (ix < side - 1) & (iy >= 1) & (iy < side - 1)
    kk = np.broadcast_to(np.arange(k_phi)[:, None], ix.shape)
    flat = (kk[inside] * side + ix[inside]) * side + iy[inside]
    # 3×3 box sums of the votes, each vote counted for its cell and its 8 neighbours (as in
    # matching's vote: few votes on a large grid); cell (k, b + 1, c + 1) holds box (k, b, c), the
    # border ring (no box) is set below any count so that the first maximum is the box grid's
    box = np.bincount((flat[None, :] + box_offsets(side)).ravel(),
                      minlength=k_phi * side * side).reshape(k_phi, side, side)
    box[:, 0, :] = box[:, -1, :] = box[:, :, 0] = box[:, :, -1] = -1
    flat_box = box.reshape(k_phi, -1)
    best_full = flat_box.argmax(axis=1)
    score = flat_box[np.arange(k_phi), best_full].astype(float)
    best = (best_full // side - 1) * (side - 2) + best_full % side - 1  # index on the box grid
    # a landmark's pairs straddle two φ steps: the neighbours' votes count half
    score = score + 0.5 * (np.roll(score, 1) + np.roll(score, -1))
    out = []
    for phi, s in _peaks(score, 360.0 / k_phi, cfg.rot_max_basins, cfg.rot_peak_sep_deg):
        # the peak's translation: the geometric median of the votes in its 3×3 cells (box index
        # b sums the cells b, b + 1, b + 2)
        k = int(round(phi * k_phi / 360.0)) % k_phi
        bx, by = divmod(int(best[k]), side - 2)
        near = (np.abs(ix[k] - bx - 1) <= 1) & (np.abs(iy[k] - by - 1) <= 1) & inside[k]
        vec = np.stack([vx[k], vy[k]], axis=1)[near]
        out.append((phi, s, geometric_median(vec) if len(vec) else None))
    return out


def basins(tgt, cur, cfg=DEFAULT):
    """Candidate (φ in degrees, C − T in mm) from the (φ, C − T) vote, strongest first; a basin far
    weaker than the best (below ``rot_basin_min_score`` of its vote) cannot end up nearly as good,
    so it is not fitted."""
    return [(p, d) for p, s, d in _hough_peaks(tgt, cur, cfg) if s >= cfg.rot_basin_min_score]


# --- 2. the joint fit ----------------------------------------------------------------------------


def _inputs(tgt, cur_turned, ic, it, cfg):
    """Per pair: centroids (r_t, r_c, θ_t, θ_c) and σ's of the fuzzy inputs (robust fusion's)."""
    numbers = fuzzify.fuzzify_pairs(cur_turned, tgt, ic, it, cfg, bias_gain=cfg.robust_bias_gain)
    cen = [fuzzify.centroid(x) for x in numbers]
    sig = [fuzzify.sigma(x) for x in numbers]
    return cen, sig


def _biweighted(P, rt, rc, tt, a, d, sig, c, cfg):
    """Each pair's residual against (φ, d) — its vector P − r_c·u(a) minus d, a = θ_c + φ in
    radians — with its information matrix, squared Mahalanobis length and Tukey biweight at
    cut-off c: (cos a, sin a, info, res, m2, weights)."""
    ca, sa = np.cos(a), np.sin(a)
    v = P - rc[:, None] * np.stack([ca, sa], axis=1)
    cov = fusion.pair_covariances(rt, rc, tt, np.degrees(a), sig, floor_mm=cfg.robust_sigma_floor_mm,
                                  range_corr=cfg.robust_range_corr)
    info = fusion.inverse_2x2(cov)
    res = v - d
    m2 = np.einsum("ni,nij,nj->n", res, info, res)
    u = np.sqrt(np.maximum(m2, 0.0)) / c
    return ca, sa, info, res, m2, np.where(u < 1.0, (1.0 - u * u) ** 2, 0.0)


def joint_fit(tgt, cur_turned, ic, it, cfg=DEFAULT, prior=None):
    """Fit (δφ, C − T) over matched pairs of a turned current scan; → dict or None.

    ``prior`` = (δφ₀, σ₀) in degrees, against the turned frame: the rotation known from elsewhere
    joins the fit as one more equation δφ = δφ₀ ± σ₀ (σ₀ = 0 holds δφ at δφ₀).

    Returns {"dphi_deg", "d_mm" (2,), "cov" (3×3: φ in degrees², d in mm²), "weights", "support",
    "chi2"}.
    """
    n = len(ic)
    if n < 2:
        return None
    (rt, rc, tt, tc), sig = _inputs(tgt, cur_turned, ic, it, cfg)
    ttr = np.radians(tt)
    P = np.stack([rt * np.cos(ttr), rt * np.sin(ttr)], axis=1)
    fixed = prior is not None and prior[1] <= 0.0
    delta = math.radians(prior[0]) if fixed else 0.0
    prior_info = 0.0 if prior is None or fixed else 1.0 / math.radians(prior[1]) ** 2
    tcr = np.radians(tc)
    d = geometric_median(P - rc[:, None] * np.stack([np.cos(tcr), np.sin(tcr)], axis=1))
    c_final = cfg.robust_c * cfg.rot_cov_scale
    schedule = [c_final * f for f in cfg.rot_anneal] + [c_final] * cfg.robust_iters
    A = np.empty((n, 2, 3))
    A[:, :, 1:] = -np.eye(2)
    N = None
    for c in schedule:
        ca, sa, info, res, m2, rw = _biweighted(P, rt, rc, tt, tcr + delta, d, sig, c, cfg)
        if rw.sum() <= 0:
            return None
        # residual e = res + J·Δδ − Δd, J = ∂v/∂δ = r_c·(sin a, −cos a)
        A[:, 0, 0] = rc * sa
        A[:, 1, 0] = rc * -ca
        AtL = np.einsum("nki,nkj->nij", A, info)  # Aᵀ Λ, (n, 3, 2)
        N = np.einsum("n,nij,njk->ik", rw, AtL, A)
        g = -np.einsum("n,nij,nj->i", rw, AtL, res)
        if prior_info:
            N[0, 0] += prior_info
            g[0] += prior_info * (math.radians(prior[0]) - delta)
        if fixed:  # φ held: the translation alone
            N[0, :] = N[:, 0] = 0.0
            N[0, 0], g[0] = 1.0, 0.0
        try:
            x = np.linalg.solve(N, g)
        except np.linalg.LinAlgError:
            return None
        delta += float(x[0])
        d = d + x[1:]
        if abs(x[0]) < 1e-7 and np.hypot(*x[1:]) < 1e-3 and c == c_final:
            break
    # final weights and residuals at the solution
    _ca, _sa, _info, _res, m2, rw = _biweighted(P, rt, rc, tt, tcr + delta, d, sig, c_final, cfg)
    support = float(rw.sum())
    dof = max(support - 3.0, 1.0)
    chi2 = float(np.sum(rw * m2)) / dof
    try:
        cov_x = np.linalg.inv(N)
    except np.linalg.LinAlgError:
        return None
    cov_x = cov_x * max(chi2, 1.0)
    if fixed:
        cov_x[0, :] = cov_x[:, 0] = 0.0
    jac = np.diag([math.degrees(1.0), 1.0, 1.0])
    return {"dphi_deg": math.degrees(delta), "d_mm": d, "cov": jac @ cov_x @ jac, "weights": rw,
            "support": support, "chi2": chi2}


def _fit_at(tgt, cur, phi, cfg, guide_mm=None, prior=None):
    """Match the current features turned by φ (guided by C − T = ``guide_mm`` when given), fit
    (with the absolute ``prior`` (φ₀, σ₀) when given): (fitted φ, fit, pairs) or None."""
    turned = turn_features(cur, phi)
    ic, it = match(turned, tgt, cfg, guide_mm=guide_mm)
    rel = None if prior is None else (wrap180(prior[0] - phi), prior[1])
    fit = joint_fit(tgt, turned, ic, it, cfg, prior=rel)
    if fit is None:
        return None
    return (phi + fit["dphi_deg"]) % 360.0, fit, (ic, it)


def _merge(fits, got, cfg):
    """Add a fit to the list unless one within rot_merge_deg is there (keep the better)."""
    for k, f in enumerate(fits):
        if abs(wrap180(got[0] - f[0])) < cfg.rot_merge_deg:
            if got[1]["support"] > f[1]["support"]:
                fits[k] = got
            return False
    fits.append(got)
    return True


# --- 3. the choice -------------------------------------------------------------------------------


def _sonar_points(scan):
    """The scan's sonar echoes: (ranges, the echoes' points in its own frame (mm), has-echo mask,
    echo count), or None."""
    if scan is None or getattr(scan, "ranges_mm", None) is None:
        return None
    r = np.asarray(scan.ranges_mm, float)
    th = np.radians(np.arange(len(r)) * scan.range_step_deg)
    ok = (r > 0) & (r < scan.max_mm)
    return r, np.stack([r * np.cos(th), r * np.sin(th)], axis=1)[ok], ok, int(ok.sum())


def _moved_agreement(src, dst, phi_deg, d_mm, into_current, tol):
    """Share of ``dst``'s echoes that ``src``'s echoes, moved by the pose (φ, C − T = d) and seen
    from ``dst``'s place (the nearest per bin: occlusion), predict within ``tol`` in log range."""
    r_d, _p, ok_d, n_ok = dst
    if not n_ok:
        return 0.0
    c, s_ = math.cos(math.radians(phi_deg)), math.sin(math.radians(phi_deg))
    p = src[1]
    if into_current:  # target points into the current frame: subtract d, turn by −φ
        q = p - d_mm
        q = np.stack([c * q[:, 0] + s_ * q[:, 1], c * q[:, 1] - s_ * q[:, 0]], axis=1)
    else:  # current points into the target frame: turn by φ, add d
        q = np.stack([c * p[:, 0] - s_ * p[:, 1], s_ * p[:, 0] + c * p[:, 1]], axis=1) + d_mm
    n = len(r_d)
    k = np.round(np.arctan2(q[:, 1], q[:, 0]) * (n / (2.0 * math.pi))).astype(int) % n
    pred = np.full(n, np.inf)
    np.minimum.at(pred, k, np.hypot(q[:, 0], q[:, 1]))
    m = ok_d & np.isfinite(pred)
    return float(np.sum(np.abs(np.log(pred[m] / r_d[m])) < tol)) / float(n_ok)


def _pose_evidence(target_scan, current_scan, cfg):
    """(φ, C − T) ↦ how well the two range profiles agree once each is moved into the other's pose
    (parallax included, unlike the profiles' correlation), in [0, 1]; None without profiles."""
    t, c = _sonar_points(target_scan), _sonar_points(current_scan)
    if t is None or c is None:
        return None

    def at(phi, d):
        if d is None:
            return 0.0
        return 0.5 * (_moved_agreement(t, c, phi, d, True, cfg.rot_pose_tol)
                      + _moved_agreement(c, t, phi, d, False, cfg.rot_pose_tol))

    return at


def estimate(target, current, cfg=DEFAULT, target_scan=None, current_scan=None, prior=None):
    """φ from two scans' feature arrays (``match.feature_arrays`` dicts); the ``Scan`` objects, when
    given, add their profiles' evidence. → ``Rotation``.

    ``prior`` = (φ₀, σ₀) degrees: the turn known from elsewhere (odometry, a gyro; (0, 0) for a
    robot that keeps its heading). φ₀ is one more basin; the fits that end within 3σ₀ (plus a vote
    step) of it are fitted again with the prior joining the fit, the others dropped. σ₀ = 0 holds φ
    at φ₀, so only the translation and the pairs are fitted — the scans are then solved as a pair
    known to be turned by φ₀, with the pairs the guided matching finds."""
    if prior is not None:
        prior = (float(prior[0]) % 360.0, max(float(prior[1]), 0.0))
    # one vote, its strongest peaks the basins (``basins``), and for weak scenes — where the true
    # basin can rank below the strongest few by votes — the other peaks whose pose the range
    # profiles confirm best
    pose_ev = _pose_evidence(target_scan, current_scan, cfg)
    n_more = cfg.rot_max_basins * (6 if pose_ev is not None and cfg.rot_pose_basins > 0 else 1)
    peaks = _hough_peaks(target, current, dataclasses.replace(cfg, rot_max_basins=n_more))
    cands = [(p, d) for p, s_, d in peaks[:cfg.rot_max_basins] if s_ >= cfg.rot_basin_min_score]
    if prior is not None:
        # φ₀ itself is a basin too, matched both by matching's own vote and guided by the nearest
        # vote peak's translation (a weak peak's translation can be a wrong cell)
        near = min(peaks, key=lambda p: abs(wrap180(p[0] - prior[0])), default=None)
        cands = [(prior[0], None)] + ([(prior[0], near[2])] if near is not None else []) + cands
    if pose_ev is not None and cands and cfg.rot_pose_basins > 0:
        rest = [(pose_ev(p, d), p, d) for p, s_, d in peaks[cfg.rot_max_basins:]
                if all(abs(wrap180(p - q)) >= cfg.rot_peak_sep_deg for q, _d in cands)]
        rest.sort(key=lambda x: -x[0])
        extra = [(p, d) for _s, p, d in rest[:cfg.rot_pose_basins]]
    else:
        extra = []
    if not cands:
        return Rotation(None, None, False, "no feature of the current scan matches any of the target's (edge sign, gradient,"
                        " intensities)",
                        candidates=0)
    starts = [((phi0 + off) % 360.0, d0) for phi0, d0 in cands
              for off in cfg.rot_basin_offsets_deg] + extra  # the extra ones from their centre only
    cands = cands + extra
    # The first match in each basin is guided by the vote's own C − T for it: in a scene with few
    # common landmarks matching's vote alone can settle on another cell (a wrong pair set, and the
    # fit then drifts to a wrong φ although the basin was the right one)
    fits = []
    for phi0, d0 in starts:
        got = _fit_at(target, current, phi0, cfg, guide_mm=d0)
        if got is not None:
            _merge(fits, got, cfg)
    if prior is not None:
        # the turn known from elsewhere: the fits within its reach (3σ₀ plus a vote step) are
        # fitted again with it (the pairs the scans alone found, the prior joining the fit)
        reach = 3.0 * prior[1] + cfg.rot_hough_step_deg
        fits, allowed = [], [f for f in fits if abs(wrap180(f[0] - prior[0])) <= reach]
        for phi, fit, _pairs in allowed:
            got = _fit_at(target, current, phi, cfg, guide_mm=fit["d_mm"], prior=prior)
            if got is not None:
                _merge(fits, got, cfg)
    # further rounds match again at each distinct fitted φ, guided by its fitted C − T (matching's
    # own vote can flip to another cell when φ moves a little); a round that ends worse than the
    # one before does not replace it
    for _ in range(cfg.rot_rounds - 1 - (prior is not None)):
        for phi, fit, _pairs in list(fits):
            got = _fit_at(target, current, phi, cfg, guide_mm=fit["d_mm"], prior=prior)
            if got is not None:
                _merge(fits, got, cfg)
    n_tried = len(cands)
    if prior is not None and (not fits or max(f[1]["support"] for f in fits) < cfg.rot_min_pairs):
        # the scans alone cannot fix a turn within the prior's reach: the prior stands, and
        # matching at φ₀ decides the pairs
        return given(*prior)
    if not fits:
        return Rotation(None, None, False, "too few matched pairs to fix the rotation",
                        candidates=n_tried)
    fits.sort(key=lambda f: (-f[1]["support"], f[1]["chi2"]))
    # Near-ties in support (weak scenes: three or four pairs fit any of several φ) are broken by the
    # profiles: the tied φ at which the intensity and range profiles correlate clearly best wins.
    top = fits[0][1]["support"]
    tied = [f for f in fits if f[1]["support"] >= cfg.rot_ambiguity_ratio * top]
    evidence = _profile_evidence(target_scan, current_scan)
    if len(tied) > 1 and evidence is not None:
        scored = sorted(tied, key=lambda f: -evidence(f[0]))
        rest = [f for f in scored[1:] if abs(wrap180(f[0] - scored[0][0])) > cfg.rot_distinct_deg]
        if all(evidence(scored[0][0]) - evidence(f[0]) >= cfg.rot_profile_margin for f in rest):
            fits = [scored[0]] + [f for f in fits if f is not scored[0]]
            fits = [fits[0]] + [f for f in fits[1:] if f[1]["support"] < cfg.rot_ambiguity_ratio * top
                                or abs(wrap180(f[0] - fits[0][0])) <= cfg.rot_distinct_deg]
    decided = False
    if pose_ev is not None and len(fits) > 1:
        score0 = pose_ev(fits[0][0], fits[0][1]["d_mm"])
        rivals = [(pose_ev(f[0], f[1]["d_mm"]), f) for f in fits[1:]
                  if f[1]["support"] >= cfg.rot_pose_support * top
                  and abs(wrap180(f[0] - fits[0][0])) > cfg.rot_distinct_deg]
        if rivals:
            best_s, best_f = max(rivals, key=lambda x: x[0])
            if best_s >= cfg.rot_pose_ratio * score0 + cfg.rot_pose_margin:
                fits = [best_f] + [f for f in fits if f is not best_f]
                decided = True
    phi, fit, pairs = fits[0]
    alt = next((f for f in fits[1:] if abs(wrap180(f[0] - phi)) > cfg.rot_distinct_deg), None)
    alt_deg = alt[0] if alt else None
    alt_support = alt[1]["support"] if alt else 0.0
    sigma = math.sqrt(max(float(fit["cov"][0, 0]), 0.0)) * cfg.rot_sigma_scale
    rot = Rotation(phi_deg=phi, sigma_deg=sigma, fixed=True, support=fit["support"],
                   alternative_deg=alt_deg, alternative_support=alt_support, candidates=n_tried,
                   pairs=pairs)
    if prior is not None and prior[1] <= 0.0:
        rot.phi_deg, rot.sigma_deg = prior[0], 0.0  # held, not fitted
    if fit["support"] < cfg.rot_min_pairs:
        rot.fixed = False
        rot.reason = ("only %.1f consistent matched pair(s): too few to fix the rotation"
                      % fit["support"])
    elif not decided and alt is not None and alt_support >= cfg.rot_ambiguity_ratio * top:
        rot.fixed = False
        rot.reason = ("two rotations fit about equally well (%.1f° with %.1f pairs, %.1f° with %.1f):"
                      " the scans cannot fix the rotation (a symmetric place?)"
                      % (phi, fit["support"], alt_deg, alt_support))
    if not rot.fixed:
        rot.phi_deg = rot.sigma_deg = None
        rot.pairs = None
    return rot
