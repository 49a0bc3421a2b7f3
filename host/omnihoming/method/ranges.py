"""The sonar range profiles as evidence of the pose between two scans: a correlative registration.

A scan's range profile (one nearest echo every degree) is a ring of points around the scanner. Two
scans of one room, the current one moved into the target's pose (turned by φ, moved by C − T),
put their echoes on the same walls and boxes; people and a moved box put some elsewhere, which
only lowers the score. ``register`` searches every φ (``rot_range_step_deg`` apart) and every
translation within ``match_vote_reach_mm`` on a grid of ``rot_range_cell_mm`` cells for the pose
that lays most of the current echoes onto the target's, at once for all translations of a φ: the
target's echoes are a grid image blurred by a Gaussian of ``rot_range_blur_cells`` cells (the
echoes' own scatter, and a half step of φ at a few metres), the current's turned echoes another,
and the score of every translation is their circular cross-correlation (by FFT). The strongest
distinct φ are the poses it proposes (``rotation``'s hypotheses, where the features alone cannot
fix the rotation): unlike the vote over feature pairs, this needs no edge in common at all, so it
finds the pose of a sparse room (plain walls, a few plain boxes) whose scans share two edges or
none.

The score is not the evidence the choice weighs: a rectangular room lays its walls onto each other
turned by 180° as well, and ``rotation``'s pose check (the two profiles moved into each other's
pose, occlusion included) and its feature pairs decide between the poses proposed here.
"""

import math

import numpy as np

from omnihoming.method.config import DEFAULT


def echoes(scan):
    """The scan's sonar echoes: (every range (n,), the echoes' points in the scan's own frame (m, 2)
    mm, the has-echo mask (n,)) — no echo, and one at the sonar's maximum, is none —, or None when
    the scan carries no range profile."""
    got = profile(scan)
    if got is None:
        return None
    r, ok, cos_th, sin_th = got
    points = np.empty((len(r), 2))
    np.multiply(r, cos_th, out=points[:, 0])
    np.multiply(r, sin_th, out=points[:, 1])
    return r, points[ok], ok


def profile(scan):
    """What ``echoes`` reads of the scan: (every range (n,), the has-echo mask (n,), the bins'
    cos and sin (read-only)), or None without a range profile."""
    if scan is None or getattr(scan, "ranges_mm", None) is None:
        return None
    got = scan.ranges_mm
    # (a list, as a scan's file and the board give it, read by fromiter: the same floats)
    r = np.fromiter(got, float, len(got)) if isinstance(got, list) else np.asarray(got, float)
    cos_th, sin_th = _bearings(len(r), scan.range_step_deg)
    return r, (r > 0) & (r < scan.max_mm), cos_th, sin_th


_BEARINGS = {}


def _bearings(n, step_deg):
    """cos and sin of a profile's bins' bearings (``n`` bins ``step_deg`` apart), computed once per
    profile shape (read-only)."""
    key = (n, float(step_deg))
    got = _BEARINGS.get(key)
    if got is None:
        th = np.radians(np.arange(n) * step_deg)
        got = np.cos(th), np.sin(th)
        for a in got:
            a.setflags(write=False)
        _BEARINGS[key] = got
    return got


def _raster(points, n, cell):
    """Count images (K, n, n) of K point sets (K, m, 2), the grid centred on the origin; points
    off the grid are left out."""
    k = points.shape[0]
    ij = np.floor(points * (1.0 / cell) + n / 2.0).astype(np.int64)
    ok = ((ij >= 0) & (ij < n)).all(axis=-1)
    flat = (np.arange(k)[:, None] * (n * n) + ij[..., 0] * n + ij[..., 1])[ok]
    # counted in floats (each a sum of ones: the same whole numbers as integer counts, no cast)
    return np.bincount(flat, np.ones(len(flat)), minlength=k * n * n).reshape(k, n, n)


_GRIDS = {}


def _grid(n, cell, blur_cells, reach_mm):
    """What ``register``'s grid holds whatever the scans (computed once per configuration): the
    blur's transfer function (n, n // 2 + 1), the translation of each index (n,) mm, the rows
    that hold a translation within reach, and the flat indices (rows × n, increasing) of the
    translations within reach among them."""
    key = (n, cell, blur_cells, reach_mm)
    got = _GRIDS.get(key)
    if got is None:
        fy = np.fft.fftfreq(n)
        fx = np.fft.rfftfreq(n)
        blur = np.exp(-2.0 * (math.pi * blur_cells) ** 2 * (fy[:, None] ** 2 + fx[None, :] ** 2))
        shift = np.fft.fftfreq(n, 1.0 / n) * cell  # index → translation (wrapped), mm
        reach = (shift[:, None] ** 2 + shift[None, :] ** 2) <= reach_mm ** 2
        rows = np.nonzero(reach.any(axis=1))[0]
        inside = np.flatnonzero(reach[rows])
        for a in (blur, shift, rows, inside):
            a.setflags(write=False)
        got = _GRIDS[key] = (blur, shift, rows, inside)
    return got


def _images(target_scan, current_scan, cfg):
    """What ``register`` and ``translations`` start from: (the current echoes' points (m, 2), the
    target's echo image blurred, as a spectrum (n, n // 2 + 1), the grid's cells a side and cell
    size), or None without range profiles or echoes."""
    got_t, got_c = echoes(target_scan), echoes(current_scan)
    if got_t is None or got_c is None:
        return None
    p, q = got_t[1], got_c[1]
    if len(p) == 0 or len(q) == 0:
        return None
    n, cell = cfg.rot_range_grid, cfg.rot_range_cell_mm
    blur = _grid(n, cell, cfg.rot_range_blur_cells, cfg.match_vote_reach_mm)[0]
    return q, np.fft.rfft2(_raster(p[None], n, cell)[0]) * blur, n, cell


def register(target_scan, current_scan, cfg=DEFAULT, near_deg=None):
    """Every φ's best translation by the echoes: (φ grid (K,) degrees, score (K,) — the share of the
    current echoes laid onto the target's, blurred —, C − T (K, 2) mm), or None without range
    profiles or echoes. ``rotation`` picks its peaks. ``near_deg`` = (φ₀, reach): only the grid's φ
    within reach of φ₀ (a check of a chosen pose costs a few of the 180 images)."""
    got = _images(target_scan, current_scan, cfg)
    if got is None:
        return None
    q, field, n, cell = got
    _blur, shift, rows, inside = _grid(n, cell, cfg.rot_range_blur_cells, cfg.match_vote_reach_mm)
    k_phi = int(round(360.0 / cfg.rot_range_step_deg))
    phis = np.arange(k_phi) * (360.0 / k_phi)
    if near_deg is not None:
        phis = phis[np.abs((phis - near_deg[0] + 180.0) % 360.0 - 180.0) <= near_deg[1]]
        k_phi = len(phis)
        if k_phi == 0:
            return None
    t = np.radians(phis)[:, None]
    c, s = np.cos(t), np.sin(t)
    # score[k, i, j] = Σ_x field[x] · current_k[x − shift(i, j)]: every translation of a φ at once,
    # the inverse transform as numpy's irfft2 takes it (the inverse along the rows' axis, then the
    # real inverse along the last) but the second step only for the rows i that hold a translation
    # within reach (the same values: each row's transform is its own); the φ one at a time (the
    # same values, in arrays the allocator reuses — the whole stack at once, 24 MB for 180 φ, took
    # some 2,400 fresh pages a call, which cost more than the arithmetic; three at a time still
    # some 380 a check near a chosen φ where the process's heap is fragmented)
    best = np.empty(k_phi, np.int64)
    top = np.empty(k_phi)
    for k in range(k_phi):
        ck, sk = c[k:k + 1], s[k:k + 1]  # the current echoes turned by this φ (a stack of one)
        turned = np.stack([ck * q[:, 0] - sk * q[:, 1], sk * q[:, 0] + ck * q[:, 1]], axis=-1)
        spec = field[None] * np.conj(np.fft.rfft2(_raster(turned, n, cell), axes=(1, 2)))
        score = np.fft.irfft(np.fft.ifft(spec, n, axis=1)[:, rows, :], n, axis=2)
        within = score.reshape(-1)[inside]  # the translations within reach, in (i, j) order
        b = within.argmax()  # the first best in (i, j) order, as over the whole grid
        best[k] = inside[b]
        top[k] = within[b]
    i, j = rows[best // n], best % n
    return phis, top / len(q), np.stack([shift[i], shift[j]], axis=1)


def translations(target_scan, current_scan, phis_deg, k, sep_mm, cfg=DEFAULT):
    """At each φ of ``phis_deg``, the ``k`` best translations by the echoes (``register``'s score
    of every translation within reach): the score's local maxima, best first, each farther than
    ``sep_mm`` from every better one kept — a list per φ of C − T (mm, (2,) each); None without
    range profiles or echoes. Where people or a moved box stand, the best translation of the true
    φ may be an alias of it along a wall and the truth's the second or third (``rotation``'s
    echoes then fit these too)."""
    got = _images(target_scan, current_scan, cfg)
    if got is None:
        return None
    q, field, n, cell = got
    shift = _grid(n, cell, cfg.rot_range_blur_cells, cfg.match_vote_reach_mm)[1]
    reach = (shift[:, None] ** 2 + shift[None, :] ** 2) <= cfg.match_vote_reach_mm ** 2
    out = []
    for phi in phis_deg:
        t = math.radians(float(phi))
        c, s = math.cos(t), math.sin(t)
        turned = np.stack([c * q[:, 0] - s * q[:, 1], s * q[:, 0] + c * q[:, 1]], axis=-1)
        spec = field * np.conj(np.fft.rfft2(_raster(turned[None], n, cell)[0]))
        score = np.fft.irfft2(spec, (n, n))
        # a local maximum of the circular grid (the translations wrap as the transform does)
        top = reach.copy()
        for di, dj in ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)):
            top &= score >= np.roll(score, (di, dj), axis=(0, 1))
        idx = np.flatnonzero(top)
        idx = idx[np.argsort(-score.reshape(-1)[idx], kind="stable")]
        got = []
        for f in idx.tolist():
            d = np.array([shift[f // n], shift[f % n]], float)
            if all(math.hypot(*(d - e)) > sep_mm for e in got):
                got.append(d)
                if len(got) >= k:
                    break
        out.append(got)
    return out
