"""The sonar range profiles registered point by point: the pose, and how well it is known, where the
features are too few.

A scan's range profile is one nearest echo every degree. The sonar's cone is wide (``fz_r_cone_deg``,
15°): the reading at bearing θ is the nearest surface anywhere within θ ± 7.5°, so an echo drawn at
θ lies inside the wall it came from wherever the wall is seen obliquely (6 % short at 30° from
its normal). ``cloud`` undoes that first: the nearest surface of a reading r at θ must lie where
no neighbouring reading within a half cone is farther than r (their cones hold it too), so it
lies between the nearest farther reading on either side, a half cone in from each — at the
cone's edge nearest the wall's foot where the profile rises or falls, at the middle of a flat
stretch (a wall seen square on, a corner). The points so placed lie on the surfaces; each gets
the normal of the points around it (a wall's, or a corner's best line).

``fit`` then lays the current scan's points onto the target's from a starting pose (φ, C − T):
each current point, moved into the target's frame, is paired with the nearest target point, its
residual the distance along that point's normal (a point slides along a wall freely, as the
sampling of one wall from two places needs), and Gauss–Newton on (φ, C − T) with Tukey's biweight,
the cut-off and the pairing's reach annealed from far to near so that a start a few hundred
millimetres off converges. A person, a box that moved, a wall seen from one place only are
residuals beyond the cut-off: they carry no weight. What it returns: the pose, its covariance
(the residuals' scatter through the normal equations: a corridor, whose walls all face one way,
fixes the translation across it and leaves it free along it, and the covariance says so), and
the share of the current points the pose lays onto the target's — the evidence that decides
between starting poses (``ranked``).

Where ``rotation`` uses it: where the features fix no rotation, or fix it on fewer than
``rot_few_pairs`` consistent pairs (a sparse room: plain walls, a few plain boxes), every pose
the range profiles' registration proposes (``ranges.register``) is fitted here; the best is taken
when it lays at least ``echo_min_inliers`` of the points and leads every distinct pose by
``echo_margin``. ``solve``'s robust mode then answers with its C − T (docs/ROTATION.md,
"Where the features are too few").
"""

import math
from dataclasses import dataclass, field

import numpy as np

from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180


@dataclass
class Cloud:
    """A scan's echoes placed on their surfaces: points (m, 2) mm in the scan's frame, their unit
    normals (m, 2), and the squared norms of the points (the pairing's distances use them)."""

    points: np.ndarray
    normals: np.ndarray
    norms2: np.ndarray
    #: (3, m): −2·x, −2·y and the squared norm of each point (``_pairing``), made at its first use
    lifted: np.ndarray = field(default=None, repr=False)


@dataclass
class EchoFit:
    """A pose laid by the echoes: φ (degrees, [0, 360)), C − T (mm, the target's frame), the 3 × 3
    covariance of (φ in radians, C − T), and the share of the current points it lays onto the
    target's (``inliers``, in [0, 1])."""

    phi_deg: float
    d_mm: np.ndarray
    cov: np.ndarray
    inliers: float
    #: how far another reading of C − T (the features' fit) lies from this one, mm (2,): it joins
    #: the covariance along its direction (``d_cov``)
    disagreement_mm: np.ndarray = None

    def sigma_deg(self, cfg=DEFAULT):
        """σ of φ, degrees (``echo_sigma_scale`` × the fit's)."""
        return math.degrees(math.sqrt(max(float(self.cov[0, 0]), 0.0))) * cfg.echo_sigma_scale

    def d_cov(self, cfg=DEFAULT):
        """The 2 × 2 covariance of C − T, mm² (``echo_sigma_scale``² × the fit's, and the
        disagreement with another reading, when there is one, along its direction)."""
        cov = self.cov[1:, 1:] * cfg.echo_sigma_scale ** 2
        if self.disagreement_mm is not None:
            cov = cov + np.outer(self.disagreement_mm, self.disagreement_mm)
        return cov


def placed(ranges_mm, step_deg, max_mm, cfg=DEFAULT):
    """The echoes of one range profile placed on their surfaces (the module's docstring): bearings
    (degrees) and ranges of the readings that have one; a reading with no echo, at the sonar's
    maximum, or whose place no bearing satisfies (noise) is left out."""
    r = np.asarray(ranges_mm, float)
    n = len(r)
    ok = (r > 0) & (r < max_mm)
    half = 0.5 * cfg.fz_r_cone_deg
    k_max = int(math.ceil(2.0 * half / step_deg)) + 1
    # farther than r by more than the noise (floor + proportional, echo_plateau_sigmas of it)
    tol = cfg.echo_plateau_sigmas * (cfg.echo_noise_mm + cfg.echo_noise_rel * r)
    ks = np.arange(1, k_max + 1)
    idx = np.arange(n)

    def nearest_farther(sign):  # degrees to the nearest farther (or echo-less) reading that way
        j = (idx[:, None] + sign * ks[None, :]) % n
        farther = ~ok[j] | (r[j] > (r + tol)[:, None])
        return np.where(farther.any(axis=1), farther.argmax(axis=1) + 1, k_max + 1) * step_deg

    lo = np.maximum(-half, half - nearest_farther(-1))
    hi = np.minimum(half, nearest_farther(1) - half)
    good = ok & (lo <= hi + step_deg)
    return (idx * step_deg + 0.5 * (lo + hi))[good], r[good]


def cloud(scan, cfg=DEFAULT):
    """The ``Cloud`` of a scan's range profile, or None without one (or with too few echoes)."""
    if scan is None or getattr(scan, "ranges_mm", None) is None:
        return None
    theta, r = placed(scan.ranges_mm, scan.range_step_deg, scan.max_mm, cfg)
    if len(r) < cfg.echo_min_points:
        return None
    th = np.radians(theta)
    p = np.stack([r * np.cos(th), r * np.sin(th)], axis=1)
    # each point's normal: the least-spread direction of the points within echo_normal_mm
    p2 = (p * p).sum(axis=1)
    near = (p2[:, None] + p2[None, :] - 2.0 * (p @ p.T)) < cfg.echo_normal_mm ** 2
    w = near.astype(float)
    cnt = w.sum(axis=1)
    mu = (w @ p) / cnt[:, None]
    sxx = (w @ (p[:, 0] ** 2)) / cnt - mu[:, 0] ** 2
    syy = (w @ (p[:, 1] ** 2)) / cnt - mu[:, 1] ** 2
    sxy = (w @ (p[:, 0] * p[:, 1])) / cnt - mu[:, 0] * mu[:, 1]
    # the smaller eigenvector of [[sxx, sxy], [sxy, syy]]: at angle ½·atan2(2sxy, sxx − syy) + 90°
    a = 0.5 * np.arctan2(2.0 * sxy, sxx - syy) + 0.5 * math.pi
    normals = np.stack([np.cos(a), np.sin(a)], axis=1)
    return Cloud(p, normals, p2)


def moved(cl, phi_deg, origin_mm):
    """Another scan's cloud ``cl`` as this scan sees it: a scanner standing at ``origin_mm`` of
    ``cl``'s own frame and turned by ``phi_deg`` against it (counter-clockwise) sees each point q
    at R(−φ)·(q − origin), each normal turned by −φ. With the pose of one scan against another
    known (by dead reckoning, say) the echoes of both can be laid as one (``joined``)."""
    a = math.radians(float(phi_deg))
    c, s = math.cos(a), math.sin(a)
    rot = np.array([[c, s], [-s, c]])  # R(−φ), applied to row vectors as v @ rot.T
    p = (cl.points - np.asarray(origin_mm, float)) @ rot.T
    return Cloud(p, cl.normals @ rot.T, (p * p).sum(axis=1))


def joined(*clouds):
    """One cloud of several in one frame (``moved`` into it): their points and normals together;
    None ones are left out, and None when none is left."""
    got = [c for c in clouds if c is not None]
    if not got:
        return None
    p = np.concatenate([c.points for c in got])
    return Cloud(p, np.concatenate([c.normals for c in got]), (p * p).sum(axis=1))


def _pairing(tc, x):
    """For points ``x`` (k, 2) in the target's frame: the nearest target point of each and the
    distance to it.

    |x − p|² = |x|² + (|p|² − 2 x·p): the bracket, for every pair at once, is one product of
    (x, y, 1) with the cloud's (−2 p_x, −2 p_y, |p|²) (``Cloud.lifted``), and |x|², the same for
    every p of a row, does not move its nearest: one pass over the (k × m) distances, not four."""
    if tc.lifted is None:
        tc.lifted = np.stack([-2.0 * tc.points[:, 0], -2.0 * tc.points[:, 1], tc.norms2])
    xs = np.empty((len(x), 3))
    xs[:, :2] = x
    xs[:, 2] = 1.0
    part = xs @ tc.lifted
    j = part.argmin(axis=1)
    return j, np.sqrt(np.maximum((x * x).sum(axis=1) + part[np.arange(len(x)), j], 0.0))


def _turned(q, phi):
    """The points ``q`` ((n, 2)) turned by ``phi`` radians about the scanner."""
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([c * q[:, 0] - s * q[:, 1], s * q[:, 0] + c * q[:, 1]], axis=1)


def _system(tc, q, phi, d, reach, cut):
    """Residuals along the normals, their Jacobian in (φ, C − T) and biweights at one pose."""
    rq = _turned(q, phi)
    x = rq + d
    j, dist = _pairing(tc, x)
    nrm = tc.normals[j]
    e = ((x - tc.points[j]) * nrm).sum(axis=1)
    jac = np.stack([nrm[:, 1] * rq[:, 0] - nrm[:, 0] * rq[:, 1], nrm[:, 0], nrm[:, 1]], axis=1)
    u = e / cut
    w = np.where((np.abs(u) < 1.0) & (dist < reach), (1.0 - u * u) ** 2, 0.0)
    return e, jac, w


def fit(tc, cc, phi_deg, d_mm, cfg=DEFAULT):
    """The current cloud ``cc`` laid onto the target's ``tc`` from the pose (``phi_deg``, C − T =
    ``d_mm``): an ``EchoFit``, or None when too few points stay paired to fit (the module's
    docstring)."""
    phi, d = math.radians(float(phi_deg)), np.array(d_mm, float)
    q = cc.points
    stages = len(cfg.echo_reach_mm)
    for it in range(cfg.echo_iterations):
        stage = min(it // cfg.echo_stage_iterations, stages - 1)
        e, jac, w = _system(tc, q, phi, d, cfg.echo_reach_mm[stage], cfg.echo_cut_mm[stage])
        if w.sum() < cfg.echo_min_points:
            return None
        jw = jac * w[:, None]
        try:
            step = -np.linalg.solve(jw.T @ jac + cfg.echo_ridge * np.eye(3), jw.T @ e)
        except np.linalg.LinAlgError:
            return None
        phi += float(step[0])
        d = d + step[1:]
        if (stage == stages - 1 and abs(step[0]) < cfg.echo_converged_rad
                and math.hypot(*step[1:]) < cfg.echo_converged_mm):
            break
    e, jac, w = _system(tc, q, phi, d, cfg.echo_reach_mm[-1], cfg.echo_cut_mm[-1])
    used = w > 0
    if w.sum() < cfg.echo_min_points:
        return None
    normal = (jac * w[:, None]).T @ jac
    s2 = float((w * e * e).sum() / max(w.sum() - 3.0, 1.0))
    try:
        cov = s2 * np.linalg.inv(normal + cfg.echo_ridge * np.eye(3))
    except np.linalg.LinAlgError:
        return None
    return EchoFit(math.degrees(phi) % 360.0, d, cov, float(used.mean()))


def left_out(cl, n):
    """The cloud ``cl`` ``n`` times, each time without the points of one of ``n`` equal sectors of
    bearing in its own frame (sector k: [k·360/n, (k+1)·360/n) degrees): [(k, cloud)], a sector
    that holds no point skipped."""
    b = np.degrees(np.arctan2(cl.points[:, 1], cl.points[:, 0])) % 360.0
    k = np.minimum((b * n / 360.0).astype(int), n - 1)
    out = []
    for j in range(int(n)):
        keep = k != j
        if keep.all():
            continue
        out.append((j, Cloud(cl.points[keep], cl.normals[keep], cl.norms2[keep])))
    return out


def laid(tc, cc, phi_deg, d_mm, cfg=DEFAULT):
    """The share of the current points that the pose (``phi_deg``, C − T = ``d_mm``) lays onto the
    target's as it stands, not fitted (the last stage's reach and cut-off, as ``fit``'s
    ``inliers``)."""
    _e, _j, w = _system(tc, cc.points, math.radians(float(phi_deg)), np.asarray(d_mm, float),
                        cfg.echo_reach_mm[-1], cfg.echo_cut_mm[-1])
    return float((w > 0).mean())


def slides(tc, cc, f, cfg=DEFAULT):
    """Does the fit ``f`` stay about as good slid along its least-fixed direction? The share of
    current points laid at C − T + s·v (v: the covariance's major axis, φ held), at each slide
    s of ``echo_slide_mm`` one way or the other, against the fit's own: True when on one side every
    slide keeps ``echo_slide_share`` of it — walls that all run one way (people or a moved box
    standing in for the cross wall) fix nothing along them, whatever the normal equations say
    about the points the pose happens to pair."""
    if f.inliers <= 0:
        return True
    _w, vecs = np.linalg.eigh(f.cov[1:, 1:])
    v = vecs[:, 1]
    phi = f.phi_deg
    for sign in (1.0, -1.0):
        kept = [laid(tc, cc, phi, f.d_mm + sign * s * v, cfg) / f.inliers for s in cfg.echo_slide_mm]
        if min(kept) >= cfg.echo_slide_share:
            return True
    return False


def distinct(a, b, cfg=DEFAULT):
    """Two poses are distinct explanations: φ more than ``rot_distinct_deg`` apart, or C − T more
    than ``echo_distinct_mm``."""
    return (abs(wrap180(a.phi_deg - b.phi_deg)) > cfg.rot_distinct_deg
            or math.hypot(*(a.d_mm - b.d_mm)) > cfg.echo_distinct_mm)


def conflict(diff, cov, cfg=DEFAULT, sigmas=None):
    """Two readings of C − T ``diff`` apart disagree: by more than ``sigmas`` (default
    ``echo_conflict_sigmas``) of their combined covariance ``cov`` (χ²; a singular ``cov``
    cannot vouch for them: they do)."""
    try:
        chi2 = float(diff @ np.linalg.solve(cov, diff))
    except np.linalg.LinAlgError:
        chi2 = math.inf
    return chi2 > (cfg.echo_conflict_sigmas if sigmas is None else sigmas) ** 2


def fitted(tc, cc, starts, cfg=DEFAULT):
    """Every start (φ, C − T) fitted (``fit``): those that converge, the most points laid first."""
    return ranked_all(fit(tc, cc, phi, d, cfg) for phi, d in starts)


def ranked_all(fits):
    """Fits (``EchoFit`` or None, as ``fit`` gives them): those that converged, the most points
    laid first (``fitted``'s order, on fits already made)."""
    return sorted((f for f in fits if f is not None), key=lambda f: -f.inliers)


def ranked(fits, cfg=DEFAULT):
    """Of fitted poses (``EchoFit``): (the one laying the most points, the best one distinct from
    it or None), or (None, None) when there are none (replayable on stored fits)."""
    if not fits:
        return None, None
    fits = sorted(fits, key=lambda f: -f.inliers)
    return fits[0], next((f for f in fits[1:] if distinct(f, fits[0], cfg)), None)


def clear(chosen, alternative, cfg=DEFAULT):
    """The chosen fit lays at least ``echo_min_inliers`` of the points and leads the alternative by
    ``echo_margin``: the echoes alone fix the pose."""
    if chosen is None:
        return False
    lead = chosen.inliers - (alternative.inliers if alternative is not None else 0.0)
    return chosen.inliers >= cfg.echo_min_inliers and lead >= cfg.echo_margin


def screened_turns(tc, cc, phis_deg, ds_mm, cell_mm, cfg=DEFAULT):
    """``screened`` at every turn of ``phis_deg`` and every C − T of ``ds_mm`` at once, each
    current point paired with the target point nearest the middle of its ``cell_mm`` square (a
    raster of the target's nearest points over the cloud and the first stage's reach about it),
    not with its own nearest: → (turns, translations) the biweights' sums, near ``screened``'s (a
    point is paired within some ``cell_mm`` of where it lies). A raster looked up costs little
    beside a pairing per pose, so a search over every turn can afford it
    (``rotation._wide_turns``)."""
    reach, cut = cfg.echo_reach_mm[0], cfg.echo_cut_mm[0]
    lo = tc.points.min(axis=0) - reach
    shape = tuple(int(n) for n in np.ceil((tc.points.max(axis=0) + reach - lo) / cell_mm).astype(int) + 1)
    ix, iy = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    middles = lo + (np.stack([ix.ravel(), iy.ravel()], axis=1) + 0.5) * cell_mm
    nearest = np.concatenate([_pairing(tc, middles[k:k + 4096])[0]
                              for k in range(0, len(middles), 4096)]).reshape(shape)
    ds = np.asarray(ds_mm, float).reshape(-1, 2)
    q = cc.points
    out = np.zeros((len(phis_deg), len(ds)))
    for a, phi_deg in enumerate(phis_deg):
        rq = _turned(q, math.radians(float(phi_deg)))
        x = rq[None, :, :] + ds[:, None, :]
        k = np.floor((x - lo) / cell_mm).astype(int)
        inside = (k[..., 0] >= 0) & (k[..., 0] < shape[0]) & (k[..., 1] >= 0) & (k[..., 1] < shape[1])
        j = nearest[np.clip(k[..., 0], 0, shape[0] - 1), np.clip(k[..., 1], 0, shape[1] - 1)]
        gap = x - tc.points[j]
        u = (gap * tc.normals[j]).sum(axis=2) / cut
        near = inside & ((gap * gap).sum(axis=2) < reach * reach) & (np.abs(u) < 1.0)
        out[a] = np.where(near, (1.0 - u * u) ** 2, 0.0).sum(axis=1)
    return out


def seen_through(tc, cc, phi_deg, d_mm, cfg=DEFAULT):
    """The share of the current points that the pose (``phi_deg``, C − T = ``d_mm``) does not lay
    onto the target's (``laid``'s pairing) and whose reading runs on past a surface the target
    saw: along the current scanner's ray to the point, a target point lies within
    ``echo_ray_mm`` (or ``echo_ray_slope`` × its distance) of the ray and ``echo_through_mm`` or
    more nearer than the reading. A person or a box standing where the target saw nothing gives a
    reading shorter than the target's surface behind it: that is no evidence against the pose,
    only what changed. A reading that goes through where the target saw a wall is (but for a
    thing taken away): the pose puts the current scanner somewhere the target's room is not."""
    phi = math.radians(float(phi_deg))
    q = cc.points
    rq = _turned(q, phi)
    d = np.asarray(d_mm, float)
    rho = np.sqrt((rq * rq).sum(axis=1))
    u = rq / rho[:, None]
    v = tc.points - d
    along = u @ v.T  # (current, target): each target point's distance along each current ray
    across = np.abs(u[:, :1] * v[None, :, 1] - u[:, 1:] * v[None, :, 0])
    near = (along > 0) & (across < np.maximum(cfg.echo_ray_mm, cfg.echo_ray_slope * along))
    first = np.where(near, along, np.inf).min(axis=1)
    _e, _j, w = _system(tc, q, phi, d, cfg.echo_reach_mm[-1], cfg.echo_cut_mm[-1])
    through = (w <= 0) & np.isfinite(first) & (rho > first + cfg.echo_through_mm)
    return float(through.mean())


def net_share(tc, cc, fit, cfg=DEFAULT):
    """A fitted pose's net share: the share of the current points it lays (``fit.inliers``) less
    the share it reads through the target's surfaces (``seen_through``) — the echoes' evidence
    for it with what a new obstacle hides counted for nothing and a reading past a wall the
    target saw counted against it."""
    return fit.inliers - seen_through(tc, cc, fit.phi_deg, fit.d_mm, cfg)


def screened(tc, cc, phi_deg, ds_mm, cfg=DEFAULT):
    """The current points laid onto the target's at φ from each C − T of ``ds_mm`` ((k, 2) mm),
    not fitted, weighed as ``fit``'s first stage weighs them (its reach and cut-off: a pose some
    300 mm off the truth still pairs its points there) → (k,) the biweights' sums. A coarse grid
    of translations screened so, its best fitted, reaches basins the registration's translations
    miss (``rotation._wide_translations``). (One translation at a time: pairing several at once
    in one product cost more, 2–8 at a time 4–25 times as much on this machine.)"""
    reach, cut = cfg.echo_reach_mm[0], cfg.echo_cut_mm[0]
    q = cc.points
    rq = _turned(q, math.radians(float(phi_deg)))
    out = []
    for d in np.asarray(ds_mm, float).reshape(-1, 2):
        x = rq + d
        j, dist = _pairing(tc, x)
        u = ((x - tc.points[j]) * tc.normals[j]).sum(axis=1) / cut
        out.append(float(np.where((np.abs(u) < 1.0) & (dist < reach), (1.0 - u * u) ** 2, 0.0).sum()))
    return np.array(out)
