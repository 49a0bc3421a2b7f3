"""The rotation φ of the current scan's frame against the target's, from the two scans alone.

A landmark at world bearing β is seen at θ_t = β − h_t from the target and at θ_c = β − h_c from
here (h: the world bearing of each scan's index mark), so θ_c + φ is its bearing in the target's
frame, φ = h_c − h_t (counter-clockwise, degrees, [0, 360)). No heading sensor, no odometry, no guess
(docs/ROTATION.md says why this method and what it costs):

1. **Hypotheses** (``_hypotheses``). Candidate poses from a vote over (φ, C − T): every pair of
   alike features (same edge sign, similar gradient, intensities and range: matching's steps 2–3)
   votes, for each φ on a 2° grid, for the vector r_t·u(θ_t) − r_c·u(θ_c + φ); the pairs of true
   landmarks agree on one window only near the true φ and translation, so the vote is not biased
   by parallax (a compass that correlates the profiles is). Its strongest peaks, and the weaker
   ones the pose and edge checks (below) confirm best, are the hypotheses. Features alone suffice
   (a file may hold only those).
2. **Joint fits** (``_fit_hypotheses``). Each hypothesis is fitted from the pairs that voted for
   it: (φ, C − T) together, each pair saying r_t·u(θ_t) − r_c·u(θ_c + φ) = C − T with the pair's
   covariance from its fuzzy spreads (as in robust fusion), reweighted with Tukey's biweight
   (cut-off annealed from wide to ``robust_c`` × ``rot_cov_scale``). Bearings are precise to
   ~0.05°, ranges to centimetres: the covariance weighs them so. The best few are matched again at
   their fitted pose (``match.match`` guided by the fitted C − T) and fitted again.
3. **The choice** (``_choose``, ``_result``). A fit's evidence is its support (consistent pairs,
   sum of biweights) plus ``rot_pose_weight`` × the pose check (each sonar profile moved into the
   other's pose, parallax included: the share of echoes that agree) plus ``rot_edge_weight`` × the
   edge check (the share of edges an edge of the other scan of the same sign, moved into the pose,
   predicts). Neither check reads an intensity, so a light that changed between the scans does not
   change them. The strongest fit is chosen — but φ is fixed only when its evidence exceeds the
   best distinct alternative's (farther than ``rot_distinct_deg``) by ``rot_margin``: the better of
   two weak explanations is no answer, and the reason names both (a symmetric corridor seen from
   its middle, or too few landmarks in common). Fewer than ``rot_min_pairs`` consistent pairs never
   fix φ. The chosen pose is matched once more and fitted to its fixed point; the pairs it gives no
   weight are set aside (``Rotation.rejected``: a box that moved, a person, a mismatch).

φ̃ is a symmetric fuzzy number: centre φ̂, σ from the fit's covariance (scaled by the residuals' χ²
and ``rot_sigma_scale``); ``solve`` adds it to every θ_c's spread.

A turn known from elsewhere (``estimate(…, prior=(φ₀, σ₀))``, ``homing solve --rotation``) is one
more basin and one more equation in each fit within its reach; σ₀ = 0 holds φ at φ₀.
"""

import dataclasses
import itertools
import math
import weakref
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from omnihoming.method import echofit, fusion, fuzzify, ranges
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.match import admissible, appearance, geometric_median, match


@dataclass
class Rotation:
    """φ of the current frame against the target's, or why the scans cannot fix it."""

    phi_deg: float | None
    sigma_deg: float | None
    fixed: bool
    reason: str | None = None
    support: float = 0.0  # consistent pairs of the chosen pose (sum of biweights)
    alternative_deg: float | None = None  # the best distinct pose's φ
    alternative_support: float = 0.0
    candidates: int = 0
    pairs: tuple | None = None  # (current, target) indices matched at φ̂ and consistent with it
    rejected: tuple | None = None  # (current, target, off_mm) arrays: matched at φ̂, inconsistent
    evidence: dict = field(default_factory=dict)  # the choice's figures (``_choose``)
    #: the pose the echoes fixed (``echofit.EchoFit``) where the features were too few, or None;
    #: robust solving then answers with its C − T
    echo: object = None
    #: C − T of the chosen fit (mm, the target's frame), or None
    translation_mm: object = None
    #: the chosen joint fit (its ``d_mm``, ``cov``, ``support``…), or None
    fit: object = None
    #: where the features fixed the pose and the echoes, laid from it, read C − T apart from the
    #: features' answer: that reading (``echofit.EchoFit``), whose disagreement joins the answer's
    #: σ in robust solving (``solve``), or None
    echo_reading: object = None
    #: where the estimate laid the range profiles' registration's poses by the echoes (the features
    #: fixed no pose, or few pairs): those fits as ``echo_poses`` gives them (distinct, the most
    #: points laid first), kept so that a caller need not fit them again; None where it did not
    range_poses: object = None

    def to_json(self):
        def r(v, nd=4):
            return None if v is None else round(float(v), nd)

        out = {"support_pairs": r(self.support, 2), "alternative_deg": r(self.alternative_deg),
               "alternative_support_pairs": r(self.alternative_support, 2),
               "basins_tried": self.candidates}
        out.update({k: r(v, 3) if isinstance(v, float) else v for k, v in self.evidence.items()})
        return {"rotation_deg": r(self.phi_deg), "rotation_sigma_deg": r(self.sigma_deg),
                "rotation_fixed": self.fixed, "rotation_reason": self.reason, "rotation": out}


def given(phi_deg, sigma_deg=0.0):
    """A rotation known from elsewhere (a compass, or 0 for scans known to be aligned)."""
    return Rotation(phi_deg=float(phi_deg) % 360.0, sigma_deg=float(sigma_deg), fixed=True)


def unfixed(reason, candidates=0, **kw):
    """The scans cannot fix φ: no rotation, and ``reason`` in words a user understands."""
    return Rotation(None, None, False, reason, candidates=candidates, **kw)


def turn_features(arrays, phi_deg):
    """A copy of ``match.feature_arrays`` with every bearing turned by φ (into the target's frame)."""
    out = dict(arrays)
    out["theta_deg"] = (np.asarray(arrays["theta_deg"], float) + phi_deg) % 360.0
    return out


# --- the profiles (compass, correlation) --------------------------------------------------------

def circular_xcorr(a, b):
    """c[s] = Σ_i a[i]·b[i + s] (circular), by FFT; a and b of equal length."""
    n = len(a)
    return np.fft.irfft(np.conj(np.fft.rfft(a)) * np.fft.rfft(b), n=n)


def _normalised(x):
    x = np.asarray(x, float)
    x = x - x.mean()
    s = x.std()
    return x / s if s > 0 else None


def _neighbours(x):
    """Each entry's neighbours in a circular 1-D array: (x[k − 1], x[k + 1]) for every k, as
    ``np.roll`` by 1 and by −1 gives them (two slices joined: roll's own overhead is most of its
    cost on the vote's 180 rows)."""
    return np.concatenate((x[-1:], x[:-1])), np.concatenate((x[1:], x[:1]))


def _peaks(score, step_deg, n_peaks, sep_deg):
    """The ``n_peaks`` highest local maxima of a circular score, at least ``sep_deg`` apart:
    [(φ_deg, score / max score)]."""
    score = np.asarray(score, float)
    # (``max`` and ``all`` as the reductions they are, without the methods' Python wrappers)
    top = float(np.maximum.reduce(score))
    if not math.isfinite(top) or top <= 0:
        return []
    n = len(score)
    before, after = _neighbours(score)
    is_max = (score >= before) & (score >= after)
    finite = np.isfinite(score)
    if not np.logical_and.reduce(finite):  # a partial score (``_Votes.coarse``): no peak where unknown
        is_max &= finite
    idx = is_max.nonzero()[0]
    idx = idx[score[idx].argsort()[::-1]]
    out, chosen = [], []
    for k, s in zip(idx.tolist(), score[idx].tolist()):
        phi = (k * step_deg) % 360.0
        # wrap180 on Python floats, inlined: this loop runs over every local maximum
        for p in chosen:
            if abs((phi - p + 180.0) % 360.0 - 180.0) < sep_deg:
                break
        else:
            out.append((phi, s / top))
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


# --- 1. hypotheses: a vote over (φ, C − T) --------------------------------------------------------


@dataclass
class _Peak:
    """A peak of the (φ, C − T) vote: φ, its score (share of the best), the translation its votes
    agree on and the candidate pairs that cast them (current, target indices)."""

    phi: float
    score: float
    _d: np.ndarray | None
    _voters: tuple | None  # (current, target, vectors) of the votes in the peak's window
    #: (the vote's ``_Votes``, weak references to the peaks taken with this one) until its window
    #: is read: weak, so that no peak and its group hold each other (and the vote, with its
    #: buffers) in a cycle that only the garbage collector would free
    _window: tuple | None = None

    def _read(self):
        if self._window is not None:
            votes, group = self._window
            votes.windows(group)

    @property
    def d(self):
        """The translation its votes agree on (their mean), or None."""
        self._read()
        return self._d

    @property
    def voters(self):
        """The votes' pairs, one to one (``_one_to_one``), or None for a pose not from the vote."""
        self._read()
        if self._voters is not None and len(self._voters) == 3:
            ci, tj, vec = self._voters
            self._voters = _one_to_one(ci, tj, vec, self.d)
        return self._voters


#: φ rows of the vote counted at once (``_vote``). More rows a chunk are fewer numpy calls, but
#: past 20 a chunk's arrays (the votes' float products, 20 × 519 × 8 bytes each on the bench's
#: timing pair) outgrow what the allocator hands back from its free lists in a process that holds
#: many scenes (the bench's): an estimate of the bench's timing pair took 130–350 fresh pages,
#: 1–2 ms, at 24–36 rows when the cells were counted by bincount into int64 grids, and 351 and 424
#: at 30 and 36 rows with them counted in place (2026-12-25, the 541 pairs' scenes held).
_VOTE_CHUNK = 20


def _vote(tgt, cur, cfg, n_peaks):
    """The vote's strongest ``n_peaks`` peaks (``_Peak``), strongest first (``_Votes``)."""
    votes = _Votes.count(tgt, cur, cfg)
    return votes.peaks(n_peaks) if votes is not None else []


def _scored(raw):
    """Each φ row's score from the rows' counts: a landmark's pairs straddle two φ steps, so the
    neighbours' votes count half (raw[k − 1] + raw[k + 1], circularly)."""
    before, after = _neighbours(raw)
    return raw + 0.5 * (before + after)


class _Votes:
    """The (φ, C − T) vote of two scans' features: each φ's score and best window, and its peaks.

    Every pair of alike features (matching's steps 2–3 without the bearing window) votes, at each φ
    of a ``rot_hough_step_deg`` grid, for the vector r_t·u(θ_t) − r_c·u(θ_c + φ) on a grid of
    ``rot_vote_cell_mm`` cells; a φ's score is its best 2×2-cell count (a window twice the cell
    wide, so a cluster narrower than a cell lies whole in one), half the neighbouring φ's added.
    The pairs of true landmarks agree on one window only near the true φ and C − T (parallax-free:
    a compass that correlates the profiles is not).

    A peak's translation and its votes are taken from the vote when first read, for the peaks
    taken with it at once (``peaks``; the same figures whichever are taken together): a scene the
    strongest few already decide reads no other peak's."""

    def __init__(self, cfg, raw, best, k_phi, cells, lift, n_cells, cp, sp, pairs, count):
        self.cfg, self.raw, self.best, self.k_phi = cfg, raw, best, k_phi
        self.cells, self.lift, self.n_cells, self.cp, self.sp = cells, lift, n_cells, cp, sp
        self.pairs = pairs  # (ci, tj, px, py, qx, qy)
        self._count = count  # counts φ rows into ``raw`` and ``best`` (``_count_votes``)
        self.known = np.zeros(k_phi, bool)  # the rows counted
        self.score = None
        self._found = {}

    def _rows(self, rows):
        """Count the rows ``rows`` not counted yet."""
        rows = np.asarray(rows, np.intp)
        rows = rows[~self.known[rows]]
        if len(rows):
            self._count(rows)
            self.known[rows] = True

    def coarse(self):
        """Every ``rot_vote_coarse_stride``-th φ row counted, then the rows between those whose
        count is within ``rot_vote_coarse_share`` of their best and their neighbours: the scores
        of the rows around those (count and both neighbours known) as ``complete`` gives them,
        −inf elsewhere (no peak there). → whether the vote is whole."""
        cfg, k_phi = self.cfg, self.k_phi
        stride = cfg.rot_vote_coarse_stride
        if stride <= 1 or k_phi < 3 * stride:
            self.complete()
            return True
        rows = np.arange(0, k_phi, stride)
        self._rows(rows)
        got = self.raw[rows]
        top = rows[got >= cfg.rot_vote_coarse_share * np.maximum.reduce(got)]
        near = (top[:, None] + np.arange(1 - stride, stride)[None, :]).ravel() % k_phi
        mark = np.zeros(k_phi, bool)  # the rows near, once each and in order (np.unique's)
        mark[near] = True
        self._rows(mark.nonzero()[0])
        known = self.known
        if np.logical_and.reduce(known):
            self.complete()
            return True
        before, after = _neighbours(known)
        exact = known & before & after
        self.score = np.where(exact, _scored(self.raw), -np.inf)
        self._found = {}
        return False

    def complete(self):
        """Every φ row counted: each φ's score, its count and half of its two neighbours'."""
        if self.score is not None and self.known.all():
            return
        self._rows(np.arange(self.k_phi))
        self.score = _scored(self.raw)
        self._found = {}

    def peaks(self, n_peaks, groups=None):
        """The ``n_peaks`` strongest peaks (``_Peak``), strongest first; ``groups``: how many of
        them (the first ones) are read at once, the rest together."""
        got = self._found.get(n_peaks)
        if got is None:
            got = _peaks(self.score, 360.0 / self.k_phi, n_peaks, self.cfg.rot_peak_sep_deg)
            self._found[n_peaks] = got
        out = [_Peak(phi, s, None, None) for phi, s in got]
        cut = len(out) if groups is None else min(groups, len(out))
        for part in (out[:cut], out[cut:]):
            refs = [weakref.ref(p) for p in part]
            for p in part:
                p._window = (self, refs)
        return out

    def windows(self, group):
        """Each peak's votes: those in its φ's best window (b, c) = cells b, b + 1 × c, c + 1 of
        the counted grid, the peaks of ``group`` (weak references) at once (their translations and
        votes set)."""
        group = [p for p in (r() for r in group) if p is not None and p._window is not None]
        if not group:
            return
        if len(group) == 1:
            self._one_window(group[0])
            return
        k_phi, n_cells, lift, cp, sp = self.k_phi, self.n_cells, self.lift, self.cp, self.sp
        ci, tj, px, py, qx, qy = self.pairs
        ks = np.array([int(round(p.phi * k_phi / 360.0)) % k_phi for p in group])
        bx, by = np.divmod(self.best[ks], n_cells + 1)
        ix, iy = self.cells(ks)
        near = (((ix - (bx[:, None] + lift).astype(np.int32)).view(np.uint32) <= 1)
                & ((iy - (by[:, None] + lift).astype(np.int32)).view(np.uint32) <= 1))
        h, j = near.nonzero()
        c_h, s_h = cp[ks[h], 0], sp[ks[h], 0]
        q_x, q_y = qx[j], qy[j]
        vec = np.empty((len(j), 2))  # (numpy's own calls here: np.stack is a Python function)
        np.subtract(px[j], c_h * q_x - s_h * q_y, out=vec[:, 0])
        np.subtract(py[j], s_h * q_x + c_h * q_y, out=vec[:, 1])
        n_h = np.bincount(h, minlength=len(ks))
        sums = np.empty((len(ks), 2))
        sums[:, 0] = np.bincount(h, vec[:, 0], len(ks))
        sums[:, 1] = np.bincount(h, vec[:, 1], len(ks))
        # the window's mean: the window is 300 mm wide, so no vote lies far from it
        means = sums / np.maximum(n_h, 1)[:, None]
        ends = n_h.cumsum().tolist()
        for k, p in enumerate(group):
            lo, hi = (ends[k - 1] if k else 0), ends[k]
            p._d = means[k] if hi > lo else None
            p._voters = (ci[j[lo:hi]], tj[j[lo:hi]], vec[lo:hi])
            p._window = None

    def _one_window(self, p):
        """``windows`` of one peak: the same figures, its row's numbers taken as numbers where
        ``windows`` takes them as columns of its peaks' rows (a column broadcast costs numpy
        about twice a number's)."""
        k_phi, n_cells, lift = self.k_phi, self.n_cells, self.lift
        ci, tj, px, py, qx, qy = self.pairs
        k = int(round(p.phi * k_phi / 360.0)) % k_phi
        bx, by = divmod(int(self.best[k]), n_cells + 1)
        c, s = float(self.cp[k, 0]), float(self.sp[k, 0])
        ix, iy = self.cells(None, (c, s))
        j = (((ix - np.int32(bx + lift)).view(np.uint32) <= 1)
             & ((iy - np.int32(by + lift)).view(np.uint32) <= 1)).nonzero()[0]
        q_x, q_y = qx[j], qy[j]
        n = len(j)
        vec = np.empty((n, 2))
        np.subtract(px[j], c * q_x - s * q_y, out=vec[:, 0])
        np.subtract(py[j], s * q_x + c * q_y, out=vec[:, 1])
        h = np.zeros(n, np.intp)
        sums = np.empty((1, 2))
        sums[:, 0] = np.bincount(h, vec[:, 0], 1)
        sums[:, 1] = np.bincount(h, vec[:, 1], 1)
        p._d = (sums / max(n, 1))[0] if n else None
        p._voters = (ci[j], tj[j], vec)
        p._window = None

    @classmethod
    def count(cls, tgt, cur, cfg, whole=True, alike=None):
        """The vote of two scans' feature arrays, or None when no pair of features is alike;
        ``whole`` false: no row counted yet (``coarse``, ``complete``); ``alike``: their
        ``match.appearance``, when taken already."""
        if len(tgt["theta_deg"]) == 0 or len(cur["theta_deg"]) == 0:
            return None
        ok, _ = admissible(cur, tgt, cfg, bearings=False, alike=alike)
        ci, tj = ok.nonzero()
        if len(ci) == 0:
            return None
        return _count_votes(tgt, cur, cfg, ci, tj, whole)


_VOTE_GRIDS = {}


def _turns(k_phi):
    """The vote's φ grid (k_phi rows over the circle): cos and sin of each row's φ as columns
    (k_phi, 1), computed once per grid (read-only)."""
    got = _VOTE_GRIDS.get(("turns", k_phi))
    if got is None:
        phis = np.arange(k_phi) * (360.0 / k_phi)
        got = np.cos(np.radians(phis))[:, None], np.sin(np.radians(phis))[:, None]
        for a in got:
            a.flags.writeable = False
        _VOTE_GRIDS[("turns", k_phi)] = got
    return got


def _chunk_grids(rows_max, n_cells, small, lane):
    """What a chunk of the vote's count adds to every vote's cell whatever the scans, computed
    once per shape (read-only): each row's offset into the chunk's flat grids (rows_max, 1), which
    windows of the (n_cells + 1)² grid are true windows (1, else 0), flat over the rows, and the
    rows' own indices (rows_max,)."""
    key = ("chunk", rows_max, n_cells, np.dtype(small).str, np.dtype(lane).str)
    got = _VOTE_GRIDS.get(key)
    if got is None:
        w_g = n_cells + 1
        offsets = (np.arange(rows_max, dtype=lane) * lane(w_g * w_g))[:, None]
        valid = np.zeros((rows_max, w_g, w_g), small)
        valid[:, :n_cells - 1, :n_cells - 1] = 1
        got = offsets, valid.ravel(), np.arange(rows_max)
        for a in got:
            a.flags.writeable = False
        _VOTE_GRIDS[key] = got
    return got


def _count_votes(tgt, cur, cfg, ci, tj, whole=True):
    """``_Votes.count`` of the alike pairs (``ci``, ``tj``). (Each pair's figures are its two
    features', computed per feature and taken for each pair: the same numbers as per pair, at a
    few dozen features' cost instead of several hundred pairs'.)"""
    tt = np.radians(tgt["theta_deg"])
    px_f, py_f = tgt["r_mm"] * np.cos(tt), tgt["r_mm"] * np.sin(tt)
    tc = np.radians(cur["theta_deg"])
    qx_f, qy_f = cur["r_mm"] * np.cos(tc), cur["r_mm"] * np.sin(tc)
    px, py, qx, qy = px_f[tj], py_f[tj], qx_f[ci], qy_f[ci]
    k_phi = int(round(360.0 / cfg.rot_hough_step_deg))
    cp, sp = _turns(k_phi)
    cell = cfg.rot_vote_cell_mm
    half = int(np.ceil(cfg.match_vote_reach_mm / cell)) + 1
    # A vote v = P − R(φ)·q, (k_phi, n) (u(θ_c + φ) = R(φ)·u(θ_c): no trigonometry per vote), lies
    # in the cell (floor(v_x / cell), floor(v_y / cell)); the cells −(half − 1) … half − 1 span
    # ±reach, and a vote beyond them counts for no window (in a grid clamped at ±half it would
    # fall in the ring around them, whose windows can never win). Window (b, c) holds the cells
    # b − 1, b × c − 1, c: one count of the cells, then the 2×2 sums. The cells are counted in
    # cell units shifted by more than any vector's length (both ranges are below match_r_max_mm,
    # step 1), so that truncation is the floor and one unsigned comparison (or clamp) tests both ends.
    inv = 1.0 / cell
    n_cells = 2 * half - 1
    lift = int(np.ceil(2.0 * cfg.match_r_max_mm * inv)) + 2
    shift = lift + half - 1
    qxs, qys = (qx_f * inv)[ci], (qy_f * inv)[ci]
    pxs, pys = (px_f * inv + shift)[tj], (py_f * inv + shift)[tj]

    def cells(rows, cs=None):
        """The votes' cells (ix, iy) (lifted: ``lift`` too high) at the φ rows ``rows`` (``cs``:
        one row's cos and sin as numbers, ``rows`` then unread)."""
        c, s = (cp[rows], sp[rows]) if cs is None else cs
        ix = c * qxs
        ix -= s * qys
        np.subtract(pxs, ix, out=ix)
        iy = s * qxs
        iy += c * qys
        np.subtract(pys, iy, out=iy)
        return ix.astype(np.int32), iy.astype(np.int32)

    # counted a few φ at a time (``_VOTE_CHUNK``): the same counts as all at once, in arrays small
    # enough to stay in the cache and in the allocator's free lists (a (180 × n) array per step
    # costs more in fresh pages than in arithmetic). The cells are counted on a grid one cell wider
    # each way, W = n_cells + 1: a vote outside the n_cells × n_cells grid is clamped into that last
    # row or column (one ``minimum`` per axis: the unsigned lifted index of a vote below the grid
    # wraps above it), so every vote is counted and none is picked out; the windows (b, c) are the
    # 2×2 sums taken along the flattened grid (cell j + cell j + 1, then that + the same W on), and a
    # window that reaches the extra row or column, or wraps past a row's end, is multiplied by 0
    # (``valid``): every count is ≥ 0, so it wins no argmax a true window does not win first, and
    # where every window is empty the first true window, (0, 0), is first in both orders.
    w_g = n_cells + 1
    n_grid = w_g * w_g
    best = np.zeros(k_phi, np.int64)
    raw = np.zeros(k_phi)
    small = np.int16 if len(ci) < 2 ** 15 else np.int32  # a window holds at most one vote per pair
    rows_max = min(_VOTE_CHUNK, k_phi)
    # the lanes of the cell indices: unsigned, 16 bits where every lifted cell and every flat index
    # of a chunk's grids fits (it does for the default grid: lifted cells < 300, 20 × 42² < 2¹⁶)
    top = max(int(np.ceil(shift + 2.0 * cfg.match_r_max_mm * inv)) + 1, rows_max * n_grid)
    lane = np.uint16 if top < 2 ** 16 else np.uint32
    offsets, valid, ar = _chunk_grids(rows_max, n_cells, small, lane)
    n_q = len(ci)
    # the products' operands as whole (rows, votes) arrays: numpy takes a product of a column and a
    # row through buffers that repeat each (about 3× the time of the same product of two whole
    # arrays); the votes' figures repeated down the rows once, each chunk's cos and sin copied
    # across them once (the same products, bit for bit); x = c·q_x − s·q_y and y = s·q_x + c·q_y
    # side by side, then P − both, truncated, lowered by ``lift`` and clamped in one call each (a
    # product of a (2, rows, votes) array and a (rows, votes) one would take numpy's broadcasting
    # loop, about 2.5× the instructions of two plain products)
    tiles = np.empty((4, rows_max, n_q))
    for k, v in enumerate((qxs, qys, pxs, pys)):
        np.copyto(tiles[k], v)
    t_qx, t_qy, t_pxy = tiles[0], tiles[1], tiles[2:]
    f_c, f_s, f_a, f_b = (np.empty((rows_max, n_q)) for _ in range(4))
    f_xy = np.empty((2, rows_max, n_q))
    # the clamp's bound as a whole array (numpy's minimum against a scalar takes no vector loop)
    cap = np.empty((2, rows_max, n_q), lane)
    cap.fill(n_cells)
    lift_l, w_l, one = lane(lift), lane(w_g), small(1)
    # the chunk's cell counts in ``small`` and their sums along the grid, in buffers made once (a
    # fresh array of each per chunk is two allocations of 20 × 42² cells); the counts are added in
    # place (``np.add.at`` with a ``small`` one: numpy's indexed loop), where bincount counted
    # into a fresh int64 grid of 20 × 42² cells, zeroed, then cast into ``small`` — the same
    # counts, without zeroing and casting four times the bytes
    cnt_all = np.empty(rows_max * n_grid, small)
    pair_all = np.empty(rows_max * n_grid, small)
    box_all = np.empty(rows_max * n_grid, small)
    # the cells in their lanes (the cast of ``astype``, into a buffer made once)
    ixy_all = np.empty((2, rows_max, n_q), lane)
    mul, add, sub = np.multiply, np.add, np.subtract

    def count(rows):
        """Each φ row's best window (its count into ``raw``, its index into ``best``) of the
        rows ``rows`` (ascending indices), ``_VOTE_CHUNK`` at a time: each row's figures are its
        own whichever rows are counted beside it."""
        for lo in range(0, len(rows), _VOTE_CHUNK):
            part = rows[lo:lo + _VOTE_CHUNK]
            k = len(part)
            # ``cells``' arithmetic, in buffers made once
            c, s = f_c[:k], f_s[:k]
            np.copyto(c, cp[part])
            np.copyto(s, sp[part])
            a, b, xy = f_a[:k], f_b[:k], f_xy[:, :k]
            qx_k, qy_k = t_qx[:k], t_qy[:k]
            mul(c, qx_k, a)
            mul(s, qy_k, b)
            sub(a, b, xy[0])
            mul(s, qx_k, a)
            mul(c, qy_k, b)
            add(a, b, xy[1])
            sub(t_pxy[:, :k], xy, xy)
            ixy = ixy_all[:, :k]
            np.copyto(ixy, xy, casting="unsafe")
            sub(ixy, lift_l, ixy)
            np.minimum(ixy, cap[:, :k], ixy)
            ix, iy = ixy
            mul(ix, w_l, ix)
            add(ix, iy, ix)
            add(ix, offsets[:k], ix)
            n_flat = k * n_grid
            cnt = cnt_all[:n_flat]
            cnt.fill(0)
            np.add.at(cnt, ix.ravel(), one)
            pair = add(cnt[:-1], cnt[1:], pair_all[:n_flat - 1])
            box = box_all[:n_flat]
            add(pair[:-w_g], pair[w_g:], box[:n_flat - 1 - w_g])
            box[n_flat - 1 - w_g:] = 0
            mul(box, valid[:n_flat], box)
            box = box.reshape(k, n_grid)
            # the first best window, in (b, c) order, as its index b·W + c on the counted grid
            at = box.argmax(axis=1)
            best[part] = at
            raw[part] = box[ar[:k], at]

    votes = _Votes(cfg, raw, best, k_phi, cells, lift, n_cells, cp, sp, (ci, tj, px, py, qx, qy),
                   count)
    if whole:
        votes.complete()
    return votes


def _one_to_one(ci, tj, vec, d):
    """Voters as pairs, one target per current feature and one current per target: of several, the
    one whose vector lies nearest ``d``."""
    if len(ci) == 0:
        return ci, tj
    off = np.hypot(*(vec - d).T)
    order = off.argsort(kind="stable")
    seen_c, seen_t, keep = set(), set(), []
    cl, tl = ci.tolist(), tj.tolist()
    for k in order.tolist():
        if cl[k] not in seen_c and tl[k] not in seen_t:
            seen_c.add(cl[k])
            seen_t.add(tl[k])
            keep.append(k)
    keep = np.array(keep, int)
    keep.sort()
    return ci[keep], tj[keep]


def basins(tgt, cur, cfg=DEFAULT):
    """Candidate (φ in degrees, C − T in mm) from the (φ, C − T) vote, strongest first; a peak far
    weaker than the best (below ``rot_basin_min_score`` of its vote) is left out."""
    return [(p.phi, p.d) for p in _vote(tgt, cur, cfg, cfg.rot_max_basins)
            if p.score >= cfg.rot_basin_min_score]


# --- 2. the joint fit ----------------------------------------------------------------------------


def _feature_inputs(arrays, cfg):
    """Per feature: the centroid and σ of its fuzzy range and bearing (robust fusion's reading,
    ``fuzzify``): (r̃ centroid, σ_r, θ, σ_θ). A bearing's spreads do not depend on θ, so the
    current scan's serve every turn (θ_c + φ)."""
    r = fuzzify.range_number(arrays["r_mm"], arrays["wc_deg"], arrays["wm_deg"], cfg,
                             bias_gain=cfg.robust_bias_gain)
    th = fuzzify.bearing_number(arrays["theta_deg"], arrays["g"], arrays["wsl_deg"], arrays["wsr_deg"],
                                cfg)
    return fuzzify.centroid(r), fuzzify.sigma(r), fuzzify.centroid(th), fuzzify.sigma(th)


#: The feature fields ``_feature_inputs`` reads.
_INPUT_FIELDS = ("r_mm", "wc_deg", "wm_deg", "theta_deg", "g", "wsl_deg", "wsr_deg")


def _both_inputs(tgt, cur, cfg):
    """``_feature_inputs`` of both scans, taken in one pass over their features joined (each
    feature's figures are its own, element by element): (target's, current's)."""
    n = len(tgt["r_mm"])
    # (the fields joined as the rows of one array: one allocation, not one concatenation a field)
    both = np.empty((len(_INPUT_FIELDS), n + len(cur["r_mm"])))
    for row, k in zip(both, _INPUT_FIELDS):
        row[:n] = tgt[k]
        row[n:] = cur[k]
    got = _feature_inputs(dict(zip(_INPUT_FIELDS, both)), cfg)
    return tuple(x[:n] for x in got), tuple(x[n:] for x in got)


@dataclass
class _Scans:
    """What the stages share: both scans' feature arrays and per-feature fuzzy inputs, and the
    pose check when the scans carry range profiles."""

    tgt: dict
    cur: dict
    ft: tuple
    fc: tuple
    pose: object = None
    #: within one estimate, per fit (the fit itself kept, so that its id stays its own): the
    #: choice's checks (fit, pose, edges) and the chosen pose's final fit (fit, prior, final) — a
    #: second choice, once the range profiles' poses have joined, weighs most fits again
    checked: list = field(default_factory=list)
    finals: list = field(default_factory=list)
    #: both scans' echo clouds (``echofit.cloud``; ``_clouds``), made at their first use
    clouds: tuple | None = None
    #: the fits' per-feature terms (``_fit_terms``), made at the first fit
    terms: tuple | None = None
    #: matching's steps of each pair of features that no turn changes (``match.appearance``),
    #: made at their first use (``_alike``): the vote and every match at a turn read the same
    alike: tuple | None = None


def _alike(sc, cfg):
    """``match.appearance`` of the two scans' features, made once per estimate (``_Scans.alike``)."""
    if sc.alike is None:
        sc.alike = appearance(sc.cur, sc.tgt, cfg)
    return sc.alike


def _clouds(sc, target_scan, current_scan, cfg):
    """Both scans' echo clouds (``echofit.cloud``, None without one), each made once per estimate
    (``_Scans.clouds``): the echoes' pose, their refinement and their check of the features' pose
    read the same ones."""
    if sc.clouds is None:
        sc.clouds = (echofit.cloud(target_scan, cfg), echofit.cloud(current_scan, cfg))
    return sc.clouds


def _information(rt, rc, tt_deg, a_rad, sig, cfg):
    """Each pair's information matrix (the inverse of its vector's covariance, robust fusion's) with
    the current bearing at a = θ_c + δφ: its entries (l00, l01, l11)."""
    cov = fusion.pair_covariances(rt, rc, tt_deg, np.degrees(a_rad), sig,
                                  floor_mm=cfg.robust_sigma_floor_mm, range_corr=cfg.robust_range_corr)
    det = cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] ** 2
    return cov[:, 1, 1] / det, -cov[:, 0, 1] / det, cov[:, 0, 0] / det


class _Information:
    """``_information`` of one set of pairs at any current bearing a: what does not depend on a
    (the target's terms of ``fusion.pair_covariances``) taken once; each call then does its
    arithmetic on the same values in the same order, so that it gives the same numbers, bit for
    bit, as ``_information`` (the fit's settling phase calls it at every step)."""

    def __init__(self, rt, rc, tt_deg, sig, cfg):
        tt = np.radians(tt_deg)
        s_rt, s_rc, s_tt, s_tc = (np.asarray(x, float) for x in sig)
        ct, st = np.cos(tt), np.sin(tt)
        v0, v2 = s_rt * s_rt, np.radians(s_tt) ** 2
        v1, v3 = s_rc * s_rc, np.radians(s_tc) ** 2
        # The entries are kept as rows (c00, c11, c01), each term of fusion.pair_covariances a
        # row of one call: the Jacobian's columns r_t and θ_t (their terms, which do not depend on
        # a, summed as pair_covariances sums them: r_t's + r_c's, then + θ_t's), r_c and θ_c.
        # Column r_c is −u(a): its products are those of u(a) (a sign squared is exact); column θ_c
        # is r_c·(sin a, −cos a): its c01 product is −(r_c sin a)(r_c cos a), added as the
        # product with −v3 (the same number: a sign is exact).
        # (rows of one array by np.array: np.stack is a Python function, the same copies)
        self.t0 = np.array([ct * ct * v0, st * st * v0, ct * st * v0])
        jx, jy = -rt * st, rt * ct
        self.t2 = np.array([jx * jx * v2, jy * jy * v2, jx * jy * v2])
        self.v1 = v1
        self.v3 = np.array([v3, v3, -v3])
        self.rc = rc
        self.corr = cfg.robust_range_corr
        if self.corr:
            self.cst2 = np.array([2.0 * ct, 2.0 * st])  # × (cos a, sin a): c00's and c11's terms
            self.tsc = np.array([ct, st])  # × (sin a, cos a): c01's
            self.v_corr = self.corr * s_rt * s_rc
        self.floor2 = cfg.robust_sigma_floor_mm ** 2

    @classmethod
    def of(cls, tp, cq, cfg):
        """The same from the fits' per-feature terms (``_fit_terms``) taken for each pair: ``tp``
        the target's rows, ``cq`` the current's (the same values as ``__init__`` computes per
        pair: each term is its feature's, element by element)."""
        self = cls.__new__(cls)
        self.t0, self.t2 = tp[2:5], tp[5:8]
        self.v1 = cq[2]
        self.v3 = np.array([cq[3], cq[3], -cq[3]])
        self.rc = cq[0]
        self.corr = cfg.robust_range_corr
        if self.corr:
            self.cst2, self.tsc = tp[8:10], tp[10:12]
            self.v_corr = tp[12] * cq[4]
        self.floor2 = cfg.robust_sigma_floor_mm ** 2
        return self

    def __call__(self, a_rad, out=None):
        """(l00, l01, l11) at the current bearings ``a_rad``; ``out``: a (3, pairs) array to write
        them into (then returned)."""
        # (numpy's calls with their outputs in place of the operators' and of ``out=``: the same
        # products, each call a little cheaper)
        mul, add = np.multiply, np.add
        tc = np.radians(np.degrees(a_rad))
        n = len(tc)
        u = np.empty((2, n))
        np.cos(tc, u[0])
        np.sin(tc, u[1])
        # column r_c: (cos² a, sin² a, cos a·sin a)·v1, on the start's terms, then θ_t's
        c = np.empty((3, n))
        mul(u, u, c[:2])
        mul(u[0], u[1], c[2])
        mul(c, self.v1, c)
        add(c, self.t0, c)
        add(c, self.t2, c)
        # column θ_c: ((r_c sin a)², (r_c cos a)², −(r_c sin a)(r_c cos a))·v3
        q = mul(u[::-1], self.rc)
        p = np.empty((3, n))
        mul(q, q, p[:2])
        mul(q[0], q[1], p[2])
        mul(p, self.v3, p)
        add(c, p, c)
        if self.corr:
            e = np.empty((3, n))
            mul(self.cst2, u, e[:2])  # 2·cos t·cos a, 2·sin t·sin a
            g = mul(self.tsc, u[::-1])  # cos t·sin a, sin t·cos a
            add(g[0], g[1], e[2])
            mul(e, self.v_corr, e)
            np.subtract(c, e, c)
        c2 = c[:2]
        add(c2, self.floor2, c2)
        c00, c11, c01 = c
        det = np.subtract(mul(c00, c11), np.square(c01))
        if out is None:
            np.divide(c, det, c)
            np.negative(c[2], c[2])
            return c[1], c[2], c[0]
        np.divide(c11, det, out[0])
        np.negative(np.divide(c01, det, out[1]), out[1])
        np.divide(c00, det, out[2])
        return out


def _fit_terms(ft, fc, cfg):
    """What the fits take of each feature whatever the pairs, computed once per estimate (``_Scans``)
    and taken for each pair (element by element: the same numbers as computed per pair): the
    target's rows (P = r̃_t·u(θ_t) as x and y, the terms of ``_Information`` that do not depend on
    the current bearing: its ``t0`` and ``t2`` rows, 2·cos θ_t and 2·sin θ_t, cos θ_t and sin θ_t,
    ρ·σ_rt) and the current's (r̃_c, θ_c in degrees, σ_rc², σ_θc² in radians², σ_rc)."""
    rt, s_rt, tt_deg, s_tt = (np.asarray(x, float) for x in ft)
    rc, s_rc, tc_deg, s_tc = (np.asarray(x, float) for x in fc)
    tt = np.radians(tt_deg)
    # (each row computed into its place: the same products as the expressions of one feature)
    mul = np.multiply
    tgt = np.empty((13, len(rt)))
    ct, st = np.cos(tt, tgt[10]), np.sin(tt, tgt[11])
    v0, v2 = s_rt * s_rt, np.square(np.radians(s_tt))
    jy = mul(rt, ct, tgt[0])  # (jy is P's x)
    mul(rt, st, tgt[1])  # (P's y)
    jx = mul(-rt, st)
    for k, (a, b, v) in enumerate(((ct, ct, v0), (st, st, v0), (ct, st, v0), (jx, jx, v2),
                                   (jy, jy, v2), (jx, jy, v2)), 2):
        mul(mul(a, b, tgt[k]), v, tgt[k])
    mul(2.0, ct, tgt[8])
    mul(2.0, st, tgt[9])
    mul(cfg.robust_range_corr, s_rt, tgt[12])
    cur = np.empty((5, len(rc)))
    cur[0], cur[1], cur[4] = rc, tc_deg, s_rc
    mul(s_rc, s_rc, cur[2])
    np.square(np.radians(s_tc), cur[3])
    return tgt, cur


def joint_fit(tgt, cur_turned, ic, it, cfg=DEFAULT, prior=None, settle=True):
    """Fit (δφ, C − T) over matched pairs of a turned current scan; → dict or None.

    ``prior`` = (δφ₀, σ₀) in degrees, against the turned frame: the rotation known from elsewhere
    joins the fit as one more equation δφ = δφ₀ ± σ₀ (σ₀ = 0 holds δφ at δφ₀).

    Gauss–Newton reweighted with Tukey's biweight, its cut-off annealed (``rot_anneal``) from wide
    to robust_c × ``rot_cov_scale``; the pairs' covariances are taken at the start while the cut-off
    anneals, then (``settle``) at each step's φ until the fit settles, so that the result depends on
    the pairs and the fixed point, not on the start; a screening fit (``settle`` false) stops at
    ``rot_screen_tol_rad`` with the start's covariances.

    Returns {"dphi_deg", "d_mm" (2,), "cov" (3×3: φ in degrees², d in mm²), "weights", "support",
    "chi2", "off_mm" (each pair's residual length)}.
    """
    return _fit(_feature_inputs(tgt, cfg), _feature_inputs(cur_turned, cfg), ic, it, 0.0, cfg, prior,
                settle)


def _fit(ft, fc, ic, it, phi, cfg, prior=None, settle=True):
    """``joint_fit`` on per-feature inputs (``_feature_inputs``), the current bearings turned by φ
    (degrees); δφ and the prior are against φ."""
    return _fit_many(ft, fc, [(ic, it, phi, prior)], cfg, settle)[0]


def _fit_many(ft, fc, jobs, cfg, settle=True, warm=None, tol=None, terms=None):
    """``_fit`` of several jobs (ic, it, φ, prior) at once: [fit dict or None], in order; ``terms``:
    ``_fit_terms`` of ``ft`` and ``fc`` when taken already.

    ``warm``: C − T (mm) near the solution for every job, each with δφ = 0 (the current features
    turned by a fitted φ already): the fits start there, at the final cut-off — no annealing from
    the pairs' geometric median, and with ``settle`` the covariances follow φ from the first step —
    and end at the fixed point they reach from there.

    The fits are independent; their element-wise steps run side by side as the rows of (fits ×
    pairs) arrays (padded with pairs of no weight), each fit stopping where it would alone, and
    each one's sums are taken over its own pairs in the same order as alone: every fit is the one
    it would be alone, bit for bit, and a few cost little more than one."""
    out = [None] * len(jobs)
    rows_of = [k for k, job in enumerate(jobs) if len(job[0]) >= 2]
    if not rows_of:
        return out
    h_n = len(rows_of)
    ns = [len(jobs[k][0]) for k in rows_of]
    m = max(ns)
    one = h_n == 1  # one fit: a scalar added to every pair is the same sum as a repeated one
    if one:
        ic, it = np.asarray(jobs[rows_of[0]][0]), np.asarray(jobs[rows_of[0]][1])
        row = col = None
    else:
        ic = np.concatenate([np.asarray(jobs[k][0]) for k in rows_of])
        it = np.concatenate([np.asarray(jobs[k][1]) for k in rows_of])
        row = np.repeat(np.arange(h_n), ns)
        col = np.concatenate([np.arange(n) for n in ns])
    tab_t, tab_c = _fit_terms(ft, fc, cfg) if terms is None else terms
    # the pairs' terms (``_fit_terms``), each row contiguous (``take``: a subscript tab[:, it] lays
    # them out pair by pair, so that every row the steps read is strided 13 values apart)
    tp, cq = tab_t.take(it, axis=1), tab_c.take(ic, axis=1)
    px, py, rc = tp[0], tp[1], cq[0]
    tc = cq[1] + (float(jobs[rows_of[0]][2]) if one
                  else np.repeat([float(jobs[k][2]) for k in rows_of], ns))
    priors = [jobs[k][3] for k in rows_of]
    fixed = [p is not None and p[1] <= 0.0 for p in priors]
    prior_rad = [math.radians(p[0]) if p is not None else 0.0 for p in priors]
    prior_info = [0.0 if p is None or p[1] <= 0.0 else 1.0 / math.radians(p[1]) ** 2 for p in priors]
    delta = [prior_rad[h] if fixed[h] else 0.0 for h in range(h_n)]
    tcr = np.radians(tc)
    # the current bearings at the start (the start's vectors and the pairs' information take them;
    # a warm settling fit needs neither)
    a = None if warm is not None and settle else tcr + (delta[0] if one else np.repeat(delta, ns))
    ends = list(itertools.accumulate(ns))
    # the translations (rows) and δφ (a column) of the fits, updated in place
    if warm is not None:
        d = np.array([np.asarray(warm[k], float) for k in rows_of])
    else:
        start = np.empty((len(px), 2))
        np.subtract(px, rc * np.cos(a), out=start[:, 0])
        np.subtract(py, rc * np.sin(a), out=start[:, 1])
        d = np.array([geometric_median(start[e - n:e]) for n, e in zip(ns, ends)])
    dphi = np.array(delta)[:, None]
    full = min(ns) == m

    def padded(v):
        if full:
            return v.reshape(h_n, m)
        p = np.zeros((h_n, m))
        p[row, col] = v
        return p

    PXY = tp[:2].reshape(2, h_n, m) if full else np.array([padded(px), padded(py)])
    RC, TC = padded(rc), padded(tcr)
    # the pairs' information (l00, l01, l11) and room for each step's residuals
    # (``_gauss_newton_many``)
    work = np.zeros((5, h_n, m))
    info = work[:3]
    # the pairs' information at any φ (``_Information``: the same numbers as ``_information``)
    at = _Information.of(tp, cq, cfg)
    if warm is None or not settle:
        # (a warm settling fit takes them at its first step's φ, which is the start's: not here)
        if one:
            at(a, info.reshape(3, m))  # (a view: ``work`` is contiguous)
        else:
            for k, v in enumerate(at(a)):
                info[k][row, col] = v
    c_final = cfg.robust_c * cfg.rot_cov_scale
    # the cut-off anneals with the covariances of the start; then (``settle``) they follow φ to the
    # fixed point, at the final cut-off
    if tol is None:
        tol = cfg.rot_settle_tol_rad if settle else cfg.rot_screen_tol_rad
    phases = ([c_final * f for f in cfg.rot_anneal] + [c_final] * cfg.robust_iters,
              [c_final] * (cfg.robust_iters if settle else 0))
    if warm is not None:  # near the solution already: the last phase alone (``settle``: the second)
        phases = ([], phases[1]) if settle else ([c_final] * cfg.robust_iters, [])
    ws = _Step(PXY, RC, TC, work)  # the steps' arrays, made once
    alive = [True] * h_n  # no fit has failed (no weight left, a singular system)
    N = [None] * h_n
    for follow, schedule in enumerate(phases):
        run = list(alive)  # still stepping in this phase
        for c in schedule:
            if not any(run):
                break
            if follow:
                a_h = tcr + (delta[0] if h_n == 1 else np.repeat(delta, ns))
                if full and all(run):
                    at(a_h, info.reshape(3, h_n * m))  # (a view: ``work`` is contiguous)
                else:
                    new = at(a_h)
                    for h in range(h_n):
                        if run[h]:
                            for k, v in enumerate(new):
                                info[k][h, :ns[h]] = v[ends[h] - ns[h]:ends[h]]
            steps = _gauss_newton_many(PXY, RC, TC, dphi, d, work, c, ns, run,
                                       newton=follow and cfg.rot_settle_newton, ws=ws)
            for h, step in enumerate(steps):
                if step is None:
                    continue
                Nh, g, w, H = step
                # no weight left: Σ w·l00 is a sum of w ≥ 0 times l00 > 0 (an information, its
                # covariance floored), so it is 0 exactly where every w is (w.any(), cheaper): a
                # w above 0 is at least (2⁻⁵³)² (1 − u² below 1 by an ulp or more), l00 far above
                # 10⁻²⁰⁰, so no product underflows to 0; neither is NaN (fmax takes w's to 0)
                if not Nh[1][1] > 0.0:
                    alive[h] = run[h] = False
                    continue
                if prior_info[h]:
                    Nh[0][0] += prior_info[h]
                    g[0] += prior_info[h] * (prior_rad[h] - delta[h])
                    if H is not None:
                        H[0][0] += prior_info[h]
                if fixed[h]:  # φ held: the translation alone
                    Nh[0] = [1.0, 0.0, 0.0]
                    Nh[1][0] = Nh[2][0] = g[0] = 0.0
                    if H is not None:
                        H[0] = [1.0, 0.0, 0.0]
                        H[1][0] = H[2][0] = 0.0
                got = _newton_step(H, g) if H is not None else None
                # a Newton step leaves about the square of itself: it may stop at a larger one
                stop = tol if got is None else max(tol, cfg.rot_settle_newton_tol_rad)
                if got is None:
                    got = _solve3(Nh, g)
                if got is None:
                    alive[h] = run[h] = False
                    continue
                N[h] = Nh
                x = got[0]
                delta[h] += x[0]
                dphi[h, 0] = delta[h]
                d[h, 0] += x[1]
                d[h, 1] += x[2]
                if abs(x[0]) < stop and math.hypot(x[1], x[2]) < 1e4 * stop and c == c_final:
                    run[h] = False
    # final weights and residuals at the solution
    rw, m2 = _biweights(PXY, RC, TC, dphi, d, work, c_final, ws=ws)
    # (the residuals at the solution, as ``_biweights`` left them)
    off = np.hypot(ws.r0, ws.r1)
    jac = _DEG_JAC
    for h, k in enumerate(rows_of):
        if not alive[h]:
            continue
        n = ns[h]
        w_h = rw[h, :n]
        # (``sum``'s own reduction, without the method's Python wrapper: the same pairwise sums)
        support = float(_add_reduce(w_h))
        dof = max(support - 3.0, 1.0)
        chi2 = float(_add_reduce(w_h * m2[h, :n])) / dof
        got = _solve3(N[h], [0.0, 0.0, 0.0])
        if got is None:
            continue
        cov_x = np.array(got[1]) / got[2] * max(chi2, 1.0)
        if fixed[h]:
            cov_x[0, :] = cov_x[:, 0] = 0.0
        out[k] = {"dphi_deg": math.degrees(delta[h]), "d_mm": d[h].copy(), "cov": jac @ cov_x @ jac,
                  "weights": w_h.copy(), "support": support, "chi2": chi2, "off_mm": off[h, :n].copy()}
    return out


#: (δφ, d) → (δφ in degrees, d): the fit's covariance in the units it reports
_DEG_JAC = np.diag([math.degrees(1.0), 1.0, 1.0])
_DEG_JAC.flags.writeable = False


class _Step:
    """The arrays a set of fits' Gauss–Newton steps write (``_biweights``, ``_gauss_newton_many``)
    and the views of them those read, made once per set (``_fit_many``): each step writes them
    whole, with the same products in the same order as into fresh ones — on a few dozen pairs
    numpy's subscripts and allocations cost about what its arithmetic does."""

    def __init__(self, pxy, rc, tc, work):
        _two, h_n, m = pxy.shape
        self.pxy, self.rc, self.tc, self.work = pxy, rc, tc, work
        self.a = np.empty((h_n, m))
        # r_c for the x and y rows alike (a product of two arrays of one shape: numpy broadcasts
        # one against another through its iterator, at about twice the cost on a few dozen pairs)
        self.rc2 = np.empty((2, h_n, m))
        np.copyto(self.rc2, rc)
        # r_c·cos a, r_c·sin a; then ∂e_x/∂δφ, ∂e_y/∂δφ: r_c·sin a, −r_c·cos a (z[1:])
        self.z = z = np.empty((3, h_n, m))
        self.u, self.jac, self.z0, self.z1, self.z2 = z[:2], z[1:], z[0], z[1], z[2]
        self.r = r = np.empty((2, h_n, m))
        self.r0, self.r1 = r[0], r[1]
        self.rm = rm = np.empty((2, h_n, m))
        self.rm0, self.rm1 = rm[0], rm[1]
        self.m2 = np.empty((h_n, m))
        self.l01, self.l12, self.mxy, self.mx, self.my = work[:2], work[1:3], work[3:], work[3], work[4]
        self.t2 = np.empty((2, h_n, m))
        self.t1 = np.empty((h_n, m))
        # lhs[0] = w·k (k = Λ·∂e/∂δφ), lhs[1] = w·m (m = Λ·e)
        self.lhs = lhs = np.empty((2, 2, h_n, m))
        self.k, self.lhs1 = lhs[0], lhs[1]
        self.V = V = np.empty((3, h_n, m))
        self.V0, self.V12 = V[0], V[1:]
        self.q = np.empty((h_n, m))
        self.QV = np.empty((3, h_n, m))
        self.d = self.dT = None
        self.ns = self.rows = None

    def fits(self, ns):
        """Each fit's views over its own ``ns`` pairs (made once per ``ns``)."""
        if self.ns != ns:
            w, work, lhs, jac, QV, V = self.rm0, self.work, self.lhs, self.jac, self.QV, self.V
            self.rows = [(w[h, :n], work[:, h, :n], lhs[:, :, h, :n], jac[None, :, h, :n],
                          lhs[0, :, h, :n], QV[:, None, h, :n], V[None, :, h, :n])
                         for h, n in enumerate(ns)]
            self.ns = list(ns)
        return self.rows


def _biweights(pxy, rc, tc, dphi, d, work, c, z=None, ws=None):
    """Element-wise part of a Gauss–Newton step for each row (a fit) of (fits × pairs) arrays, at
    δφ = ``dphi`` (a column) and C − T = ``d`` (rows): (biweights, squared Mahalanobis residuals).
    Pair residual e = P − r_c·u(a) − d, a = θ_c + δφ; ``pxy`` (2, fits, pairs): P's x and y.

    ``work`` (5, fits, pairs): the pairs' information (l00, l01, l11, as ``_information`` gives
    it), then the Mahalanobis residual vectors (mx, my), written here; r_c·cos a, r_c·sin a are
    written into the first two rows of ``ws.z`` (``_Step`` of these arrays, made here when None;
    the third row is the caller's), and both results are views of ``ws``'s arrays. Each value as
    the plain expressions of one pair give it — the x and y rows side by side in one call each, the
    temporaries reused: this runs at every step of every fit."""
    if ws is None:
        ws = _Step(pxy, rc, tc, work)
    if ws.d is not d:
        ws.d, ws.dT = d, d.T[:, :, None]
    # (numpy's calls with their outputs in place of the operators' and of ``out=``: the same
    # products, each call a little cheaper)
    mul = np.multiply
    a = np.add(tc, dphi, ws.a)
    u = ws.u
    np.cos(a, ws.z0)
    np.sin(a, ws.z1)
    mul(u, ws.rc2, u)
    r = np.subtract(pxy, u, ws.r)
    np.subtract(r, ws.dT, r)
    m = ws.mxy
    mul(ws.l01, ws.r0, m)  # l00·rx, l01·rx
    np.add(m, mul(ws.l12, ws.r1, ws.t2), m)  # + l01·ry, l11·ry: mx, my
    mul(r, m, ws.rm)
    m2 = np.add(ws.rm0, ws.rm1, ws.m2)
    # Tukey's biweight (1 − u²)² where u² < 1, else 0: 1 − u² > 0 exactly where u² < 1 (and fmax
    # takes a NaN, which fails u² < 1, to 0 as well)
    w = mul(m2, 1.0 / (c * c), ws.rm0)
    np.subtract(1.0, w, w)
    np.fmax(w, 0.0, w)
    np.square(w, w)
    return w, m2


_add_reduce = np.add.reduce


def _gauss_newton_many(pxy, rc, tc, dphi, d, work, c, ns, run, newton=False, ws=None):
    """One biweighted Gauss–Newton step of (δφ, C − T) for each fit (row) that ``run`` marks: per
    fit (normal matrix N as nested lists, right side g, weights over its own pairs), else None.
    ∂e/∂δφ = r_c·(sin a, −cos a), ∂e/∂d = −I; each fit's sums over its own ``ns`` pairs.

    ``work`` (5, fits, pairs): the pairs' information (l00, l01, l11, as ``_information`` gives
    it), then room for the step's Mahalanobis residuals (``_biweights``). Each fit's nine dot
    products are taken in two ``np.vecdot`` calls, which take each row's product as ``np.dot``
    does (the same BLAS ddot): the same sums, bit for bit, as nine ``np.dot`` calls. ``ws``: the
    ``_Step`` of these arrays (made here when None); the weights returned are views of its arrays,
    which the next step overwrites.

    ``newton``: each fit's step also with Newton's matrix H of the biweighted objective
    ½ Σ ρ(s), s = eᵀΛe, ρ' = w: H = N + Σ 2·w'(s)·v·vᵀ, v = Jᵀ·Λe, w'(s) = −2·√w / c² — the
    weights' own change with the pose, which reweighting alone (N) leaves to the next step, so
    that a pair the fit is pushing out leaves in one or two steps rather than ten (the fixed
    point, Σ w·Jᵀ·Λe = 0, is the same). Returned as a fourth item (None without ``newton``)."""
    if ws is None:
        ws = _Step(pxy, rc, tc, work)
    w, _m2 = _biweights(pxy, rc, tc, dphi, d, work, c, ws=ws)
    jac0, jac1 = ws.z1, ws.z2
    mul, add = np.multiply, np.add
    np.negative(ws.z0, jac1)
    k = ws.k
    mul(ws.l01, jac0, k)  # l00·jx, l01·jx
    add(k, mul(ws.l12, jac1, ws.t2), k)  # + l01·jy, l11·jy: kx, ky
    mul(k, w, k)
    mul(w, ws.mxy, ws.lhs1)
    vecdot, reduce = np.vecdot, _add_reduce
    if newton:
        # v = (m·j, −mx, −my) per pair, m = Λe; V holds (m·j, mx, my) and QV its q = 2·w' multiple
        V0 = ws.V0
        mul(ws.mx, jac0, V0)
        add(V0, mul(ws.my, jac1, ws.t1), V0)
        np.copyto(ws.V12, ws.mxy)
        q = np.sqrt(w, ws.q)
        mul(q, -4.0 / (c * c), q)
        mul(ws.V, q, ws.QV)
    out = []
    for h, (wh, work_h, lhs_h, jac_h, k_h, qv_h, v_h) in enumerate(ws.fits(ns)):
        if not run[h]:
            out.append(None)
            continue
        # w·l00, w·l01, w·l11, w·mx, w·my
        (n11, n12, n22, g1, g2) = vecdot(wh, work_h).tolist()
        # (w·kx)·jx, (w·ky)·jy; (w·mx)·jx, (w·my)·jy
        (kjx, kjy), (mjx, mjy) = vecdot(lhs_h, jac_h).tolist()
        s_kx, s_ky = reduce(k_h, axis=1).tolist()  # Σ w·kx, Σ w·ky
        n01, n02 = -s_kx, -s_ky
        H = None
        if newton:
            (e00, e01, e02), (_e10, e11, e12), (_e20, _e21, e22) = vecdot(qv_h, v_h).tolist()
            # (the signs: v's last two entries are −mx, −my)
            H = [[kjx + kjy + e00, n01 - e01, n02 - e02], [n01 - e01, n11 + e11, n12 + e12],
                 [n02 - e02, n12 + e12, n22 + e22]]
        out.append(([[kjx + kjy, n01, n02], [n01, n11, n12], [n02, n12, n22]],
                    [-(mjx + mjy), g1, g2], wh, H))
    return out


def _newton_step(H, g):
    """``_solve3`` with Newton's matrix H, or None where H is not positive definite (a pair's
    falling weight outweighs what the rest hold: the reweighting step then)."""
    (a, b, c), (_, e, f), (_, _, i) = H
    if not (a > 0.0 and a * e - b * b > 0.0
            and a * (e * i - f * f) + b * (c * f - b * i) + c * (b * f - c * e) > 0.0):
        return None
    return _solve3(H, g)


def _solve3(N, g):
    """x with N·x = g for a symmetric 3×3 N (nested lists), by Cramer's rule; None when singular."""
    (a, b, c), (_, e, f), (_, _, i) = N
    c00, c01, c02 = e * i - f * f, c * f - b * i, b * f - c * e
    det = a * c00 + b * c01 + c * c02
    if not math.isfinite(det) or abs(det) < 1e-300:
        return None
    c11, c12, c22 = a * i - c * c, b * c - a * f, a * e - b * b
    inv = ((c00, c01, c02), (c01, c11, c12), (c02, c12, c22))
    g0, g1, g2 = g
    return [(c00 * g0 + c01 * g1 + c02 * g2) / det, (c01 * g0 + c11 * g1 + c12 * g2) / det,
            (c02 * g0 + c12 * g1 + c22 * g2) / det], inv, det


def _fit_pairs(sc, phi, ic, it, cfg, prior=None, settle=False):
    """The joint fit over given pairs of the current features turned by φ (with the absolute
    ``prior`` (φ₀, σ₀) when given; a screening fit unless ``settle``): (fitted φ, fit, pairs) or
    None."""
    return _fit_jobs(sc, [(phi, ic, it, None)], cfg, prior, settle)[0]


def _fit_jobs(sc, jobs, cfg, prior=None, settle=False, warm=None, tol=None):
    """``_fit_pairs`` of several (φ, ic, it, matching's dropped pairs or None) at once (``_fit_many``):
    [(fitted φ, fit, pairs) or None], in order."""
    rel = [None if prior is None else (wrap180(prior[0] - phi), prior[1]) for phi, *_ in jobs]
    if sc.terms is None:
        sc.terms = _fit_terms(sc.ft, sc.fc, cfg)
    fits = _fit_many(sc.ft, sc.fc, [(ic, it, phi, r) for (phi, ic, it, _d), r in zip(jobs, rel)],
                     cfg, settle, warm, tol, sc.terms)
    out = []
    for (phi, ic, it, drop), fit in zip(jobs, fits):
        if fit is not None and drop is not None:
            fit["dropped"] = drop  # the pairs matching's consensus check set aside
        out.append(None if fit is None else ((phi + fit["dphi_deg"]) % 360.0, fit, (ic, it)))
    return out


def _matched(sc, phi, cfg, guide_mm=None):
    """A ``_fit_jobs`` job: the current features turned by φ matched (guided by C − T =
    ``guide_mm`` when given)."""
    (ic, it), drop = match(turn_features(sc.cur, phi), sc.tgt, cfg, guide_mm=guide_mm, dropped=True,
                           alike=_alike(sc, cfg))
    return phi, ic, it, drop


def _fit_at(sc, phi, cfg, guide_mm=None, prior=None, settle=False, warm=False):
    """Match the current features turned by φ (guided by C − T = ``guide_mm`` when given), fit
    (``warm``: from φ and ``guide_mm``, ``_fit_many``): (fitted φ, fit, pairs) or None."""
    return _fit_jobs(sc, [_matched(sc, phi, cfg, guide_mm)], cfg, prior, settle,
                     [guide_mm] if warm else None)[0]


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


class _Sonar(NamedTuple):
    """A scan's sonar echoes (``_sonar_points``): its ranges, has-echo mask, echo count, the
    echoes' x and y in its own frame (mm) as rows (1, m), the ranges with 1 where no echo."""
    r: np.ndarray
    ok: np.ndarray
    n_ok: int
    x: np.ndarray
    y: np.ndarray
    r_safe: np.ndarray


def _sonar_points(scan):
    """The scan's sonar echoes (a ``_Sonar``), or None. (The same x and y as ``ranges.echoes``'
    points, each taken as a row: no copy of a column, and none picked out where every bin has its
    echo.)"""
    got = ranges.profile(scan)
    if got is None:
        return None
    r, ok, cos_th, sin_th = got
    n_ok = int(np.count_nonzero(ok))
    x, y = np.multiply(r, cos_th), np.multiply(r, sin_th)
    if n_ok < len(r):
        x, y = x[ok], y[ok]
    return _Sonar(r, ok, n_ok, x[None, :], y[None, :], np.where(ok, r, 1.0))


def _echoes_moved(src, ds, into_current, c, s_, qx=None, qy=None, dx=None, dy=None):
    """``src``'s echoes (``_sonar_points``) moved by each pose (φ_h, C − T = d_h, ``ds`` (H, 2)),
    ``c``/``s_`` the poses' cos φ and sin φ as a column: their points (x, y) in the other place's
    frame, (H, m) each — into ``qx``/``qy`` when given. ``dx``, ``dy``: d's columns (or, with
    ``c`` and ``s_``, numbers for one pose), when taken already."""
    px, py = src.x, src.y
    if dx is None:
        dx, dy = ds[:, :1], ds[:, 1:]
    if into_current:  # target points into the current frame: subtract d, turn by −φ
        x, y = px - dx, py - dy
        qx = np.add(c * x, s_ * y, out=qx)
        qy = np.subtract(c * y, s_ * x, out=qy)
    else:  # current points into the target frame: turn by φ, add d
        qx = np.add(c * px - s_ * py, dx, out=qx)
        qy = np.add(s_ * px + c * py, dy, out=qy)
    return qx, qy


def _echoes_agree(qx, qy, n, offset, ok_d, r_safe, tol):
    """Which bins of a profile of ``n`` bins the moved echoes (``qx``, ``qy``, (H, m)) predict
    within ``tol`` in log range (the nearest per bin: occlusion), each pose's bins at ``offset``
    (an (H, m) or (H, 1) flat offset into the (H, width) answer, width = len(ok_d)); ``ok_d`` and
    ``r_safe``: the bins' has-echo mask and ranges (1 where none), (width,). → (H, width) booleans."""
    h, width = len(qx), len(ok_d)
    k = (np.arctan2(qy, qx) * (n / (2.0 * math.pi))).round().astype(np.int64) % n
    pred = np.empty(h * width)
    pred.fill(np.inf)
    np.minimum.at(pred, (k + offset).ravel(), np.hypot(qx, qy).ravel())
    pred = pred.reshape(h, width)
    m = ok_d[None, :] & np.isfinite(pred)
    # (the caller ignores divide and invalid: a point at the scanner predicts a range of 0)
    return m & (np.abs(np.log(np.where(m, pred, 1.0) / r_safe)) < tol)


def _moved_agreement(src, dst, phis_deg, ds_mm, into_current, tol):
    """For each pose (φ_h, C − T = d_h): the share of ``dst``'s echoes that ``src``'s echoes, moved
    by the pose and seen from ``dst``'s place (the nearest per bin: occlusion), predict within
    ``tol`` in log range. All poses at once: an (H,) array."""
    r_d, ok_d, n_ok, _x, _y, r_safe = dst
    h = len(phis_deg)
    if not n_ok or h == 0:
        return np.zeros(h)
    t = np.radians(np.asarray(phis_deg, float))[:, None]
    qx, qy = _echoes_moved(src, np.asarray(ds_mm, float), into_current, np.cos(t), np.sin(t))
    n = len(r_d)
    agree = _echoes_agree(qx, qy, n, n * np.arange(h)[:, None], ok_d, r_safe, tol)
    return agree.sum(axis=1) / float(n_ok)


class _PoseCheck:
    """(φ, C − T) ↦ how well the two range profiles agree once each is moved into the other's pose
    (parallax included, unlike the profiles' correlation), in [0, 1]: the mean of both ways.

    Where both profiles have echoes and as many bins, both ways are taken in one pass: the
    target's echoes moved into the current place and the current's into the target place side by
    side, each way's bins a block of one row per pose (the current's, then the target's), so that
    each figure is the one that way gives alone (``_moved_agreement``)."""

    def __init__(self, t, c, tol):
        self.t, self.c, self.tol = t, c, tol
        self.both = t.n_ok > 0 and c.n_ok > 0 and len(t.r) == len(c.r)
        if self.both:  # the two profiles' bins side by side: the current's, then the target's
            self.ok_d = np.concatenate((c.ok, t.ok))
            self.r_safe = np.concatenate((c.r_safe, t.r_safe))

    def many(self, phis, ds):
        """The agreement of several poses at once (an array); a pose without a translation: 0."""
        ok = [k for k, d in enumerate(ds) if d is not None]
        out = np.zeros(len(phis))
        if ok:
            ph = [phis[k] for k in ok]
            dd = np.array([ds[k] for k in ok], float).reshape(len(ok), 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                out[ok] = (self._both(ph, dd) if self.both else
                           0.5 * (_moved_agreement(self.t, self.c, ph, dd, True, self.tol)
                                  + _moved_agreement(self.c, self.t, ph, dd, False, self.tol)))
        return out

    def _both(self, phis, ds):
        """``many``'s two ways in one pass (see the class)."""
        t, c = self.t, self.c
        h, m_t, n = len(phis), t.x.shape[1], len(t.r)
        rad = np.radians(np.asarray(phis, float))[:, None]
        cos, sin = np.cos(rad), np.sin(rad)
        dx, dy = ds[:, :1], ds[:, 1:]
        if h == 1:  # one pose: its figures as numbers (a column broadcast costs numpy twice)
            cos, sin, dx, dy = float(cos[0, 0]), float(sin[0, 0]), float(dx[0, 0]), float(dy[0, 0])
        qx, qy = np.empty((h, m_t + c.x.shape[1])), np.empty((h, m_t + c.x.shape[1]))
        _echoes_moved(t, ds, True, cos, sin, qx[:, :m_t], qy[:, :m_t], dx, dy)
        _echoes_moved(c, ds, False, cos, sin, qx[:, m_t:], qy[:, m_t:], dx, dy)
        offset = np.empty((h, qx.shape[1]), np.int64)
        offset[:, :m_t] = 2 * n * np.arange(h)[:, None]
        offset[:, m_t:] = offset[:, :1] + n
        agree = _echoes_agree(qx, qy, n, offset, self.ok_d, self.r_safe, self.tol)
        return 0.5 * (agree[:, :n].sum(axis=1) / float(c.n_ok) + agree[:, n:].sum(axis=1) / float(t.n_ok))

    def __call__(self, phi, d):
        return float(self.many([phi], [d])[0])


def _pose_evidence(target_scan, current_scan, cfg):
    """The pose check of two scans with range profiles (``_PoseCheck``), or None without them."""
    t, c = _sonar_points(target_scan), _sonar_points(current_scan)
    if t is None or c is None:
        return None
    return _PoseCheck(t, c, cfg.rot_pose_tol)


def _edges_moved(src, phis_deg, ds_mm, into_current, c, s_):
    """``src``'s edges (with a range) moved by each pose (φ_h, C − T = d_h), ``c``/``s_`` the
    poses' cos φ and sin φ as a column: (their bearings seen from the other place (H, n_src) in
    degrees, the edges kept), or None where ``src`` has no edge with a range."""
    ok = src["r_mm"] > 0
    if not ok.any():
        return None
    th = np.radians(src["theta_deg"][ok])
    r = src["r_mm"][ok]
    x, y = (r * np.cos(th))[None, :], (r * np.sin(th))[None, :]
    d = np.asarray(ds_mm, float).reshape(len(phis_deg), 2)
    if into_current:
        x, y = x - d[:, :1], y - d[:, 1:]
        qx, qy = c * x + s_ * y, c * y - s_ * x
    else:
        qx, qy = c * x - s_ * y + d[:, :1], s_ * x + c * y + d[:, 1:]
    return np.degrees(np.arctan2(qy, qx)), ok


def _edges_hit(th_d, bearing, same, tol_deg):
    """Which of the edges at bearings ``th_d`` (all in [0, 360)) an edge of ``bearing`` (H, n_src)
    of the same sign (``same``, (n_dst, n_src)) predicts within ``tol_deg``: (H, n_dst) booleans.

    The circular gap |(θ_d − b + 180) % 360 − 180| < tol is taken only where it can hold: pairs of
    the same sign whose x = θ_d − b (in (−180, 540): θ_d in [0, 360), b in [−180, 180]) lies
    within tol (plus far more than the formula's rounding) of 0 or 360."""
    pd, ps = same.nonzero()
    x = th_d[pd][None, :] - bearing[:, ps]
    reach = tol_deg + 1e-6
    hh, pp = ((np.abs(x) < reach) | (np.abs(x - 360.0) < reach)).nonzero()
    gap = np.abs((th_d[pd[pp]] - bearing[hh, ps[pp]] + 180.0) % 360.0 - 180.0)
    hit = gap < tol_deg
    got = np.zeros((len(bearing), len(th_d)), bool)
    got[hh[hit], pd[pp[hit]]] = True
    return got


def _edges_predicted(src, dst, phis_deg, ds_mm, into_current, tol_deg, moved=None):
    """For each pose (φ_h, C − T = d_h): the share of ``dst``'s edges that an edge of ``src`` of the
    same sign, moved by the pose (its bearing and range), predicts within ``tol_deg``: an (H,)
    array. Edge positions and signs, not intensities: light does not change them. ``moved``:
    ``_edges_moved`` of ``src`` at these poses, when taken already."""
    n_d, h = len(dst["theta_deg"]), len(phis_deg)
    if n_d == 0 or h == 0:
        return np.zeros(h)
    if moved is None:
        t = np.radians(np.asarray(phis_deg, float))[:, None]
        moved = _edges_moved(src, phis_deg, ds_mm, into_current, np.cos(t), np.sin(t))
    if moved is None:
        return np.zeros(h)
    bearing, ok = moved
    th_d = dst["theta_deg"]
    same = (dst["g"][:, None] > 0) == (src["g"][ok][None, :] > 0)
    if not ((th_d >= 0.0) & (th_d < 360.0)).all():
        gap = np.abs((th_d[None, :, None] - bearing[:, None, :] + 180.0) % 360.0 - 180.0)
        return ((gap < tol_deg) & same[None, :, :]).any(axis=2).sum(axis=1) / float(n_d)
    return _edges_hit(th_d, bearing, same, tol_deg).sum(axis=1) / float(n_d)


def _edge_check(tgt, cur, phis, ds, cfg):
    """(φ, C − T) ↦ the share of edges the other scan's edges predict, the mean of both ways.

    Both ways are taken in one pass where they can be (every bearing in [0, 360), edges with a
    range on both sides): the target's edges moved into the current place and the current's
    into the target place side by side as the columns of one array, each way's sign pairs a block
    of its own, so that each figure is the one that way gives alone (``_edges_predicted``)."""
    tol = cfg.rot_edge_tol_deg
    h = len(phis)
    t = np.radians(np.asarray(phis, float))[:, None]
    c, s_ = np.cos(t), np.sin(t)
    into = _edges_moved(tgt, phis, ds, True, c, s_) if h else None
    back = _edges_moved(cur, phis, ds, False, c, s_) if h else None
    th_c, th_t = cur["theta_deg"], tgt["theta_deg"]
    n_c, n_t = len(th_c), len(th_t)
    if (into is None or back is None or n_c == 0 or n_t == 0
            or not ((th_c >= 0.0) & (th_c < 360.0)).all() or not ((th_t >= 0.0) & (th_t < 360.0)).all()):
        return 0.5 * (_edges_predicted(tgt, cur, phis, ds, True, tol, into)
                      + _edges_predicted(cur, tgt, phis, ds, False, tol, back))
    (b_in, ok_t), (b_back, ok_c) = into, back
    k_t = b_in.shape[1]
    same = np.zeros((n_c + n_t, k_t + b_back.shape[1]), bool)
    np.equal((cur["g"][:, None] > 0), (tgt["g"][ok_t][None, :] > 0), out=same[:n_c, :k_t])
    np.equal((tgt["g"][:, None] > 0), (cur["g"][ok_c][None, :] > 0), out=same[n_c:, k_t:])
    got = _edges_hit(np.concatenate((th_c, th_t)), np.concatenate((b_in, b_back), axis=1), same, tol)
    return 0.5 * (got[:, :n_c].sum(axis=1) / float(n_c) + got[:, n_c:].sum(axis=1) / float(n_t))


def _edge_chance(tgt, cur, cfg):
    """The edge check a pose unrelated to the scans gets by chance: each way, the mean over the
    other scan's edges of the chance that one of the k edges of the same sign (with a range) lands
    within ``rot_edge_tol_deg`` of it at a random bearing, 1 − (1 − 2·tol/360)^k."""
    p = 2.0 * cfg.rot_edge_tol_deg / 360.0

    def one_way(src, dst):
        if len(dst["g"]) == 0:
            return 0.0
        sgn = src["g"][src["r_mm"] > 0] > 0
        k = np.where(dst["g"] > 0, sgn.sum(), (~sgn).sum())
        return float(np.mean(1.0 - (1.0 - p) ** k))

    return 0.5 * (one_way(tgt, cur) + one_way(cur, tgt))


def edges_at(target, current, phi_deg, d_mm, cfg=DEFAULT):
    """The features' word on one pose (φ, C − T = ``d_mm``) found by other evidence (the echoes of
    two scans laid as one, ``homing.joint_pose``): (the share of edges the other scan's edges
    predict at it, the mean of both ways — the pose check's edge part —, and the share a pose
    unrelated to the scans gets by chance), from the two scans' feature arrays."""
    got = _edge_check(target, current, [float(phi_deg)], [np.asarray(d_mm, float)], cfg)
    return float(got[0]), _edge_chance(target, current, cfg)


def _vote_peaks(cfg):
    """How many of the vote's peaks the hypotheses are chosen from."""
    return cfg.rot_max_basins * (cfg.rot_pose_pool if cfg.rot_pose_basins > 0 else 1)


def _strong(peaks, cfg):
    """The vote's strongest peaks (``rot_max_basins``, none below ``rot_basin_min_score``)."""
    return [p for p in peaks[:cfg.rot_max_basins] if p.score >= cfg.rot_basin_min_score]


def _hypotheses(sc, cfg, prior, peaks=None):
    """Stage 1: the poses worth fitting — the vote's strongest peaks; for weak scenes, where the
    true pose can rank below the strongest few by votes, the ``rot_pose_basins`` other peaks whose
    pose the range profiles and the edges confirm best (``_checks``); with a prior, φ₀ itself
    (matched both by matching's own vote and guided by the nearest peak's translation: a weak
    peak's can be a wrong cell)."""
    peaks = _vote(sc.tgt, sc.cur, cfg, _vote_peaks(cfg)) if peaks is None else peaks
    strong = _strong(peaks, cfg)
    extra = []
    if strong and cfg.rot_pose_basins > 0:
        rest = [p for p in peaks[cfg.rot_max_basins:] if p.d is not None
                and all(abs(wrap180(p.phi - q.phi)) >= cfg.rot_peak_sep_deg for q in strong)]
        pose, edges = _checks(sc, [p.phi for p in rest], [p.d for p in rest], cfg)
        scores = cfg.rot_pose_weight * pose + cfg.rot_edge_weight * edges
        extra = [rest[k] for k in np.argsort(-scores, kind="stable")[:cfg.rot_pose_basins]]
    hyps = strong + extra
    if prior is not None:
        near = min(peaks, key=lambda p: abs(wrap180(p.phi - prior[0])), default=None)
        hyps = ([_Peak(prior[0], 0.0, None, None)]
                + ([_Peak(prior[0], 0.0, near.d, None)] if near is not None else []) + hyps)
    return hyps


def _first_fits(sc, hyps, cfg, tol=None):
    """Each hypothesis's first (screening) fit, from its voters, else matched at its φ: [(fitted φ,
    fit, pairs) or None], in order (each fit its own whatever is fitted beside it); ``tol``: the
    screening fits' tolerance (``rot_screen_tol_rad`` when None)."""
    jobs = [(h.phi, h.voters[0], h.voters[1], None)
            if h.voters is not None and len(h.voters[0]) >= 2 else _matched(sc, h.phi, cfg, h.d)
            for h in hyps]
    return _fit_jobs(sc, jobs, cfg, tol=tol) if jobs else []


def _strong_first(votes, cfg):
    """The vote's ``rot_max_basins`` + 1 strongest peaks, the strong ones' windows read together,
    the others' only if asked for (the same figures whichever are read together, ``_Votes.peaks``)."""
    top = votes.peaks(cfg.rot_max_basins + 1)
    return votes.peaks(cfg.rot_max_basins + 1, groups=max(1, len(_strong(top, cfg))))


def _decisive(sc, peaks, cfg, tol=None, reused=True):
    """A scene whose strongest vote peaks already tell: (``Rotation``, the strong peaks' first
    fits). The vote's strongest peaks (``_strong``) are fitted first; where the chosen one holds
    ``rot_decisive_pairs`` consistent pairs or more with a pose check (the edge check, without
    range profiles) of ``rot_decisive_pose`` or more, leads every distinct one of them by
    ``rot_decisive_margin`` and every other peak of the vote has less than
    ``rot_decisive_score`` of its votes, no weaker pose could come near it: its final fit is the
    answer, without the weaker peaks' fits, the refining round or the range profiles' check
    (``estimate``). Otherwise (None, the fits): the whole estimate, those fits reused.

    ``reused`` false: the caller drops the fits where this does not answer (a coarse attempt),
    so where it cannot answer — a weaker peak at ``rot_decisive_score`` or more, or every strong
    peak with fewer voters than ``rot_decisive_pairs`` (a fit's support, a sum of biweights of at
    most 1 over its voters, cannot reach the bar) — nothing is fitted: (None, None)."""
    strong = _strong(peaks, cfg)
    if not reused and (cfg.rot_decisive_pairs <= 0 or not strong
                       or any(p.score >= cfg.rot_decisive_score for p in peaks[len(strong):])
                       or all(p.voters is not None and 2 <= len(p.voters[0]) < cfg.rot_decisive_pairs
                              for p in strong)):
        return None, None
    first = _first_fits(sc, strong, cfg, tol)
    if cfg.rot_decisive_pairs <= 0 or not any(f is not None for f in first):
        return None, first
    if any(p.score >= cfg.rot_decisive_score for p in peaks[len(strong):]):
        return None, first
    fits = []
    for got in first:
        if got is not None:
            _merge(fits, got, cfg)
    # (with range profiles the pose check alone: the edge check weighs nothing there)
    choice = _choose(sc, fits, cfg, edges=False)
    chosen, _alt, figures = choice
    check = figures["pose_agreement"] if sc.pose is not None else figures["edges_agreement"]
    if (chosen[1]["support"] < cfg.rot_decisive_pairs or check < cfg.rot_decisive_pose
            or figures["evidence"] - figures["alternative_evidence"] < cfg.rot_decisive_margin):
        return None, first
    rot = _decide(sc, fits, cfg, None, len(strong), warm=True, edges=False, choice=choice)
    if not rot.fixed or rot.support < cfg.rot_decisive_pairs:
        return None, first
    return rot, first


def _fit_hypotheses(sc, hyps, cfg, first=None):
    """Stage 2: each hypothesis fitted (from its voters, else matched at its φ), then the best
    ``rot_refine`` matched again at their fitted pose — guided by its C − T, as matching's own
    vote can flip to another cell when φ moves a little — and fitted again (``rot_rounds`` − 1
    times); a round that ends worse than the one before does not replace it."""
    first = first or []  # the first hypotheses' fits, made already (``_first_fits``)
    fits = []
    for got in first + _first_fits(sc, hyps[len(first):], cfg):
        if got is not None:
            _merge(fits, got, cfg)
    for _ in range(cfg.rot_rounds - 1):
        fits.sort(key=lambda f: -f[1]["support"])
        jobs = [_matched(sc, phi, cfg, fit["d_mm"]) for phi, fit, _pairs in fits[:cfg.rot_refine]]
        for got in _fit_jobs(sc, jobs, cfg):
            if got is not None:
                _merge(fits, got, cfg)
    return fits


def _within_prior(sc, fits, cfg, prior):
    """The fits within the prior's reach (3σ₀ plus a vote step), fitted again with the prior
    joining the fit (the pairs the scans alone found); the others are dropped."""
    reach = 3.0 * prior[1] + cfg.rot_hough_step_deg
    jobs = [_matched(sc, phi, cfg, fit["d_mm"]) for phi, fit, _pairs in fits
            if abs(wrap180(phi - prior[0])) <= reach]
    out = []
    for got in _fit_jobs(sc, jobs, cfg, prior):
        if got is not None:
            _merge(out, got, cfg)
    return out


def _checks(sc, phis, ds, cfg):
    """The pose check (zeros without range profiles) and the edge check of several poses."""
    pose = sc.pose.many(phis, ds) if sc.pose is not None else np.zeros(len(phis))
    return pose, _edge_check(sc.tgt, sc.cur, phis, ds, cfg)


def _fit_checks(sc, fits, cfg, edges=True):
    """``_checks`` of the fits' poses, each fit's taken once per estimate (``_Scans.checked``): a
    pose's checks are its own whatever others are checked beside it. ``edges`` false (the scans
    carry range profiles): the pose check alone, the edge check of a fit left for when it is
    asked for (its figures are None)."""
    known = {id(f): k for k, (f, _p, _e) in enumerate(sc.checked)}
    new = [f for f in fits if id(f) not in known]
    if new:
        pose = (sc.pose.many([f[0] for f in new], [f[1]["d_mm"] for f in new])
                if sc.pose is not None else np.zeros(len(new)))
        for f, p in zip(new, pose.tolist()):
            known[id(f)] = len(sc.checked)
            sc.checked.append((f, p, None))
    lack = [f for f in fits if sc.checked[known[id(f)]][2] is None] if edges else []
    if lack:
        got = _edge_check(sc.tgt, sc.cur, [f[0] for f in lack], [f[1]["d_mm"] for f in lack], cfg)
        for f, e in zip(lack, got.tolist()):
            k = known[id(f)]
            sc.checked[k] = sc.checked[k][:2] + (e,)
    rows = [sc.checked[known[id(f)]] for f in fits]
    return (np.array([p for _f, p, _e in rows], float),
            np.array([np.nan if e is None else e for _f, _p, e in rows], float))


def _choose(sc, fits, cfg, edges=True):
    """Stage 3: (chosen fit, best distinct alternative or None, the choice's figures).

    Each fit's evidence is its support (consistent pairs, sum of biweights) plus
    ``rot_pose_weight`` × its pose check (where the scans carry range profiles: the share of
    echoes the other profile predicts once moved into the pose) — or, where they carry none,
    ``rot_edge_weight`` × its edge check (the share of edges the other scan's edges predict).
    Neither check reads an intensity, so light does not change them, and three or four landmarks
    matched by chance do not move the rest of the room into place. The strongest leads; the best
    distinct fit (farther than ``rot_distinct_deg``) is its alternative, and the difference of
    their evidence is the margin ``_result`` asks for. A fit near the chosen one (within
    ``rot_distinct_deg``) whose evidence comes within ``rot_margin`` of it is another fixed point
    of other pairs about as well supported: their distance (``near_spread_deg``) joins σ_φ.

    ``edges`` false, where the scans carry range profiles (the edge check weighs nothing then):
    no edge check, and no ``edges_agreement`` among the figures (``_decisive``)."""
    edges_too = edges or sc.pose is None
    pose, edges = _fit_checks(sc, fits, cfg, edges_too)
    # the edge check counts where there is no pose check (rot_edge_weight: the pose check reads
    # the same positions better)
    edge_w = cfg.rot_edge_weight if sc.pose is None else 0.0
    # (with no edge weight nothing is added: the edge check may not have been taken)
    evidence = [f[1]["support"] + cfg.rot_pose_weight * float(p)
                + (edge_w * float(e) if edge_w else 0.0) for f, p, e in zip(fits, pose, edges)]
    order = sorted(range(len(fits)), key=lambda k: (-evidence[k], fits[k][1]["chi2"]))
    k0 = order[0]
    k1 = next((k for k in order[1:] if abs(wrap180(fits[k][0] - fits[k0][0])) > cfg.rot_distinct_deg),
              None)
    # a fit near the chosen one (within rot_distinct_deg: another set of pairs, another fixed
    # point) that is not clearly behind it: φ is known no better than the two agree
    near = [abs(wrap180(fits[k][0] - fits[k0][0])) for k in order[1:]
            if abs(wrap180(fits[k][0] - fits[k0][0])) <= cfg.rot_distinct_deg
            and evidence[k] > evidence[k0] - cfg.rot_margin]
    figures = {"evidence": evidence[k0], "alternative_evidence": evidence[k1] if k1 is not None else 0.0,
               "near_spread_deg": max(near, default=0.0)}
    if edges_too:
        figures["edges_agreement"] = float(edges[k0])
        figures["alternative_edges_agreement"] = float(edges[k1]) if k1 is not None else None
    if sc.pose is not None:
        figures["pose_agreement"] = float(pose[k0])
        figures["alternative_pose_agreement"] = float(pose[k1]) if k1 is not None else None
    return fits[k0], (fits[k1] if k1 is not None else None), figures


def candidates(target, current, cfg=DEFAULT, target_scan=None, current_scan=None):
    """Every fitted hypothesis of ``estimate`` before the choice: [(φ, support, pose check (0
    without range profiles), edge check, from the range profiles)] — what the choice weighs
    (``tools/rotation_choice.py`` replays it with other constants). The fits of the poses the range
    profiles propose (``_range_hypotheses``; ``estimate`` adds them only when the features' alone
    do not fix φ) come last, marked True."""
    sc = _Scans(target, current, *_both_inputs(target, current, cfg),
                _pose_evidence(target_scan, current_scan, cfg))
    hyps = _hypotheses(sc, cfg, None)
    fits = _fit_hypotheses(sc, hyps, cfg) if hyps else []
    alone = list(fits)
    if sc.pose is not None and cfg.rot_range_poses > 0:
        reg = ranges.register(target_scan, current_scan, cfg)
        for got in _fit_hypotheses(sc, _range_hypotheses(reg, cfg), cfg):
            _merge(fits, got, cfg)
    if not fits:
        return []
    mine = {id(f) for f in alone}
    pose, edges = _checks(sc, [f[0] for f in fits], [f[1]["d_mm"] for f in fits], cfg)
    out = [(f[0], f[1]["support"], float(p), float(e), id(f) not in mine)
           for f, p, e in zip(fits, pose, edges)]
    # a feature fit that a range fit replaced (within rot_merge_deg, more support) stays one of
    # the features' too
    return out + [(f[0], f[1]["support"], float(p), float(e), False) for f, (p, e) in
                  zip(alone, zip(*_checks(sc, [f[0] for f in alone], [f[1]["d_mm"] for f in alone], cfg)))
                  if id(f) not in {id(g) for g in fits}] if alone else out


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
    sc = _Scans(target, current, *_both_inputs(target, current, cfg),
                _pose_evidence(target_scan, current_scan, cfg))
    peaks, first = None, None
    if prior is None:
        votes = _Votes.count(target, current, cfg, whole=False, alike=_alike(sc, cfg))
        if votes is not None:
            # first on the coarse vote, its strong peaks' screening fits stopped early
            # (``rot_vote_coarse_stride``, ``rot_decisive_screen_tol_rad``); where that does not
            # answer, on the whole vote as it always was
            whole = votes.coarse()
            again = not whole or cfg.rot_decisive_screen_tol_rad != cfg.rot_screen_tol_rad
            rot, first = _decisive(sc, _strong_first(votes, cfg), cfg,
                                   cfg.rot_decisive_screen_tol_rad, reused=not again)
            if rot is not None:
                return _decisive_laid(sc, rot, cfg, target_scan, current_scan)
            if not whole:
                votes.complete()
            if again:
                rot, first = _decisive(sc, _strong_first(votes, cfg), cfg)
                if rot is not None:
                    return _decisive_laid(sc, rot, cfg, target_scan, current_scan)
        peaks = votes.peaks(_vote_peaks(cfg), groups=cfg.rot_max_basins) if votes is not None else []
    hyps = _hypotheses(sc, cfg, prior, peaks)
    none = unfixed("no feature of the current scan matches any of the target's (edge sign,"
                   " gradient, intensities)")
    if not hyps and (prior is not None or sc.pose is None or cfg.rot_range_poses <= 0):
        return none
    fits = _fit_hypotheses(sc, hyps, cfg, first) if hyps else []
    if prior is not None:
        fits = _within_prior(sc, fits, cfg, prior)
        if not fits or max(f[1]["support"] for f in fits) < cfg.rot_min_pairs:
            # the scans alone cannot fix a turn within the prior's reach: the prior stands, and
            # matching at φ₀ decides the pairs
            return given(*prior)
    # (no feature alike at all: the range profiles may still fix the pose, below)
    rot = _decide(sc, fits, cfg, prior, len(hyps)) if hyps else none
    if prior is not None or sc.pose is None or cfg.rot_range_poses <= 0:
        return _near_check(sc, rot, cfg, target_scan, current_scan, prior)
    # the range profiles' registration: where the features fix no φ, or fix it on fewer than
    # rot_few_pairs, every φ (its strongest poses are fitted too); else a check of the chosen pose,
    # the φ within rot_distinct_deg of it (the pose it finds there is fitted too: where it is about
    # as well supported, φ is known no better than the two agree, ``_choose``)
    full = not rot.fixed or rot.support < cfg.rot_few_pairs
    reg = ranges.register(target_scan, current_scan, cfg,
                          near_deg=None if full else (rot.phi_deg, cfg.rot_distinct_deg))
    more = _range_hypotheses(reg, cfg, near=not full)
    before = [id(f) for f in fits]
    for got in _fit_hypotheses(sc, more, cfg):
        _merge(fits, got, cfg)
    if [id(f) for f in fits] != before:  # a fit the features' did not hold
        rot = _decide(sc, fits, cfg, prior, len(hyps) + len(more))
    if rot.fixed and rot.support < cfg.rot_few_pairs and reg is not None:
        # so few pairs leave the fit's residuals (2·support − 3 degrees of freedom) little to say
        # about φ's error; the registration's own φ near it is a second reading, independent of
        # the pairs: their distance joins σ_φ
        spread = _range_spread(reg, rot.phi_deg, cfg)
        if spread is not None:
            rot.evidence["range_spread_deg"] = spread
            rot.sigma_deg = math.hypot(rot.sigma_deg, spread)
    if full and more and cfg.echo_min_inliers > 0:
        made, before = [], _copied(rot)
        rot = _echo_pose(sc, rot, more, fits, cfg, target_scan, current_scan, _next_poses(reg, more, cfg),
                         made=made)
        if not rot.fixed and made:
            rot = _wide_translations(sc, rot, before, more, fits, made[0], cfg, target_scan, current_scan)
        if rot.fixed and rot.echo is None and rot.translation_mm is not None and cfg.echo_refine_refutes:
            # the features' pose of so few pairs stands: laid from it, do the echoes stay?
            tc, cc = _clouds(sc, target_scan, current_scan, cfg)
            if tc is not None and cc is not None:
                got = echofit.fit(tc, cc, rot.phi_deg, rot.translation_mm, cfg)
                followed = _echoes_follow(sc, rot, got, cfg, tc, cc)
                if followed is not None:
                    rot = followed
                elif not _echoes_leave(rot, got, cfg) and not _echoes_prefer(rot, got, cfg):
                    _echo_reading(rot, got, cfg, tc, cc)
    elif (rot.fixed and cfg.echo_min_inliers > 0 and (rot.support < cfg.echo_refine_pairs or (
            cfg.echo_refine_all and rot.support < cfg.rot_decisive_pairs))):
        # (a pose of rot_decisive_pairs or more: the features' position errs by little there —
        # on the development rooms none over 40 mm with or without the echoes —, and the
        # shortcut, ``_decisive``, has answered most of them already)
        rot = _echo_refined(sc, rot, cfg, target_scan, current_scan)
    elif rot.fixed:
        rot = _decisive_laid(sc, rot, cfg, target_scan, current_scan)
    rot = _near_check(sc, rot, cfg, target_scan, current_scan)
    if not full:
        rot = _echoes_after_refusal(sc, rot, fits, cfg, target_scan, current_scan)
    return rot


def _echoes_after_refusal(sc, rot, fits, cfg, target_scan, current_scan):
    """A features' pose of ``rot_few_pairs`` or more that a later check refused (the echoes laid
    from it refute it, ``_echo_refined``; its turn is loose, ``_loose_turn``; it lays fewer echoes
    than its distance predicts, ``_near_check``) leaves the features fixing no φ, as where they
    fix none: the range profiles' registration over every φ and the echoes' own pose
    (``_echo_pose``, every check of theirs, then the near checks) — the search that runs where
    the features fix none or fewer than ``rot_few_pairs`` pairs, which a pose of more pairs
    skipped. ``rot`` as it is where the features' pose stands, or no refused pose was theirs
    (``chosen_deg`` among the figures), or with ``echo_after_refusal`` off."""
    if (not cfg.echo_after_refusal or rot.fixed or rot.evidence.get("chosen_deg") is None
            or sc.pose is None or cfg.rot_range_poses <= 0 or cfg.echo_min_inliers <= 0):
        return rot
    reg = ranges.register(target_scan, current_scan, cfg)
    more = _range_hypotheses(reg, cfg)
    if not more:
        return rot
    fits = list(fits)
    for got in _fit_hypotheses(sc, more, cfg):
        _merge(fits, got, cfg)
    rot.evidence["echo_after_refusal"] = True
    got = _echo_pose(sc, rot, more, fits, cfg, target_scan, current_scan, _next_poses(reg, more, cfg))
    if not got.fixed:
        return got
    return _near_check(sc, got, cfg, target_scan, current_scan)


def _decisive_laid(sc, rot, cfg, target_scan, current_scan):
    """A pose the features fix on ``rot_decisive_pairs`` or more but fewer than
    ``echo_check_pairs``, checked by the echoes: laid at it as it stands (``echofit.laid``);
    where they lay fewer than ``echo_check_laid``, they are fitted from it and their C − T is a
    second reading (``_echo_reading``), whose disagreement joins σ in robust solving. So many
    pairs fix φ well, but a few of them on one side of the room can hold it a degree off, and the
    position 100 mm off with it, while the fit's σ says a few centimetres: the echoes fitted from
    there move to the truth. (The two clouds are made only for such a pose; the fit only where
    the echoes lay so few.)"""
    if (cfg.echo_check_pairs <= 0 or not rot.fixed or rot.support < cfg.rot_decisive_pairs
            or rot.support >= cfg.echo_check_pairs or rot.translation_mm is None):
        return rot
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return rot
    d = np.asarray(rot.translation_mm, float)
    share = echofit.laid(tc, cc, rot.phi_deg, d, cfg)
    rot.evidence["echo_laid_decisive"] = share
    if share >= cfg.echo_check_laid:
        return rot
    _echo_reading(rot, echofit.fit(tc, cc, rot.phi_deg, d, cfg), cfg, tc, cc)
    return rot


def _near_check(sc, rot, cfg, target_scan, current_scan, prior=None):
    """The fixed pose ``rot`` (fewer than ``rot_decisive_pairs``) refused when it lays fewer of the
    echoes than its own distance predicts: ``echo_near_share`` − ``echo_near_share_per_m`` × l
    (``echofit.laid`` at its φ and C − T, l = |C − T| in metres). Two scans a few hundred
    millimetres apart see nearly the same room, so a pose that says so and lays under half the
    echoes is not the place (a room that repeats along a line, features of things that moved).
    The share is kept among the figures (``echo_laid_at_answer``). Off with the echoes
    (``echo_min_inliers`` 0). An echoes' pose is first asked the edges' near check
    (``_near_edges``)."""
    rot = _near_edges(sc, rot, cfg)
    rot = _loose_turn(rot, cfg, prior)
    rot = _half_turn(sc, rot, cfg, target_scan, current_scan, prior)
    rot = _few_pairs_edges(rot, cfg, target_scan, current_scan)
    rot = _outline_turned(sc, rot, cfg, target_scan, current_scan, prior)
    rot = _near_share(sc, rot, cfg, target_scan, current_scan)
    rot = _near_pairs(rot, cfg, target_scan, current_scan, prior)
    rot = _near_readings(rot, cfg, target_scan, current_scan, prior)
    rot = _outline_light(sc, rot, cfg, target_scan, current_scan, prior)
    rot = _followed_light(sc, rot, cfg, target_scan, current_scan, prior)
    rot = _light_opposite(rot, cfg, target_scan, current_scan, prior)
    rot = _near_contrary(sc, rot, cfg, target_scan, current_scan, prior)
    rot = _far_contrary(sc, rot, cfg, target_scan, current_scan, prior)
    _sector_spread(sc, rot, cfg, target_scan, current_scan)
    _translation_tie(sc, rot, cfg, target_scan, current_scan)
    _translation_probe(sc, rot, cfg, target_scan, current_scan)
    return rot


def _translation_tie(sc, rot, cfg, target_scan, current_scan):
    """An echoes' pose (as ``_sector_spread`` asks) whose turn the range profiles also hold at
    another translation that the echoes, fitted from it, lay at least as well as the pose: the
    ``echo_tie_starts`` best translations at its φ (``ranges.translations``) fitted; the farthest
    distinct one (``echofit.distinct``) laying as many or more joins σ along its direction
    (``EchoFit.disagreement_mm``, the larger where another reading gave one already) — the
    echoes hold the turn but not where along the room's repeat the robot is, as with a tie of
    the registration's own poses (``_tie_spread``). 0 starts: off."""
    if cfg.echo_tie_starts <= 0 or not _echoes_too_few(rot, cfg):
        return
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return
    echo = rot.echo
    got = ranges.translations(target_scan, current_scan, [float(echo.phi_deg)], cfg.echo_tie_starts,
                              cfg.echo_distinct_mm, cfg)
    if not got:
        return
    tie = _farthest_tie(tc, cc, echo, got[0], cfg)
    if tie is None:
        return
    rot.evidence["echo_translation_tie_mm"] = float(math.hypot(*tie))
    _widened(echo, tie)


def _farthest_tie(tc, cc, echo, starts, cfg, same_turn=False):
    """Of the echoes fitted from each translation of ``starts`` at the echoes' pose ``echo``'s
    φ, the difference (mm, (2,)) to the farthest fit distinct from it (``echofit.distinct``)
    that lays as many of them or more — with ``same_turn``, only of fits that end within
    ``rot_distinct_deg`` of its φ —, or None (``_translation_tie``, ``_translation_probe``)."""
    here = np.asarray(echo.d_mm, float)
    tie = None
    for d in starts:
        f = echofit.fit(tc, cc, echo.phi_deg, d, cfg)
        if f is None or f.inliers < echo.inliers or not echofit.distinct(f, echo, cfg):
            continue
        if same_turn and abs(wrap180(f.phi_deg - echo.phi_deg)) > cfg.rot_distinct_deg:
            continue
        diff = np.asarray(f.d_mm, float) - here
        if tie is None or math.hypot(*diff) > math.hypot(*tie):
            tie = diff
    return tie


def _translation_probe(sc, rot, cfg, target_scan, current_scan):
    """An echoes' pose (as ``_sector_spread`` asks) fitted again from translations slid away from
    it, along its C − T and across it, both ways, every ``echo_probe_step_mm`` out to
    ``echo_probe_mm``: the farthest distinct fit at its turn that lays as many of the echoes or
    more joins σ along its direction (``EchoFit.disagreement_mm``, the larger where another
    reading gave one already; ``_farthest_tie``). The fit stops in the basin it starts in, and
    the range profiles' best translations (``_translation_tie``) may hold none of another basin
    along a room that repeats; the echoes then hold the turn and not how far along it the robot
    stands. The figure: ``echo_probe_mm``, that difference's length. 0: off."""
    if (cfg.echo_probe_mm <= 0 or cfg.echo_probe_step_mm <= 0 or not _echoes_too_few(rot, cfg)
            or "echo_evidence" not in rot.evidence):
        return
    pairs = rot.evidence.get("echo_feature_pairs")
    if pairs is None or pairs >= cfg.rot_outline_pairs:
        return
    echo = rot.echo
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return
    here = np.asarray(echo.d_mm, float)
    l_mm = math.hypot(*here)
    along = here / l_mm if l_mm > 0 else np.array([1.0, 0.0])
    across = np.array([-along[1], along[0]])
    steps = np.arange(cfg.echo_probe_step_mm, cfg.echo_probe_mm + 0.5, cfg.echo_probe_step_mm)
    starts = [here + sign * s * u for u in (along, across) for sign in (1.0, -1.0) for s in steps]
    # (fitted only where the start as it stands already lays echo_probe_laid of the pose's share:
    # a basin that lays as many is laid about as well from near it)
    bar = cfg.echo_probe_laid * echo.inliers
    starts = [d for d in starts if echofit.laid(tc, cc, echo.phi_deg, d, cfg) >= bar]
    rot.evidence["echo_probe_starts"] = len(starts)
    tie = _farthest_tie(tc, cc, echo, starts, cfg, same_turn=True)
    if tie is None:
        return
    rot.evidence["echo_probe_mm"] = float(math.hypot(*tie))
    _widened(echo, tie)


def _echoes_too_few(rot, cfg):
    """Is ``rot`` an echoes' pose where the features were too few — ``_echo_pose``'s own, the
    echoes laid from the features' pose followed to their own, or a features' pose of fewer than
    ``echo_refine_pairs`` they refined — whose C − T the echoes alone hold
    (``_sector_spread``, ``_translation_tie``)?"""
    ev = rot.evidence
    return rot.fixed and rot.echo is not None and (
        "echo_evidence" in ev or ev.get("echo_followed_from_deg") is not None
        or rot.support < cfg.echo_refine_pairs)


def _widened(echo, diff):
    """``diff`` (mm, (2,)) as the echoes' pose's disagreement (``EchoFit.disagreement_mm``) where
    it is larger than the one it holds."""
    have = echo.disagreement_mm
    if have is None or math.hypot(*diff) > math.hypot(*np.asarray(have, float)):
        echo.disagreement_mm = diff


def _near_share(sc, rot, cfg, target_scan, current_scan):
    """``_near_check``'s own rule (its docstring): a pose that says near and lays too few of the
    echoes refused."""
    if (cfg.echo_near_share <= 0 or cfg.echo_min_inliers <= 0 or not rot.fixed
            or rot.translation_mm is None or rot.support >= cfg.rot_decisive_pairs):
        return rot
    d = np.asarray(rot.translation_mm, float)
    l_m = math.hypot(*d) / 1000.0
    bar = cfg.echo_near_share - cfg.echo_near_share_per_m * l_m
    if rot.echo is not None and bar > 0:
        # an echoes' pose was fitted to lay them: its share is its fit's best, not a pose's
        # share as it stands
        bar += cfg.echo_near_share_fitted
    if bar <= 0:
        return rot
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return rot
    share = echofit.laid(tc, cc, rot.phi_deg, d, cfg)
    rot.evidence["echo_laid_at_answer"] = share
    if share >= bar:
        return rot
    return _unfixed_near(rot, (
        "the best explanation (%.1f°, %.1f consistent pairs) puts the robot %.0f mm from the place,"
        " yet lays only %.0f %% of the range profiles' echoes onto each other: from so near they"
        " would lay %.0f %% or more (a room that repeats, or features of things that moved)"
        % (rot.phi_deg, rot.support, 1000.0 * l_m, 100 * share, 100 * bar)))


def _sector_spread(sc, rot, cfg, target_scan, current_scan):
    """An echoes' pose where the features were too few — ``_echo_pose``'s own, the echoes laid
    from the features' pose followed to their own, or a features' pose of fewer than
    ``echo_refine_pairs`` they refined (not one of more, whose pairs hold the position) — fitted
    again ``echo_leave_sectors`` times from where it stands, each time without the current echoes
    of one sector of bearing (``echofit.left_out``). Where a fit without one sector lies farther
    from the pose than their combined σ allows (``echofit.conflict``), the echoes of that sector
    alone held the pose there: a box that moved or a person, laid onto what stood before, or the
    one surface that fixes the pose along a direction the rest leave loose — the echoes cannot
    tell which, and the largest such difference joins the pose's σ along its direction
    (``EchoFit.disagreement_mm``, the larger where another reading gave one already). The
    figure: ``echo_sector_mm``, the largest move (mm), conflicting or not. 0: off."""
    n = int(cfg.echo_leave_sectors)
    if n < 2 or not _echoes_too_few(rot, cfg):
        return
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return
    echo = rot.echo
    here = np.asarray(echo.d_mm, float)
    most, spread = 0.0, None
    for _k, part in echofit.left_out(cc, n):
        f = echofit.fit(tc, part, echo.phi_deg, here, cfg)
        if f is None:
            continue
        diff = np.asarray(f.d_mm, float) - here
        size = float(math.hypot(*diff))
        most = max(most, size)
        if (not echofit.conflict(diff, echo.d_cov(cfg) + f.d_cov(cfg), cfg, cfg.echo_sector_sigmas)
                or (spread is not None and size <= math.hypot(*spread))):
            continue
        spread = diff
    rot.evidence["echo_sector_mm"] = most
    if spread is not None:
        _widened(echo, spread)


def _loose_turn(rot, cfg, prior=None):
    """A features' pose (no echoes' pose) of fewer than ``rot_decisive_pairs`` whose σ_φ is
    ``rot_max_sigma_few_deg`` or more refused: so loose a turn — other pairs' fixed points about
    as well supported some degrees away (``near_spread_deg``), the range profiles' φ apart —
    says the few pairs do not agree on one explanation. Not where a ``prior`` turn joined the
    fit: its own σ₀ then holds φ, and the bar was measured without one."""
    if (cfg.rot_max_sigma_few_deg <= 0 or prior is not None or not rot.fixed or rot.echo is not None
            or rot.sigma_deg is None or rot.support >= cfg.rot_decisive_pairs
            or rot.sigma_deg < cfg.rot_max_sigma_few_deg):
        return rot
    return _unfixed_near(rot, (
        "the best explanation (%.1f°, %.1f consistent pairs) fixes the rotation only to ±%.1f°:"
        " so few pairs that do not agree on one turn may be chance matches or things that moved"
        % (rot.phi_deg, rot.support, rot.sigma_deg)))


def _fits_from(tc, cc, phis, got, here, cfg):
    """The echoes laid from each translation of ``got`` (``ranges.translations``' lists, one per
    φ of ``phis``): each fit that converges, distinct from the pose ``here`` and from every one
    before it (``echofit.distinct``), in order (``_half_turn``, ``_outline_turned``)."""
    seen = []
    for phi, ds in zip(phis, got):
        for start in ds:
            f = echofit.fit(tc, cc, phi, start, cfg)
            if (f is None or not echofit.distinct(f, here, cfg)
                    or any(not echofit.distinct(f, g, cfg) for g in seen)):
                continue
            seen.append(f)
            yield f


def _half_turn(sc, rot, cfg, target_scan, current_scan, prior=None):
    """A fixed pose of fewer than ``rot_half_turn_pairs`` consistent pairs that puts the robot
    within ``rot_half_turn_mm`` of the place, asked about the half turn: at φ + 180° and
    ± ``rot_half_turn_span_deg`` the range profiles' ``rot_half_turn_starts`` best translations
    (``ranges.translations``) are laid by the echoes; where one of those poses, distinct from the
    answer, keeps ``rot_min_pairs`` feature pairs of its own (their fit there the same
    explanation, C − T within ``echo_distinct_mm``) and lines up at least as many of the
    features' edges as the answer (``_edge_check``) or keeps at least as many pairs (where the
    answer holds ``rot_min_pairs`` or more: an echoes' pose on no pair is not outnumbered by a
    chance pair or two), the scans
    are explained as well half a turn away and ``rot`` is made unfixed, the reason saying so. A
    room's outline turned by half a turn lays the echoes from near its middle, and the few pairs
    the answer rests on are what chance matches there give; the registration's own poses and the
    vote may hold no pose of the true turn at all. The rival's figures are kept
    (``half_turn_deg``, ``half_turn_pairs``, ``half_turn_edges``). Not where a ``prior`` turn
    holds φ."""
    if (cfg.rot_half_turn_pairs <= 0 or prior is not None or not rot.fixed or sc.pose is None
            or rot.translation_mm is None or rot.support >= cfg.rot_half_turn_pairs):
        return rot
    d = np.asarray(rot.translation_mm, float)
    if math.hypot(*d) >= cfg.rot_half_turn_mm:
        return rot
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return rot
    half = (float(rot.phi_deg) + 180.0) % 360.0
    span = cfg.rot_half_turn_span_deg
    phis = [half - span, half, half + span] if span > 0 else [half]
    got = ranges.translations(target_scan, current_scan, phis, cfg.rot_half_turn_starts,
                              cfg.echo_distinct_mm, cfg)
    if not got:
        return rot
    here = echofit.EchoFit(float(rot.phi_deg), d, None, 0.0)
    edges = float(_edge_check(sc.tgt, sc.cur, [float(rot.phi_deg)], [d], cfg)[0])
    for f in _fits_from(tc, cc, phis, got, here, cfg):
        at = _fit_at(sc, f.phi_deg, cfg, guide_mm=f.d_mm)
        if at is None or at[1]["support"] < cfg.rot_min_pairs or math.hypot(
                *(np.asarray(at[1]["d_mm"], float) - f.d_mm)) > cfg.echo_distinct_mm:
            continue
        other = float(_edge_check(sc.tgt, sc.cur, [f.phi_deg], [f.d_mm], cfg)[0])
        if other < edges and (rot.support < cfg.rot_min_pairs or at[1]["support"] < rot.support):
            continue
        rot.evidence.update(half_turn_deg=f.phi_deg, half_turn_pairs=float(at[1]["support"]),
                            half_turn_edges=other)
        return _unfixed_near(rot, (
            "the best explanation (%.1f°, %.1f consistent pairs) puts the robot %.0f mm from"
            " the place, but half a turn away (%.1f°) the scans are explained as well: %.1f"
            " consistent pairs and %.0f %% of the edges predicted, against %.0f %% (a room's"
            " outline turned fits from near its middle)"
            % (rot.phi_deg, rot.support, math.hypot(*d), f.phi_deg, at[1]["support"],
               100 * other, 100 * edges)))
    return rot


def _features_name_turn(rot, cfg):
    """Does the features' own best explanation, fixed or not (``features_rotation_deg``,
    ``chosen_deg``), lie at the echoes' pose's turn (within ``rot_distinct_deg``)? Two readings
    then name the turn (``_few_pairs_edges``, ``_outline_turned``)."""
    for key in ("features_rotation_deg", "chosen_deg"):
        own = rot.evidence.get(key)
        if own is not None and abs(wrap180(own - rot.phi_deg)) <= cfg.rot_distinct_deg:
            return True
    return False


def _outline_asked(sc, rot, cfg, target_scan, current_scan, prior, turns, followed=False):
    """What the outline's checks (``_outline_turned``, ``_outline_light``) ask of an echoes' own
    pose (``_echo_pose``'s: not followed from the features' pose, not corroborated) of fewer
    than ``rot_outline_pairs`` feature pairs whose turn the features' own best explanation does
    not name (``_features_name_turn``), no ``prior`` holding φ: (both echo clouds, its C − T,
    it as an ``EchoFit``, φ turned by each of ``turns`` degrees, the range profiles'
    ``rot_half_turn_starts`` best translations at each, ``ranges.translations``), or None
    where it is not asked or nothing is to be laid. With ``followed``: of an echoes' pose
    followed from the features' pose of fewer than ``echo_followed_outline_pairs`` pairs
    instead (``_followed_light``)."""
    ev = rot.evidence
    if followed:
        pairs, bar = rot.support, cfg.echo_followed_outline_pairs
        own = ev.get("echo_followed_from_deg") is not None
    else:
        pairs, bar = ev.get("echo_feature_pairs"), cfg.rot_outline_pairs
        own = "echo_evidence" in ev and ev.get("echo_followed_from_deg") is None
    if (bar <= 0 or prior is not None or not rot.fixed or sc.pose is None or rot.echo is None
            or not own or rot.translation_mm is None or ev.get("echo_corroborated")):
        return None
    if pairs is None or pairs >= bar or _features_name_turn(rot, cfg):
        return None
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return None
    d = np.asarray(rot.translation_mm, float)
    here = echofit.EchoFit(float(rot.phi_deg), d, None, 0.0)
    phis = [(float(rot.phi_deg) + turn) % 360.0 for turn in turns]
    got = ranges.translations(target_scan, current_scan, phis, cfg.rot_half_turn_starts,
                              cfg.echo_distinct_mm, cfg)
    if not got:
        return None
    return tc, cc, d, here, phis, got


def _outline_turned(sc, rot, cfg, target_scan, current_scan, prior=None):
    """An echoes' own pose (``_echo_pose``'s: not followed from the features' pose, not
    corroborated by their best explanation) with fewer than ``rot_outline_pairs`` feature pairs
    at it, near or far, asked about the room's outline turned: at φ + 90°, 180° and 270° the
    range profiles' ``rot_half_turn_starts`` best translations (``ranges.translations``) are
    laid by the echoes; where one of those poses, distinct from the answer, lays at least
    ``rot_outline_laid`` times the share of the echoes the answer lays (``echofit.laid``) and
    ``rot_outline_min_laid`` or more, and lines up more of the features' edges than the answer
    (``_edge_check``; a tie names neither), the echoes cannot tell the room from itself turned
    and the edges name the other, so ``rot`` is made unfixed, the reason saying so. A
    rectangle's half turn and a square's quarter turn lay the echoes about as well; a pair or
    two at either are what chance matches give, so unlike ``_half_turn`` the rival needs no
    pair of its own. The rival's figures are kept (``outline_turn_deg``, ``outline_turn_laid``,
    ``outline_turn_edges``, ``outline_edges``). Not where the features' own best explanation
    lies at the same turn (``_features_name_turn``: in a sparse room a right pose's edges can
    line up no better than chance), nor where a ``prior`` turn holds φ; 0 pairs: off."""
    ev = rot.evidence
    asked = _outline_asked(sc, rot, cfg, target_scan, current_scan, prior, (90.0, 180.0, 270.0))
    if asked is None:
        return rot
    tc, cc, d, here, phis, got = asked
    pairs = ev["echo_feature_pairs"]
    laid = echofit.laid(tc, cc, rot.phi_deg, d, cfg)
    edges = float(_edge_check(sc.tgt, sc.cur, [float(rot.phi_deg)], [d], cfg)[0])
    ev["outline_edges"] = edges
    best = None
    for f in _fits_from(tc, cc, phis, got, here, cfg):
        if f.inliers < max(cfg.rot_outline_laid * laid, cfg.rot_outline_min_laid):
            continue
        other = float(_edge_check(sc.tgt, sc.cur, [f.phi_deg], [f.d_mm], cfg)[0])
        if best is None or other > best[0]:
            best = (other, f)
    if best is None or best[0] <= edges:
        return rot
    other, f = best
    ev.update(outline_turn_deg=f.phi_deg, outline_turn_edges=other,
              outline_turn_laid=float(f.inliers))
    if (edges >= cfg.echo_floor_edges * _edge_chance(sc.tgt, sc.cur, cfg)
            and _joint_leads(tc, cc, target_scan, current_scan, here, laid, f, cfg, ev)):
        # (the answer's edges at least as often as chance, as ``_joint_pick`` asks)
        return rot
    return _unfixed_near(rot, (
        "the range profiles' best pose (%.1f°, %.0f %% of the echoes, %.1f consistent feature"
        " pairs) puts the robot %.0f mm from the place, but the room's outline turned by %.0f°"
        " (%.1f°) lays %.0f %% of them too and lines up more of the features' edges (%.0f %%"
        " against %.0f %%): the echoes cannot tell the room from itself turned"
        % (rot.phi_deg, 100 * laid, pairs, math.hypot(*d),
           abs(wrap180(f.phi_deg - rot.phi_deg)), f.phi_deg, 100 * f.inliers, 100 * other,
           100 * edges)))


def _outline_light(sc, rot, cfg, target_scan, current_scan, prior=None, followed=False):
    """An echoes' own pose (as ``_outline_turned`` asks) on fewer than ``rot_outline_pairs``
    feature pairs, asked the line sensors about the room's half turn: at φ + 180° the range
    profiles' ``rot_half_turn_starts`` best translations laid by the echoes (``_fits_from``);
    where one of those poses lays at least ``rot_outline_laid`` times the share the answer lays
    and ``rot_outline_min_laid`` or more, and the two line sensors read it alike
    (``light_at``) by ``rot_outline_light`` or more above the answer and ``echo_light_best``
    or more (the bar of a pose the light takes, ``_light_agrees``), ``rot`` is made unfixed.
    A room laid out alike half a turn about its middle lays the echoes as well both ways and
    lines up the edges of its boxes alike both ways — the edges cannot name the turn there —,
    but walls and boxes of other albedos stand where the place's were under the wrong one. The
    figures: ``outline_light`` (the answer's), ``outline_light_turned`` and
    ``outline_light_deg`` (the best-read rival's). Not where a ``prior`` turn holds φ, nor where
    the features' own best explanation lies at the same turn; 0: off. With ``followed``: asked
    of an echoes' pose followed from a features' pose of few pairs (``_followed_light``)."""
    ev = rot.evidence
    if cfg.rot_outline_light <= 0 or target_scan is None or current_scan is None:
        return rot
    asked = _outline_asked(sc, rot, cfg, target_scan, current_scan, prior, (180.0,), followed)
    if asked is None:
        return rot
    tc, cc, d, here, phis, got = asked
    pairs = rot.support if followed else ev["echo_feature_pairs"]
    laid = echofit.laid(tc, cc, rot.phi_deg, d, cfg)
    light = light_at(target_scan, current_scan, rot.phi_deg, d, cfg)
    ev["outline_light"] = light
    best = None
    for f in _fits_from(tc, cc, phis, got, here, cfg):
        if (f.inliers < max(cfg.rot_outline_laid * laid, cfg.rot_outline_min_laid)
                or abs(wrap180(f.phi_deg - rot.phi_deg)) <= 90.0):
            continue
        other = light_at(target_scan, current_scan, f.phi_deg, f.d_mm, cfg)
        if other is not None and (best is None or other > best[0]):
            best = (other, f)
    if best is None:
        return rot
    other, f = best
    ev.update(outline_light_turned=other, outline_light_deg=f.phi_deg)
    if light is None or other < max(light + cfg.rot_outline_light, cfg.echo_light_best):
        return rot
    return _unfixed_near(rot, (
        "the range profiles' best pose (%.1f°, %.0f %% of the echoes, %.1f consistent feature"
        " pairs) puts the robot %.0f mm from the place, but the room's half turn (%.1f°) lays"
        " %.0f %% of them too and the line sensors read it alike to %.2f against %.2f: the light"
        " names the half turn, not this pose"
        % (rot.phi_deg, 100 * laid, pairs, math.hypot(*d), f.phi_deg, 100 * f.inliers, other,
           light)))


def _followed_light(sc, rot, cfg, target_scan, current_scan, prior=None):
    """``_outline_light`` asked of an echoes' pose followed from the features' pose (their fit
    moved from its turn to the echoes' own, ``echo_followed_from_deg``) where that pose holds
    fewer than ``echo_followed_outline_pairs`` consistent pairs: a pair or two at a turn are
    what chance matches give, so the echoes alone hold the pose as they hold their own, and a
    room laid out alike half a turn about its middle lays them as well both ways while the line
    sensors read the walls of other albedos under the wrong one. The figures as
    ``_outline_light``'s. 0 pairs: off."""
    return _outline_light(sc, rot, cfg, target_scan, current_scan, prior, followed=True)


def _light_opposite(rot, cfg, target_scan, current_scan, prior=None):
    """An echoes' own pose (``_echo_pose``'s) on fewer than ``rot_outline_pairs`` feature pairs
    refused where the two line sensors read what it lays onto each other against each other:
    ``light_at`` under ``echo_light_floor``. A light changed over the room, people or a moved
    box leave most surfaces reading as they did, so at the truth the reading stays positive or
    near nothing; walls of other albedos laid onto each other by a pose of the wrong turn or
    place read opposite. The figure: ``echo_light_at_answer``. Not where a ``prior`` turn holds
    φ; −1 or less: off."""
    ev = rot.evidence
    if (cfg.echo_light_floor <= -1.0 or prior is not None or not rot.fixed or rot.echo is None
            or "echo_evidence" not in ev or rot.translation_mm is None
            or target_scan is None or current_scan is None):
        return rot
    pairs = ev.get("echo_feature_pairs")
    if pairs is None or pairs >= cfg.rot_outline_pairs:
        return rot
    d = np.asarray(rot.translation_mm, float)
    light = light_at(target_scan, current_scan, rot.phi_deg, d, cfg)
    ev["echo_light_at_answer"] = light
    if light is None or light >= cfg.echo_light_floor:
        return rot
    return _unfixed_near(rot, (
        "the range profiles' best pose (%.1f°, %.1f consistent feature pairs) puts the robot"
        " %.0f mm from the place, but the line sensors read what it lays onto each other"
        " against each other (%.2f): walls of other albedos, not the place's"
        % (rot.phi_deg, pairs, math.hypot(*d), light)))


def _few_pairs_edges(rot, cfg, target_scan=None, current_scan=None):
    """An echoes' pose (``_echo_pose``'s: not followed from the features' pose, not corroborated by
    their best explanation) with ``rot_min_pairs`` to ``echo_confirm_pairs`` feature pairs at it
    whose edges predict the other scan's fewer than ``echo_edge_chance`` times as often as chance
    refused, whatever its evidence: that evidence adds ``rot_pose_weight`` × the pose check to the
    pairs, and the pose check reads the same range profiles the echoes laid — a lead built on it
    is the echoes' word twice. A quarter turn of the room's outline lays the echoes and collects a
    pair or two by chance; what stayed in place does not line up there. Not where the features'
    own best explanation, fixed or not (``features_rotation_deg``, ``chosen_deg``), lies at the
    same turn (within ``rot_distinct_deg``): two readings then name the turn, and in a sparse
    room the edges of a right pose can line up no better than chance. Only with
    ``echo_few_pairs_edges``. With ``echo_net_lead_edges``, a pose the net share took
    (``_net_lead``: ``echo_net_lead``) is asked the same whatever its pairs: its lead is the
    echoes' alone, and its pairs at a quarter or half turn are chance matches too. With
    ``echo_few_pairs_light``, a pose of few pairs the line sensors name (``_light_names``) is
    kept: the echoes' φ can lie a degree or two off the truth's, and the edges, read within
    ``rot_edge_tol_deg``, then miss."""
    ev = rot.evidence
    if (not cfg.echo_few_pairs_edges or not rot.fixed or rot.echo is None or "echo_evidence" not in ev
            or ev.get("echo_followed_from_deg") is not None or ev.get("echo_corroborated")):
        return rot
    if _features_name_turn(rot, cfg):
        return rot
    pairs, edges, chance = (ev.get("echo_feature_pairs"), ev.get("echo_edges_agreement"),
                            ev.get("echo_edges_chance"))
    few = pairs is not None and cfg.rot_min_pairs <= pairs < cfg.echo_confirm_pairs
    net = cfg.echo_net_lead_edges and ev.get("echo_net_lead") and pairs is not None
    if (edges is None or not chance or not (few or net)
            or edges >= cfg.echo_edge_chance * chance):
        return rot
    if few and cfg.echo_few_pairs_light and _light_names(rot, cfg, target_scan, current_scan):
        return rot
    if few:
        return _unfixed_near(rot, (
            "the range profiles' best pose (%.1f°, %.0f %% of the echoes) keeps only %.1f consistent"
            " feature pairs and lines up the features' edges %.1f times as often as chance: too few"
            " to confirm it (a room's outline turned lays the echoes as well)"
            % (rot.phi_deg, 100 * rot.echo.inliers, pairs, edges / chance)))
    return _unfixed_near(rot, (
        "the range profiles' best pose net of what it reads through the target's walls (%.1f°,"
        " %.0f %% of the echoes, %.1f consistent feature pairs) lines up the features' edges %.1f"
        " times as often as chance: its pairs may be chance matches (a room's outline turned"
        " lays the echoes as well)" % (rot.phi_deg, 100 * rot.echo.inliers, pairs, edges / chance)))


def _light_names(rot, cfg, target_scan, current_scan):
    """Whether the line sensors name the echoes' pose of ``rot``: they read it alike
    (``light_at``) to ``echo_light_under_best`` or more, and every pose the registration
    proposed of another turn (``range_poses``, farther than ``rot_distinct_deg``) that lays
    within ``echo_alone_margin`` of it reads ``echo_light_under_gap`` less or under (the figure
    kept: ``echo_few_pairs_light``)."""
    if target_scan is None or current_scan is None or rot.echo is None:
        return False
    d = np.asarray(rot.translation_mm, float)
    here = light_at(target_scan, current_scan, rot.phi_deg, d, cfg)
    rot.evidence["echo_few_pairs_light"] = here
    if here is None or here < cfg.echo_light_under_best:
        return False
    for f in rot.range_poses or ():
        if (abs(wrap180(f.phi_deg - rot.phi_deg)) > cfg.rot_distinct_deg
                and f.inliers >= rot.echo.inliers - cfg.echo_alone_margin):
            other = light_at(target_scan, current_scan, f.phi_deg, f.d_mm, cfg)
            if other is None or other > here - cfg.echo_light_under_gap:
                return False
    return True


def _unfixed_near(rot, reason):
    """``rot`` no longer fixed — a near check refused its pose —, with ``reason``; its φ kept among
    the figures (``chosen_deg``)."""
    rot.evidence["chosen_deg"] = rot.phi_deg
    rot.fixed, rot.phi_deg, rot.sigma_deg, rot.pairs, rot.rejected = False, None, None, None, None
    rot.echo = rot.echo_reading = None
    rot.reason = reason
    return rot


def _near_edges(sc, rot, cfg):
    """An echoes' pose that puts the robot within ``echo_near_edges_mm`` of the place refused
    when the features' edges, at that pose, predict each other's fewer than ``echo_near_edges``
    times as often as chance (``_edge_check``, ``_edge_chance``); one within
    ``echo_floor_edges_mm``, when they predict each other's less often than
    ``echo_floor_edges`` times chance. From a few hundred millimetres the room looks nearly as
    it did: what stayed in place lines up, and right answers so near move many edges into place;
    from under a metre, right answers still move more of them than a pose unrelated to the scans.
    The room's outline turned lays the echoes as well — a rectangle's half turn, a square's
    quarter turn — but moves no edge. The check's figures are kept (``echo_near_edges``,
    ``echo_near_edges_chance``)."""
    if (cfg.echo_near_edges <= 0 and cfg.echo_floor_edges <= 0) or not rot.fixed \
            or rot.echo is None or rot.translation_mm is None:
        return rot
    d = np.asarray(rot.translation_mm, float)
    l_mm = math.hypot(*d)
    if l_mm < cfg.echo_near_edges_mm and cfg.echo_near_edges > 0:
        bar, why = cfg.echo_near_edges, "from so near they would line up %.0f times or more" % (
            cfg.echo_near_edges)
    elif l_mm < cfg.echo_floor_edges_mm and cfg.echo_floor_edges > 0:
        bar, why = cfg.echo_floor_edges, ("from under %.0f mm what stayed in place lines up more"
                                          " often than that" % cfg.echo_floor_edges_mm)
    else:
        return rot
    edges = float(_edge_check(sc.tgt, sc.cur, [float(rot.phi_deg)], [d], cfg)[0])
    chance = _edge_chance(sc.tgt, sc.cur, cfg)
    rot.evidence["echo_near_edges"] = edges
    rot.evidence["echo_near_edges_chance"] = chance
    if edges >= bar * chance:
        return rot
    return _unfixed_near(rot, (
        "the range profiles' echoes lay best at %.1f°, which puts the robot %.0f mm from the place,"
        " yet there the features' edges line up only %.1f times as often as by chance: %s (the"
        " room's outline fits turned, the features do not)"
        % (rot.phi_deg, l_mm, edges / chance if chance > 0 else 0.0, why)))


def _near_pairs(rot, cfg, target_scan, current_scan, prior=None):
    """An echoes' own pose (``_echo_pose``'s) that puts the robot within ``echo_near_edges_mm`` of
    the place on fewer than ``echo_near_pairs`` feature pairs (``echo_feature_pairs``) refused
    unless the two line sensors read alike there (``light_at`` ``echo_near_light`` or more; the
    figure kept as ``echo_near_light``). From so near the room looks as it did: what stayed in
    place is matched, or, where a sparse room's few edges give a pair or two, its surfaces read as
    they did. A room laid out alike half a turn about its middle — a rectangle with its boxes at
    about each other's reflection — lays the echoes from the place's reflection turned by half a
    turn as well as from the place itself (better than the truth, seen from metres away, lays
    them), its boxes alike give a pair or two there by chance and the edges' near check
    (``_near_edges``, against chance) passes it where there are few edges; but walls and boxes of
    other albedos stand where the place's were. Not where a ``prior`` turn holds φ; 0: off."""
    ev = rot.evidence
    if (cfg.echo_near_pairs <= 0 or prior is not None or not rot.fixed or rot.echo is None
            or rot.translation_mm is None or "echo_evidence" not in ev):
        return rot
    pairs = ev.get("echo_feature_pairs")
    d = np.asarray(rot.translation_mm, float)
    l_mm = math.hypot(*d)
    if pairs is None or pairs >= cfg.echo_near_pairs or l_mm >= cfg.echo_near_edges_mm:
        return rot
    light = None
    if target_scan is not None and current_scan is not None:
        light = light_at(target_scan, current_scan, rot.phi_deg, d, cfg)
    ev["echo_near_light"] = light
    if light is not None and light >= cfg.echo_near_light:
        return rot
    return _unfixed_near(rot, (
        "the range profiles' echoes lay best at %.1f°, which puts the robot %.0f mm from the place,"
        " yet only %.1f consistent feature pairs stand there and the line sensors %s: from so"
        " near what stayed in place would match (a room laid out alike half a turn about its"
        " middle lays the echoes as well from the place's reflection)"
        % (rot.phi_deg, l_mm, pairs, "do not read it alike" if light is None
           else "read it alike only to %.2f" % light)))


def _near_readings(rot, cfg, target_scan, current_scan, prior=None):
    """An echoes' own pose (``_echo_pose``'s) that puts the robot under a metre from the place
    refused where nothing but the echoes names it: fewer than ``echo_near_pairs`` feature pairs
    at it (``echo_feature_pairs``), and either the features' evidence at it below another
    rotation's (``echo_evidence`` under ``echo_best_other_evidence``) with its edges lining up
    fewer than ``echo_near_outvoted_edges`` times as often as chance (``echo_edges_agreement``
    against ``echo_edges_chance``), within ``echo_near_outvoted_mm``, or its edges lining up
    fewer than ``echo_near_readings_edges`` times as often as chance, the features fitting
    another rotation at all (``echo_best_other_evidence`` above 0) and the line sensors reading
    it alike to less than
    ``echo_near_readings_light`` (``light_at``; the figure kept as
    ``echo_near_readings_light``), within ``echo_near_readings_mm``. From under a metre the room
    looks much as it did, and a right answer is named by another reading: what stayed in place
    is matched, lines up or reads as it did. The room's outline turned by a quarter or a half
    lays the echoes and gets a pair or two, an edge or two and a light read half alike by
    chance, while the features fit the truth's turn or another. Where they fit none at all (a
    sparse room with everything changed, its light too) their silence and the light say
    nothing. Beyond ``echo_near_edges_mm`` too (``_near_pairs`` asks the pairs or the light
    alone within it). Without the line sensors' profiles only the features' evidence is asked;
    not where a ``prior`` turn holds φ; 0 mm: off."""
    ev = rot.evidence
    if (cfg.echo_near_readings_mm <= 0 or prior is not None or not rot.fixed or rot.echo is None
            or rot.translation_mm is None or "echo_evidence" not in ev):
        return rot
    pairs, edges, chance = (ev.get("echo_feature_pairs"), ev.get("echo_edges_agreement"),
                            ev.get("echo_edges_chance"))
    d = np.asarray(rot.translation_mm, float)
    l_mm = math.hypot(*d)
    if (pairs is None or edges is None or not chance or pairs >= cfg.echo_near_pairs
            or l_mm >= max(cfg.echo_near_readings_mm, cfg.echo_near_outvoted_mm)):
        return rot
    mine, other = ev.get("echo_evidence"), ev.get("echo_best_other_evidence")
    if (l_mm < cfg.echo_near_outvoted_mm and edges < cfg.echo_near_outvoted_edges * chance
            and mine is not None and other is not None and mine < other):
        why = "the features' evidence at it (%.1f) below another rotation's (%.1f)" % (mine, other)
    elif (edges < cfg.echo_near_readings_edges * chance
          and l_mm < cfg.echo_near_readings_mm and other is not None and other > 0.0
          and target_scan is not None and current_scan is not None):
        light = light_at(target_scan, current_scan, rot.phi_deg, d, cfg)
        ev["echo_near_readings_light"] = light
        if light is None or light >= cfg.echo_near_readings_light:
            return rot
        why = "the line sensors reading it alike only to %.2f" % light
    else:
        return rot
    return _unfixed_near(rot, (
        "the range profiles' echoes lay best at %.1f°, which puts the robot %.0f mm from the place,"
        " yet nothing else names that pose: %.1f consistent feature pairs, the features' edges"
        " lined up %.1f times as often as by chance and %s (the room's outline turned lays the"
        " echoes as well)" % (rot.phi_deg, l_mm, pairs, edges / chance, why)))


def _near_contrary(sc, rot, cfg, target_scan, current_scan, prior=None):
    """A pose under ``echo_near_contrary_mm`` from the place on fewer than ``rot_decisive_pairs``
    pairs (an echoes' own pose: its ``echo_feature_pairs``) refused where the line sensors read
    it contrary — alike to less than ``echo_near_contrary_light`` (``light_at``: the two scans'
    light across the field of view more unlike than alike; a pose unrelated to the scans reads
    about 0) — and its edges line up fewer than ``echo_near_contrary_edges`` times as often as
    chance (``_edge_check``, ``_edge_chance``). From so near what stayed in place reads as it
    did, a changed lamp or a wall's light notwithstanding; the room's outline turned by a quarter
    or a half lays the echoes, gets a pair or two by chance and an edge or two, and reads other
    walls' light where the place's stood. The figure: ``near_contrary_light``. Not where a
    ``prior`` turn holds φ; 0 edges: off."""
    return _read_contrary(sc, rot, cfg, target_scan, current_scan, prior, far=False)


def _read_contrary(sc, rot, cfg, target_scan, current_scan, prior, far):
    """``_near_contrary`` (``far`` False: a pose under ``echo_near_contrary_mm``, the bar
    ``echo_near_contrary_light``, the figure ``near_contrary_light``) and ``_far_contrary``
    (``far``: at or beyond it, ``echo_far_contrary_light``, ``far_contrary_light``): a fixed pose
    on fewer than ``rot_decisive_pairs`` pairs (an echoes' own pose: its ``echo_feature_pairs``)
    made unfixed where the light reads under the bar and the edges line up fewer than
    ``echo_near_contrary_edges`` times as often as chance; else ``rot`` as it stands."""
    if (cfg.echo_near_contrary_edges <= 0 or (far and cfg.echo_far_contrary_light <= -1.0)
            or prior is not None or not rot.fixed or rot.translation_mm is None
            or target_scan is None or current_scan is None):
        return rot
    ev = rot.evidence
    pairs = ev.get("echo_feature_pairs") if "echo_evidence" in ev else rot.support
    d = np.asarray(rot.translation_mm, float)
    l_mm = math.hypot(*d)
    if (pairs is None or pairs >= cfg.rot_decisive_pairs
            or (l_mm >= cfg.echo_near_contrary_mm) != far):
        return rot
    bar, key = ((cfg.echo_far_contrary_light, "far_contrary_light") if far
                else (cfg.echo_near_contrary_light, "near_contrary_light"))
    light = light_at(target_scan, current_scan, rot.phi_deg, d, cfg)
    ev[key] = light
    if light is None or light >= bar:
        return rot
    edges = float(_edge_check(sc.tgt, sc.cur, [float(rot.phi_deg)], [d], cfg)[0])
    chance = _edge_chance(sc.tgt, sc.cur, cfg)
    if edges >= cfg.echo_near_contrary_edges * chance:
        return rot
    times = edges / chance if chance > 0 else 0.0
    # (each reason written whole, so that tools/changed_failures.py names each by its own words)
    if far:
        return _unfixed_near(rot, (
            "the best explanation (%.1f°, %.1f consistent pairs) puts the robot %.0f mm from the"
            " place, yet the line sensors read it plainly contrary (%.2f) and the features' edges"
            " line up only %.1f times as often as by chance: walls of other albedos laid onto each"
            " other, not the place's" % (rot.phi_deg, pairs, l_mm, light, times)))
    return _unfixed_near(rot, (
        "the best explanation (%.1f°, %.1f consistent pairs) puts the robot %.0f mm from the"
        " place, yet the line sensors read it contrary (%.2f) and the features' edges line up only"
        " %.1f times as often as by chance: from so near what stayed in place would read as it did"
        " (the room's outline turned lays the echoes as well)" % (rot.phi_deg, pairs, l_mm, light,
                                                                 times)))


def _far_contrary(sc, rot, cfg, target_scan, current_scan, prior=None):
    """``_near_contrary``'s reading beyond its ``echo_near_contrary_mm``: a pose that far on fewer
    than ``rot_decisive_pairs`` pairs (an echoes' own pose: its ``echo_feature_pairs``) refused
    where the line sensors read it plainly contrary — alike to less than
    ``echo_far_contrary_light`` (``light_at``) — and its edges line up fewer than
    ``echo_near_contrary_edges`` times as often as chance. Farther off less of the room is seen
    alike from both places and a right pose may read a little under nothing; one that lays
    walls of other albedos onto each other — the echoes slid along the room's outline to where
    people or moved things lay more of them — reads them against each other. The figure:
    ``far_contrary_light``. Not where a ``prior`` turn holds φ; −1 or less (or 0 edges): off."""
    return _read_contrary(sc, rot, cfg, target_scan, current_scan, prior, far=True)


def _echo_refused(rot, why):
    """``rot`` with why the echoes fix no pose either added to its reason, when it has one."""
    if not rot.fixed and rot.reason:
        rot.reason = "%s; %s" % (rot.reason, why)
    return rot


def _echo_refined(sc, rot, cfg, target_scan, current_scan):
    """A pose the features fixed on few pairs (fewer than ``echo_refine_pairs``) laid by the echoes
    from there: where the fit lays at least ``echo_min_inliers`` of them and stays the same
    explanation (φ within ``rot_distinct_deg``, C − T within ``echo_distinct_mm``), its pose is
    the answer's, as ``_echo_pose``'s, the two readings' disagreement joining its σ. Where it lays
    fewer than ``echo_confirm_inliers``, the range profiles refute the pose: no rotation."""
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None or rot.translation_mm is None:
        return rot
    got = echofit.fit(tc, cc, rot.phi_deg, rot.translation_mm, cfg)
    if got is None:
        return rot
    rot.evidence["echo_inliers"] = got.inliers
    rot.evidence["echo_deg"] = got.phi_deg
    # (a pose of echo_refine_pairs or more is laid by the echoes too, with echo_refine_all, but
    # they only refine it: so many pairs are not refuted by the range profiles)
    few = rot.support < cfg.echo_refine_pairs
    if few and got.inliers < cfg.echo_confirm_inliers:
        # the pose of a few pairs that lays so few of the echoes is not the room's: no answer
        phi = rot.phi_deg
        rot.fixed, rot.phi_deg, rot.sigma_deg, rot.pairs, rot.rejected = False, None, None, None, None
        rot.evidence["chosen_deg"] = phi
        rot.reason = ("the best explanation (%.1f°, %.1f consistent pairs) lays only %.0f %% of the"
                      " range profiles' echoes onto each other: the features of so few pairs may be"
                      " of things that moved" % (phi, rot.support, 100 * got.inliers))
        return rot
    start = echofit.EchoFit(rot.phi_deg, rot.translation_mm, got.cov, got.inliers)
    if few:
        followed = _echoes_follow(sc, rot, got, cfg, tc, cc)
        if followed is not None:
            return followed
    if few and _echoes_leave(rot, got, cfg):
        return rot
    if got.inliers < cfg.echo_elsewhere_laid and _echoes_elsewhere(sc, rot, got, cfg, tc, cc,
                                                                  target_scan, current_scan):
        return rot
    if got.inliers < cfg.echo_min_inliers or echofit.distinct(got, start, cfg):
        _echo_reading(rot, got, cfg, tc, cc)
        return rot
    if echofit.slides(tc, cc, got, cfg):
        rot.evidence["echo_slides"] = True
        return rot
    # the features' fit is a second reading of C − T: where the two disagree, it joins the σ
    _disagreement(got, rot.fit, rot.evidence, cfg)
    if few:
        return _echo_rotation(sc, rot, got, None, dict(rot.evidence), cfg)
    # a pose of echo_refine_pairs or more: its φ is the features' (their bearings, 0.05° each, fix
    # it better than the echoes' surfaces), the echoes give C − T
    kept = echofit.EchoFit(rot.phi_deg, got.d_mm, got.cov, got.inliers, got.disagreement_mm)
    out = _echo_rotation(sc, rot, kept, None, dict(rot.evidence), cfg)
    out.sigma_deg = rot.sigma_deg
    return out


def _echoes_elsewhere(sc, rot, got, cfg, tc, cc, target_scan, current_scan):
    """The features' pose (``rot``, fewer than ``rot_decisive_pairs`` pairs) laid by the echoes
    (``got``) lays fewer than ``echo_elsewhere_laid`` of them: the range profiles' own registration
    over every φ, its poses fitted by the echoes; where the best distinct from the features' pose
    lays ``echo_elsewhere_margin`` more of them than ``got`` (net of what each reads through the
    target's surfaces, ``echofit.seen_through``), the range profiles fit the room elsewhere and
    ``rot`` is made unfixed, the reason saying so. → whether it was. The figures always
    (``echo_elsewhere_inliers``, ``_deg``, ``_net``; ``echo_here_net``); the refusal only with
    ``echo_elsewhere_margin`` > 0."""
    if not rot.fixed or rot.support >= cfg.rot_decisive_pairs or sc.pose is None:
        return False
    reg = ranges.register(target_scan, current_scan, cfg)
    starts = _range_hypotheses(reg, cfg)
    fits = [echofit.fit(tc, cc, h.phi, h.d, cfg) for h in starts]
    here = echofit.EchoFit(rot.phi_deg, np.asarray(rot.translation_mm, float), got.cov, got.inliers)
    others = [f for f in fits if f is not None and echofit.distinct(f, here, cfg)
              and echofit.distinct(f, got, cfg)]
    if not others:
        return False
    best = max(others, key=lambda f: f.inliers)
    best_net = echofit.net_share(tc, cc, best, cfg)
    here_net = echofit.net_share(tc, cc, got, cfg)
    ev = rot.evidence
    ev["echo_elsewhere_inliers"] = best.inliers
    ev["echo_elsewhere_deg"] = best.phi_deg
    ev["echo_elsewhere_net"] = best_net
    ev["echo_here_net"] = here_net
    if cfg.echo_elsewhere_margin <= 0 or best_net - here_net < cfg.echo_elsewhere_margin:
        return False
    phi = rot.phi_deg
    rot.fixed, rot.phi_deg, rot.sigma_deg, rot.pairs, rot.rejected = False, None, None, None, None
    ev["chosen_deg"] = phi
    rot.reason = ("the best explanation (%.1f°, %.1f consistent pairs) lays %.0f %% of the range"
                  " profiles' echoes onto each other, and the range profiles fit the room elsewhere"
                  " (%.1f°, %.0f %%, net of what each reads through the target's walls %.0f %%"
                  " against %.0f %%): the features of so few pairs may be of things that moved" % (
                      phi, rot.support, 100 * got.inliers, best.phi_deg, 100 * best.inliers,
                      100 * best_net, 100 * here_net))
    return True


def _echoes_follow(sc, rot, got, cfg, tc, cc):
    """The echoes' fit ``got``, laid from the pose the features fixed on few pairs (``rot``: fewer
    than ``echo_refine_pairs``), ends at another rotation near it — farther than
    ``rot_distinct_deg``, no farther than ``echo_follow_deg`` — laying ``echo_min_inliers`` or more
    of the echoes, not slid along a wall, and leading the echoes' own distinct runner-up (where
    ``_echo_pose`` fitted one: ``echo_alternative_inliers``) by ``echo_margin``: the features
    named the rotation roughly (a pair or two of things that moved pull a fit of so few), the
    echoes place it. → the ``Rotation`` of the echoes' pose (as ``_echo_pose``'s: the features
    matched again at it, their fit there a second reading of C − T), or None (``rot`` untouched).
    Only with ``echo_follow_deg`` > 0."""
    if (cfg.echo_follow_deg <= 0 or not rot.fixed or got is None
            or rot.support >= cfg.echo_refine_pairs or got.inliers < cfg.echo_min_inliers):
        return None
    moved = abs(wrap180(got.phi_deg - rot.phi_deg))
    if moved <= cfg.rot_distinct_deg or moved > cfg.echo_follow_deg:
        return None
    alt_inl = rot.evidence.get("echo_alternative_inliers")
    alt_deg = rot.evidence.get("echo_alternative_deg")
    if (alt_inl is not None and alt_deg is not None
            and abs(wrap180(alt_deg - got.phi_deg)) > cfg.rot_distinct_deg
            and got.inliers - alt_inl < cfg.echo_margin):
        return None
    if echofit.slides(tc, cc, got, cfg):
        return None
    figures = dict(rot.evidence)
    figures["echo_followed_from_deg"] = rot.phi_deg
    figures["echo_inliers"] = got.inliers
    figures["echo_deg"] = got.phi_deg
    at = _fit_at(sc, got.phi_deg, cfg, guide_mm=got.d_mm)
    if at is not None and at[1]["support"] >= cfg.echo_disagreement_pairs and (
            at[1]["support"] >= cfg.rot_few_pairs
            or math.hypot(*(np.asarray(at[1]["d_mm"], float) - got.d_mm)) <= cfg.echo_distinct_mm):
        _disagreement(got, at[1], figures, cfg)
    return _echo_rotation(sc, rot, got, None, figures, cfg)


def _echoes_leave(rot, got, cfg):
    """The echoes' fit ``got``, laid from the pose the features fixed (``rot``, on fewer than
    ``echo_refine_pairs``), ends at another rotation (φ farther than ``rot_distinct_deg``; C − T
    alone may slide along a wall): the range profiles fit the room elsewhere, so the pose of so
    few pairs is not confirmed and ``rot`` is made unfixed, the reason saying so (the echoes'
    pose is not taken either: it has not passed ``_echo_pose``'s checks). → whether it did.
    Only with ``echo_refine_refutes``."""
    if not cfg.echo_refine_refutes or not rot.fixed or got is None:
        return False
    moved = abs(wrap180(got.phi_deg - rot.phi_deg))
    if moved <= cfg.rot_distinct_deg:
        return False
    phi = rot.phi_deg
    rot.fixed, rot.phi_deg, rot.sigma_deg, rot.pairs, rot.rejected = False, None, None, None, None
    rot.evidence["chosen_deg"] = phi
    rot.evidence["echo_left_deg"] = moved
    rot.evidence["echo_left_inliers"] = got.inliers
    rot.evidence["echo_left_to_deg"] = got.phi_deg
    rot.reason = ("the best explanation (%.1f°, %.1f consistent pairs) is not where the range"
                  " profiles fit: laid from it, the echoes move to %.1f° (%.0f %% of them)"
                  % (phi, rot.support, got.phi_deg, 100 * got.inliers))
    return True


def _echoes_prefer(rot, got, cfg):
    """The features' pose of fewer than ``rot_few_pairs`` (``rot``) stands after ``_echo_pose``,
    whose best fit (``echo_deg``, ``echo_inliers`` among the figures) is another rotation that lays
    more of the echoes than ``got``, their fit laid from the features' pose: the range profiles
    prefer another pose, and two pairs leave no residual to tell which is right, so ``rot`` is made
    unfixed, the reason saying so. → whether it was. Only with ``echo_prefer_best``."""
    if not cfg.echo_prefer_best or not rot.fixed or got is None or rot.support >= cfg.rot_few_pairs:
        return False
    best_deg, best_inl = rot.evidence.get("echo_deg"), rot.evidence.get("echo_inliers")
    if best_deg is None or best_inl is None or best_inl <= got.inliers:
        return False
    if abs(wrap180(best_deg - rot.phi_deg)) <= cfg.rot_distinct_deg:
        return False
    phi = rot.phi_deg
    rot.fixed, rot.phi_deg, rot.sigma_deg, rot.pairs, rot.rejected = False, None, None, None, None
    rot.evidence["chosen_deg"] = phi
    rot.evidence["echo_at_features_inliers"] = got.inliers
    rot.reason = ("the best explanation (%.1f°, %.1f consistent pairs) lays %.0f %% of the range"
                  " profiles' echoes onto each other, another rotation (%.1f°) %.0f %%: too few pairs"
                  " to tell which is right" % (phi, rot.support, 100 * got.inliers, best_deg,
                                               100 * best_inl))
    return True


def _echo_reading(rot, got, cfg, tc=None, cc=None):
    """The echoes laid from the pose the features fixed (``got``: it laid ``echo_confirm_inliers``
    or more) are a second reading of C − T beside the features' answer: kept on ``rot``
    (``echo_reading``) for robust solving to add their disagreement to σ. At the features'
    rotation (within ``rot_distinct_deg``); or, with ``echo_reading_turned`` and the clouds
    ``tc``, ``cc`` given, turned by up to ``echo_follow_deg`` where they lay more there than at
    the features' pose as it stands — the features' few pairs then hold φ a few degrees off, and
    their C − T with it. Only with ``echo_reading_sigma``."""
    if (not cfg.echo_reading_sigma or not rot.fixed or got is None
            or got.inliers < cfg.echo_confirm_inliers):
        return
    turn = abs(wrap180(got.phi_deg - rot.phi_deg))
    if turn > cfg.rot_distinct_deg:
        if (not cfg.echo_reading_turned or tc is None or cc is None or turn > cfg.echo_follow_deg
                or rot.translation_mm is None):
            return
        here = echofit.laid(tc, cc, rot.phi_deg, np.asarray(rot.translation_mm, float), cfg)
        if got.inliers <= here:
            return
        rot.evidence["echo_reading_turned_deg"] = turn
    rot.echo_reading = got
    rot.evidence["echo_reading_mm"] = float(math.hypot(*(np.asarray(got.d_mm, float)
                                                         - np.asarray(rot.translation_mm, float))))


def _echo_rotation(sc, rot, chosen, alt, figures, cfg):
    """The ``Rotation`` of a pose the echoes fixed: the features matched again at it, guided by
    its C − T (those that disagree set aside), the features' own φ kept among the figures."""
    figures["features_rotation_deg"] = rot.phi_deg if rot.fixed else None
    (ic, it), drop = match(turn_features(sc.cur, chosen.phi_deg), sc.tgt, cfg, guide_mm=chosen.d_mm,
                           dropped=True, alike=_alike(sc, cfg))
    return Rotation(phi_deg=chosen.phi_deg, sigma_deg=chosen.sigma_deg(cfg), fixed=True,
                    support=float(len(ic)), alternative_deg=alt.phi_deg if alt is not None else None,
                    candidates=rot.candidates, pairs=(ic, it), rejected=drop, evidence=figures,
                    echo=chosen, translation_mm=np.asarray(chosen.d_mm, float),
                    range_poses=rot.range_poses)


def _next_poses(reg, starts, cfg):
    """The registration's next ``echo_next_poses`` distinct φ after its ``rot_range_poses``
    strongest (``starts``), each with its translation: where the echoes from the strongest lay
    under ``echo_min_inliers`` at best, they are fitted too (``_echo_pose``). [] with
    ``echo_next_poses`` 0."""
    if cfg.echo_next_poses <= 0 or reg is None:
        return []
    return _range_hypotheses(reg, cfg, n=cfg.rot_range_poses + cfg.echo_next_poses)[len(starts):]


def _echo_pose(sc, rot, starts, fits, cfg, target_scan, current_scan, next_poses=(), made=None,
               given=None):
    """Where the features fix no φ or fix it on few pairs: every pose the registration proposed
    (``starts``) laid by the echoes point by point (``echofit``) — and, where those leave the pose
    undecided, each one's next translations too (``_more_translations``). When the best lays
    enough of them and clearly leads every distinct one, and the features do not contradict it —
    its evidence as the choice weighs it (the features' support at it plus ``rot_pose_weight`` ×
    its pose check, or a fit of ``fits`` that is the same explanation, if better) comes within
    ``rot_margin`` of every distinct fit's of ``fits`` —, it fixes the pose: φ, and C − T for
    robust solving, the features matched again at it (those that disagree set aside) and their
    fit's C − T a second reading whose disagreement joins σ. Otherwise ``rot`` stands, the echoes'
    figures added.

    ``made``: a list that gets the fits made (the one list, as it grows); ``given``: fits made
    already (a ``made`` of before, with more) that stand for every one this search would make
    (``_wide_translations``)."""
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    if tc is None or cc is None:
        return rot
    if given is not None:
        each = list(given)
        rot.range_poses = _distinct_fits(echofit.ranked_all(each[:len(starts)]), cfg)
        return _echo_pose_of(sc, rot, fits, cfg, target_scan, current_scan, tc, cc, each)
    # the features' best-supported fits start a fit too: the echoes of a rectangular room fit half
    # a turn about as well as the truth, and the registration's poses may hold only one of the two
    held = sorted((f for f in fits if f[1]["support"] >= cfg.rot_min_pairs), key=lambda f: -f[1]["support"])
    # (each start's fit kept, chosen by echofit.ranked: the registration's own are ``echo_poses``')
    each = [echofit.fit(tc, cc, phi, d, cfg) for phi, d in [(h.phi, h.d) for h in starts]
            + [(f[0], f[1]["d_mm"]) for f in held[:cfg.echo_feature_starts]]]
    rot.range_poses = _distinct_fits(echofit.ranked_all(each[:len(starts)]), cfg)
    if made is not None:
        made.append(each)
    chosen, alt = echofit.ranked([f for f in each if f is not None], cfg)
    if next_poses and (chosen is None or chosen.inliers < cfg.echo_min_inliers):
        # none of the strongest poses lays enough of the echoes: people and a moved box take the
        # truth's, so its φ can rank below the room's outline turned — the next poses too
        each += [echofit.fit(tc, cc, h.phi, h.d, cfg) for h in next_poses]
        chosen, alt = echofit.ranked([f for f in each if f is not None], cfg)
        rot.evidence["echo_next_poses"] = len(next_poses)
    if not echofit.clear(chosen, alt, cfg):
        more = _more_translations(sc, starts, cfg, target_scan, current_scan)
        if more:
            each += more
            chosen, alt = echofit.ranked([f for f in each if f is not None], cfg)
            rot.evidence["echo_more_starts"] = len(more)
    return _echo_pose_of(sc, rot, fits, cfg, target_scan, current_scan, tc, cc, each)


def _echo_pose_of(sc, rot, fits, cfg, target_scan, current_scan, tc, cc, each):
    """``_echo_pose`` from its fits made (``each``): the choice among them and its checks."""
    chosen, alt = echofit.ranked([f for f in each if f is not None], cfg)
    if chosen is None:
        return rot
    figures = dict(rot.evidence)
    figures.update({"echo_inliers": chosen.inliers,
                    "echo_alternative_inliers": alt.inliers if alt is not None else 0.0,
                    "echo_alternative_deg": alt.phi_deg if alt is not None else None,
                    "echo_deg": chosen.phi_deg})
    rot.evidence = figures
    kept = []  # the features' fit at the echoes' best, once made
    if not echofit.clear(chosen, alt, cfg):
        if chosen.inliers < cfg.echo_min_inliers:
            if _pooled(sc, chosen, cfg, kept, figures):
                # the echoes' best pose, short of echo_min_inliers, and the features at it, each
                # of which alone would confirm it, together fix it (the checks below still apply)
                figures["echo_pooled"] = True
            elif _far_lead(sc, chosen, alt, cfg, figures):
                # far from the place, ahead of every other pose and lining up the edges (the
                # checks below still apply)
                figures["echo_far_lead"] = True
            else:
                net = _net_lead(sc, rot, tc, cc, each, cfg, figures)
                if net is not None:
                    kept[:] = [net[2]]  # (the features' fit _pooled made was at another pose)
                    chosen, alt = _net_chosen(net, figures, cfg)
                elif (pick := _light_under_bar(target_scan, current_scan, chosen, each, cfg,
                                               figures)) is not None:
                    # of the poses laid about as well, the one where the line sensors agree and
                    # at no other turn (the checks below still apply)
                    chosen, alt = pick
                    _light_picked(figures, chosen, alt, "echo_light_under_bar")
                    _light_pick_tie(chosen, alt, figures, cfg)
                elif (pick := _net_and_light(sc, tc, cc, target_scan, current_scan, each,
                                             cfg, figures)) is not None:
                    # the pose that both what it sees through and the light favour
                    chosen, alt = pick
                else:
                    return _echo_refused(rot, "the range profiles lay at best %.0f %% of the echoes"
                                         " onto each other (%.1f°)" % (100 * chosen.inliers,
                                                                       chosen.phi_deg))
        elif _corroborated(rot, chosen, alt, cfg):
            # the echoes' best pose is the features' best: two readings, each short of its own
            # margin, agree on one explanation (the checks below still apply)
            figures["echo_corroborated"] = True
        elif _edges_break_tie(sc, chosen, alt, cfg, kept):
            figures["echo_edges_tiebreak"] = True
            if cfg.echo_tie_spread and abs(wrap180(alt.phi_deg - chosen.phi_deg)) <= cfg.rot_distinct_deg:
                # the runner-up is the same turn with C − T elsewhere: the edges chose between
                # two positions along one line, which the echoes do not fix (``_tie_spread``)
                tie = np.asarray(chosen.d_mm, float) - np.asarray(alt.d_mm, float)
                figures["echo_tie_spread_mm"] = float(math.hypot(*tie))
        else:
            one = _confirmed_of_two(sc, chosen, alt, cfg, kept, figures)
            net = _net_lead(sc, rot, tc, cc, each, cfg, figures) if one is None else None
            if one is None and net is None and _light_agrees(target_scan, current_scan, chosen, each,
                                                             cfg, figures):
                figures["echo_light_tiebreak"] = True
            elif one is None and net is None and (pick := _net_and_light(
                    sc, tc, cc, target_scan, current_scan, each, cfg, figures)) is not None:
                chosen, alt = pick
            elif one is None and net is None and cfg.echo_light_two_poses and (
                    pick := _light_under_bar(target_scan, current_scan, chosen, each, cfg,
                                             figures)) is not None:
                # of two poses laid alike, the one the line sensors read as the target did and
                # no other turn does (``_light_under_bar``'s bars; the checks below still apply)
                chosen, alt = pick
                _light_picked(figures, chosen, alt, "echo_light_two_poses")
            elif one is None and net is None:
                return _echo_refused(rot, "the range profiles fit two poses about equally well (%.1f° with"
                                     " %.0f %% of the echoes, %.1f° with %.0f %%)" % (
                                         chosen.phi_deg, 100 * chosen.inliers, alt.phi_deg,
                                         100 * alt.inliers))
            elif net is not None:
                # neither confirmed, but one pose leads the others net of what it sees through
                kept[:] = [net[2]]
                chosen, alt = _net_chosen(net, figures, cfg)
            else:
                # of two poses the echoes lay alike, the features confirm one and not the other
                figures["echo_confirmed_of_two"] = True
                if one is alt:
                    chosen, alt = alt, chosen
                    figures.update({"echo_inliers": chosen.inliers,
                                    "echo_alternative_inliers": alt.inliers,
                                    "echo_alternative_deg": alt.phi_deg, "echo_deg": chosen.phi_deg})
            if (cfg.echo_tie_spread and alt is not None
                    and abs(wrap180(alt.phi_deg - chosen.phi_deg)) <= cfg.rot_distinct_deg):
                tie = np.asarray(chosen.d_mm, float) - np.asarray(alt.d_mm, float)
                figures["echo_tie_spread_mm"] = float(math.hypot(*tie))
    # the features' edges at the echoes' best: the checks below and the runner-up's read them
    edges = float(_edge_check(sc.tgt, sc.cur, [chosen.phi_deg], [chosen.d_mm], cfg)[0])
    if _alt_edges_lead(sc, chosen, edges, alt, figures, cfg):
        return _echo_refused(rot, "the range profiles lay their best pose (%.1f°, %.0f %% of the"
                             " echoes) ahead of the next (%.1f°, %.0f %%), but the next lines up"
                             " more of the features' edges" % (chosen.phi_deg, 100 * chosen.inliers,
                                                               alt.phi_deg, 100 * alt.inliers))
    behind = _net_behind(tc, cc, chosen, each, cfg, figures)
    if behind is not None and not (figures.get("echo_joint_lead") or figures.get("echo_light_two_poses")
                                   or _joint_names(sc, tc, cc, target_scan, current_scan, chosen,
                                                   each, cfg, figures)):
        # (a pose the net share and the light favour together has had the net share weighed; one
        # the light took of two laid alike reads through where a moved box stood)
        return _echo_refused(rot, "the range profiles' best pose (%.1f°, %.0f %% of the echoes) reads"
                             " %.0f %% of them through surfaces the target saw there; another pose"
                             " (%.1f°) lays %.0f %% and reads through fewer" % (
                                 chosen.phi_deg, 100 * chosen.inliers,
                                 100 * figures["echo_through"], behind.phi_deg, 100 * behind.inliers))
    at = kept[0] if kept else _fit_at(sc, chosen.phi_deg, cfg, guide_mm=chosen.d_mm)
    pose = float(sc.pose(chosen.phi_deg, chosen.d_mm)) if sc.pose is not None else 0.0
    mine = (at[1]["support"] if at is not None else 0.0) + cfg.rot_pose_weight * pose
    best_other = 0.0
    if fits:
        p_f, _e = _fit_checks(sc, fits, cfg)  # the choice took them already
        for f, q in zip(fits, p_f):
            ev = f[1]["support"] + cfg.rot_pose_weight * float(q)
            if abs(wrap180(f[0] - chosen.phi_deg)) > cfg.rot_distinct_deg:
                best_other = max(best_other, ev)
            elif math.hypot(*(np.asarray(f[1]["d_mm"], float) - chosen.d_mm)) <= cfg.echo_distinct_mm:
                mine = max(mine, ev)  # a fit of the features' that is the same explanation
    figures["echo_evidence"] = mine
    figures["echo_best_other_evidence"] = best_other
    if mine < best_other - cfg.rot_margin and not (cfg.echo_joint_support and _joint_names(
            sc, tc, cc, target_scan, current_scan, chosen, each, cfg, figures)):
        return _echo_refused(rot, "the range profiles' best pose (%.1f°) is not one the features"
                             " support" % chosen.phi_deg)
    # The echoes and the pose check read the same range profiles, so the features' word is what
    # can tell a pose that fits the room's outline turned (a quarter turn of a nearly square room)
    # from the truth: a pose they do not confirm — fewer than echo_confirm_pairs consistent pairs
    # at it and its edges predicting the other scan's fewer than echo_edge_chance times as often
    # as a pose unrelated to the scans (positions and signs: no feature need be alike), or
    # echo_alone_edges times where it is alone or outvoted (below) — must pass the choice's own
    # bar: evidence of rot_min_evidence, leading every distinct fit by rot_margin.
    pairs = at[1]["support"] if at is not None else 0.0
    chance = _edge_chance(sc.tgt, sc.cur, cfg)
    figures["echo_feature_pairs"] = pairs
    figures["echo_edges_agreement"] = edges
    figures["echo_edges_chance"] = chance
    # The features' own best explanation, refused only for its evidence (rot_min_evidence: it
    # holds rot_min_pairs or more pairs, a pose check of rot_min_pose or more and leads every
    # distinct fit by rot_margin), contradicts an echoes' pose distinct from it that they do not
    # confirm (fewer than rot_min_pairs pairs at it) when its features-only evidence (support plus
    # rot_edge_weight × edge check: no range profile in it, unlike the pose check the echoes'
    # evidence leans on) leads the echoes' pose's by rot_margin: the echoes fit the room's
    # outline turned (a quarter turn seen from 1.3 m away), the features hold the truth.
    feat_deg = rot.evidence.get("chosen_deg")
    if (cfg.echo_features_contradict and not rot.fixed and feat_deg is not None
            and not _light_agrees(target_scan, current_scan, chosen, each, cfg, figures)
            and not _joint_names(sc, tc, cc, target_scan, current_scan, chosen, each, cfg, figures)
            and pairs < cfg.rot_min_pairs
            and rot.support >= cfg.rot_min_pairs
            and rot.evidence.get("pose_agreement", 0.0) >= cfg.rot_min_pose
            and rot.evidence["evidence"] - rot.evidence["alternative_evidence"] >= cfg.rot_margin
            and abs(wrap180(feat_deg - chosen.phi_deg)) > cfg.rot_distinct_deg):
        feat_only = rot.support + cfg.rot_edge_weight * rot.evidence["edges_agreement"]
        echo_only = pairs + cfg.rot_edge_weight * edges
        figures["echo_features_only_evidence"] = echo_only
        figures["features_only_evidence"] = feat_only
        if feat_only >= echo_only + cfg.rot_margin:
            return _echo_refused(rot, "the range profiles' best pose (%.1f°, %.0f %% of the echoes)"
                                 " is contradicted by the features' best explanation (%.1f°: %.1f"
                                 " consistent pairs, %.0f %% of the edges predicted, against %.1f"
                                 " and %.0f %% at the echoes' pose)"
                                 % (chosen.phi_deg, 100 * chosen.inliers, feat_deg, rot.support,
                                    100 * rot.evidence["edges_agreement"], pairs, 100 * edges))
    # A pose no feature pair confirms and the features' best explanation does not name either
    # (its φ farther than rot_distinct_deg), its runner-up another rotation, rests on the echoes
    # alone: from 1.2–1.4 m away a room's outline turned by a quarter turn lays them nearly as well
    # as the truth. Its edges then count as the features' word only from echo_alone_edges times
    # chance (not echo_edge_chance); below, its evidence must lead as the choice asks.
    lead = chosen.inliers - (alt.inliers if alt is not None else 0.0)
    best_deg = rot.phi_deg if rot.fixed else feat_deg
    named = best_deg is not None and abs(wrap180(best_deg - chosen.phi_deg)) <= cfg.rot_distinct_deg
    turned = alt is not None and abs(wrap180(alt.phi_deg - chosen.phi_deg)) > cfg.rot_distinct_deg
    alone = turned and pairs < cfg.rot_min_pairs and not named and not figures.get("echo_corroborated")
    # So does a pose of fewer than rot_few_pairs pairs that the features' evidence puts below a
    # distinct fit of theirs (``echo_outvoted_edges``): the features prefer another rotation, and
    # a pair or two at the echoes' pose is what chance gives a half turn of the room's outline.
    outvoted = cfg.echo_outvoted_edges and pairs < cfg.rot_few_pairs and mine < best_other
    figures["echo_outvoted"] = bool(outvoted)
    edge_bar = (max(cfg.echo_edge_chance, cfg.echo_alone_edges) if alone or outvoted
                else cfg.echo_edge_chance)
    if (pairs < cfg.echo_confirm_pairs and edges < edge_bar * chance
            and not _light_agrees(target_scan, current_scan, chosen, each, cfg, figures)
            and not _joint_names(sc, tc, cc, target_scan, current_scan, chosen, each, cfg, figures)
            and (mine < best_other + cfg.rot_margin or mine < cfg.rot_min_evidence)):
        return _echo_refused(rot, "the range profiles' best pose (%.1f°, %.0f %% of the echoes) is not"
                             " one the features confirm (%.1f consistent pairs, %.0f %% of the edges"
                             " predicted where chance gives %.0f %%) and its evidence (%.1f) does not"
                             " lead every other rotation's (best %.1f) by %.0f or reach %.0f"
                             % (chosen.phi_deg, 100 * chosen.inliers, pairs, 100 * edges, 100 * chance,
                                mine, best_other, cfg.rot_margin, cfg.rot_min_evidence))
    # Such a pose must lead the next pose by echo_alone_margin, not echo_margin (a runner-up at
    # the same rotation slid along a wall is the slide check's) — or by echo_margin with edges far
    # above chance and the runner-up's not (``_edges_alone``) —, and is refused where the
    # runner-up moves more of the edges into place than it does, by echo_alone_alt_edges times
    # chance or more: the echoes' lead is the room's outline, not the place.
    if alone and cfg.echo_alone_alt_edges > 0:
        other = _alt_edges(sc, alt, figures, cfg)
        if other >= edges + cfg.echo_alone_alt_edges * chance:
            return _echo_refused(rot, "no feature pair confirms the range profiles' best pose (%.1f°, %.0f %%"
                                 " of the echoes) nor does the features' best explanation name it, and"
                                 " the next pose (%.1f°, %.0f %%) moves more of the edges into place"
                                 " (%.0f %% against %.0f %%)"
                                 % (chosen.phi_deg, 100 * chosen.inliers, alt.phi_deg, 100 * alt.inliers,
                                    100 * other, 100 * edges))
    if (alone and lead < cfg.echo_alone_margin
            and not _light_agrees(target_scan, current_scan, chosen, each, cfg, figures)
            and not _joint_names(sc, tc, cc, target_scan, current_scan, chosen, each, cfg, figures)
            and not _edges_alone(sc, chosen, alt, edges, chance, lead, figures, cfg)):
        return _echo_refused(rot, "no feature pair confirms the range profiles' best pose (%.1f°, %.0f %%"
                             " of the echoes) nor does the features' best explanation name it, and it"
                             " does not lead the next pose (%.1f°, %.0f %%) by %.0f %% of the echoes"
                             % (chosen.phi_deg, 100 * chosen.inliers, alt.phi_deg, 100 * alt.inliers,
                                100 * cfg.echo_alone_margin))
    if echofit.slides(tc, cc, chosen, cfg):
        figures["echo_slides"] = True
        return _echo_refused(rot, "the range profiles fit their best pose (%.1f°) slid along a wall"
                             " as well: the position along it is not fixed" % chosen.phi_deg)
    if at is not None and at[1]["support"] >= cfg.echo_disagreement_pairs and (
            at[1]["support"] >= cfg.rot_few_pairs
            or math.hypot(*(np.asarray(at[1]["d_mm"], float) - chosen.d_mm)) <= cfg.echo_distinct_mm):
        # (a fit of fewer than rot_few_pairs is a reading of this pose only where it is the same
        # explanation: C − T within echo_distinct_mm; farther, its pairs are chance matches)
        _disagreement(chosen, at[1], figures, cfg)
    _same_turn_reading(sc, chosen, fits, pairs, edges, figures, cfg)
    if "echo_tie_spread_mm" in figures:
        _tie_spread(chosen, alt)
    if figures.get("echo_corroborated") and rot.fit is not None:
        _corroborating_reading(chosen, rot.fit, figures, cfg)
    return _echo_rotation(sc, rot, chosen, alt, figures, cfg)


def _copied(rot):
    """``rot`` as it stands with a figures' dict of its own (the echoes' search adds to its
    estimate's)."""
    return dataclasses.replace(rot, evidence=dict(rot.evidence))


def _wide_translations(sc, rot, before, starts, fits, each, cfg, target_scan, current_scan):
    """Where the echoes' search (``_echo_pose``) refused every pose it fitted (``each``): at each
    of the ``echo_wide_phis`` turns laying the most echoes (distinct by ``rot_distinct_deg``), and
    at the turns of the features' ``echo_feature_starts`` best-supported fits, a
    grid of C − T ``echo_wide_step_mm`` apart within ``echo_wide_reach_mm``, screened as the
    echo fit's first stage weighs a pose (``echofit.screened``), and its ``echo_wide_fits`` best,
    each farther than ``echo_distinct_mm`` from the better ones and from every fit made at that
    turn, fitted; the search's choice and every one of its checks then run again on all the fits
    (from ``before``, the estimate as the search found it). People and a moved box take the
    registration's translations at the true turn elsewhere, and the echo fit reaches the truth
    only from some 300–400 mm off. Where that refuses, the ``echo_wide_turns`` turns of every
    ``echo_wide_turn_step_deg`` whose screened best translation weighs most (``_wide_turns``) are
    laid so too and the choice runs once more on all the fits, its
    answer taken where it is a pose of those turns' fits and of none before. → the answer the
    search gives with them, else ``rot`` (its reason). Only on an estimate the search refused:
    nothing it answered moves."""
    if cfg.echo_wide_phis <= 0:
        return rot
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    fitted = echofit.ranked_all(each)
    phis = []
    for f in fitted:
        if all(abs(wrap180(f.phi_deg - p)) > cfg.rot_distinct_deg for p in phis):
            phis.append(f.phi_deg)
        if len(phis) >= cfg.echo_wide_phis:
            break
    # and the turns of the features' best-supported fits (the search's own starts): a features'
    # pose at the true turn may put the robot a metre off, and the echoes fitted from there stay
    # in the basin of that wrong place (room 872009 pair 0: 1.8 m, the truth laying 66 %)
    held = sorted((f for f in fits if f[1]["support"] >= cfg.rot_min_pairs), key=lambda f: -f[1]["support"])
    for f in held[:cfg.echo_feature_starts]:
        if all(abs(wrap180(f[0] - p)) > cfg.rot_distinct_deg for p in phis):
            phis.append(float(f[0]))
    grid = _disc_grid(cfg.echo_wide_step_mm, cfg.echo_wide_reach_mm)
    extra = _wide_turns(tc, cc, phis, cfg)
    wide = [f for phi in phis for f in _wide_fits(tc, cc, phi, grid, fitted, cfg)]
    more = [f for phi in extra for f in _wide_fits(tc, cc, phi, grid, fitted, cfg)]
    if not any(f is not None for f in wide + more):
        return rot
    for key in ("echo_next_poses", "echo_more_starts"):  # (the search's own, made before)
        if key in rot.evidence:
            before.evidence[key] = rot.evidence[key]
    if any(f is not None for f in wide):
        got = _echo_pose(sc, _copied(before) if extra else before, starts, fits, cfg, target_scan,
                         current_scan, given=list(each) + wide)
        if got.fixed:
            got.evidence["echo_wide_starts"] = len(wide)
            return got
    if not any(f is not None for f in more):
        return rot
    # the other turns' fits may name a pose of their own, not reopen one refused without them:
    # with more poses to weigh, a pose refused for its runner-up may meet another runner-up
    # (room 401007 pair 0: the quarter turn refused because the truth's turn lines up more edges
    # came back 851 mm off with σ_v 15 mm against a runner-up of one of the other turns)
    got = _echo_pose(sc, before, starts, fits, cfg, target_scan, current_scan,
                     given=list(each) + wide + more)
    if (not got.fixed or got.echo is None
            or all(echofit.distinct(got.echo, f, cfg) for f in more if f is not None)
            or not all(echofit.distinct(got.echo, f, cfg) for f in list(each) + wide if f is not None)):
        return rot
    got.evidence["echo_wide_starts"] = len(wide) + len(more)
    got.evidence["echo_wide_turns"] = len(extra)
    return got


def _wide_fits(tc, cc, phi, grid, fitted, cfg):
    """``_wide_translations`` at one turn: the grid screened (``echofit.screened``), its
    ``echo_wide_fits`` best — each farther than ``echo_distinct_mm`` from the better ones and from
    every fit of ``fitted`` at that turn — fitted (None where one did not converge)."""
    sep = cfg.echo_distinct_mm
    score = echofit.screened(tc, cc, phi, grid, cfg)
    there = [np.asarray(f.d_mm, float) for f in fitted
             if abs(wrap180(f.phi_deg - phi)) <= cfg.rot_distinct_deg]
    picked = []
    for k in np.argsort(-score, kind="stable"):
        d = grid[k]
        if all(math.hypot(*(d - e)) > sep for e in there + picked):
            picked.append(d)
        if len(picked) >= cfg.echo_wide_fits:
            break
    return [echofit.fit(tc, cc, phi, d, cfg) for d in picked]


def _disc_grid(step, reach):
    """C − T on a square grid ``step`` mm apart within ``reach`` mm of the place, (k, 2)."""
    axis = np.arange(-reach, reach + 0.5 * step, step)
    gx, gy = np.meshgrid(axis, axis, indexing="ij")
    grid = np.stack([gx.ravel(), gy.ravel()], axis=1)
    return grid[(grid * grid).sum(axis=1) <= reach * reach]


def _wide_turns(tc, cc, phis, cfg):
    """More turns for the wider search (``_wide_translations``): every ``echo_wide_turn_step_deg``
    screened over C − T ``echo_wide_turn_grid_mm`` apart within ``echo_wide_reach_mm``
    (``echofit.screened_turns``, the raster's cells ``echo_wide_turn_cell_mm``), the
    ``echo_wide_turns`` whose best translation weighs most, each a step or more from the turns
    ``phis`` has and from each other (neighbours of one strong turn too: the grid's turns lie a
    step apart, the truth's may lie between two). The registration's turns and the echoes' best fits
    may all be the room's outline turned while the truth's turn lays more once its translation is
    found; their fits weigh in only where the search's own refuse, and name only a pose of
    their own (docs/ROTATION.md "Every turn where the echoes would refuse"). [] with
    ``echo_wide_turns`` 0."""
    if cfg.echo_wide_turns <= 0:
        return []
    step = cfg.echo_wide_turn_step_deg
    turns = np.arange(0.0, 360.0, step)
    grid = _disc_grid(cfg.echo_wide_turn_grid_mm, cfg.echo_wide_reach_mm)
    best = echofit.screened_turns(tc, cc, turns, grid, cfg.echo_wide_turn_cell_mm, cfg).max(axis=1)
    out = []
    for k in np.argsort(-best, kind="stable"):
        phi = float(turns[k])
        if all(abs(wrap180(phi - p)) >= step for p in list(phis) + out):
            out.append(phi)
        if len(out) >= cfg.echo_wide_turns:
            break
    return out


def _light_one_way(src, dst, phi_deg, d_mm, into_current, cfg):
    """``light_at`` one way: (Pearson's r of the log intensities, or None) over ``src``'s echoes
    that ``dst`` sees at the pose."""
    a, b = ranges.echoes(src), ranges.echoes(dst)
    if a is None or b is None or getattr(src, "intensity", None) is None \
            or getattr(dst, "intensity", None) is None:
        return None
    r_s, p_s, ok_s = a
    r_d, _p, ok_d = b
    th_s = (np.arange(len(r_s)) * src.range_step_deg)[ok_s]
    t = math.radians(float(phi_deg))
    c, s_ = math.cos(t), math.sin(t)
    x, y = p_s[:, 0], p_s[:, 1]
    if into_current:
        x, y = x - d_mm[0], y - d_mm[1]
        qx, qy = c * x + s_ * y, c * y - s_ * x
    else:
        qx, qy = c * x - s_ * y + d_mm[0], s_ * x + c * y + d_mm[1]
    n = len(r_d)
    bearing = np.degrees(np.arctan2(qy, qx)) % 360.0
    k = np.round(bearing / dst.range_step_deg).astype(np.int64) % n
    q = np.hypot(qx, qy)
    order = np.lexsort((q, k))  # the nearest point of each bin first (occlusion)
    first = np.ones(len(order), bool)
    first[1:] = k[order][1:] != k[order][:-1]
    ii = order[first]
    kk = k[ii]
    with np.errstate(divide="ignore", invalid="ignore"):
        seen = ok_d[kk] & (np.abs(np.log(q[ii] / np.where(ok_d[kk], r_d[kk], 1.0))) < cfg.rot_pose_tol)
    if int(seen.sum()) < cfg.echo_light_min_points:
        return None

    def level(scan, deg):
        v = np.asarray(scan.intensity, float)
        step = scan.intensity_step_deg
        w = int(round(0.5 / step))
        at = np.round(np.asarray(deg) / step).astype(np.int64)
        idx = (at[:, None] + np.arange(-w, w + 1)[None, :]) % len(v)
        return np.log(np.maximum(v[idx].mean(axis=1), 1.0))

    u, v = level(src, th_s[ii[seen]]), level(dst, bearing[ii[seen]])
    if u.std() <= 0 or v.std() <= 0:
        return None
    return float(np.corrcoef(u, v)[0, 1])


def light_at(target_scan, current_scan, phi_deg, d_mm, cfg):
    """How alike the two scans' line sensors read what the pose (φ, C − T) says is one surface:
    each scan's echoes moved into the other's pose (the nearest per bin, seen where the other
    reads the same range within ``rot_pose_tol``), the intensity at each one's bearing in both
    scans (the mean of the 1° around it), the correlation of their logs, both ways
    averaged (None where fewer than ``echo_light_min_points`` are seen either way). A light
    changed over the whole room scales what each surface reflects alike and moves the
    correlation little; a room's outline turned puts walls of other albedos where the truth's
    were."""
    d = np.asarray(d_mm, float)
    got = [g for g in (_light_one_way(target_scan, current_scan, phi_deg, d, True, cfg),
                       _light_one_way(current_scan, target_scan, phi_deg, d, False, cfg)) if g is not None]
    return float(np.mean(got)) if got else None


def _light_picked(figures, chosen, alt, flag):
    """The light's pick ``chosen`` (its runner-up ``alt`` or None) made the echoes' own figures,
    ``flag`` set True."""
    figures.update({flag: True, "echo_inliers": chosen.inliers,
                    "echo_alternative_inliers": alt.inliers if alt is not None else 0.0,
                    "echo_alternative_deg": alt.phi_deg if alt is not None else None,
                    "echo_deg": chosen.phi_deg})


def _light_agrees(target_scan, current_scan, chosen, each, cfg, figures):
    """The echoes' best pose ``chosen`` that they would refuse (a runner-up laid about as well, or
    no feature to confirm it) is taken where the line sensors agree at it (``light_at``
    ``echo_light_best`` or more) and disagree at every pose of another turn (farther than
    ``rot_distinct_deg``) laid within ``echo_alone_margin`` of it (under ``echo_light_other``):
    the light that stayed says which of the room's outlines is the place. The figures kept
    (``echo_light``, ``echo_light_alternative``, ``echo_light_ok``). Only with
    ``echo_light_best`` > 0."""
    if cfg.echo_light_best <= 0 or target_scan is None or current_scan is None:
        return False
    if "echo_light_ok" in figures:
        return figures["echo_light_ok"]
    here = light_at(target_scan, current_scan, chosen.phi_deg, chosen.d_mm, cfg)
    rivals = [f for f in each if f is not None
              and abs(wrap180(f.phi_deg - chosen.phi_deg)) > cfg.rot_distinct_deg
              and f.inliers >= chosen.inliers - cfg.echo_alone_margin]
    other = [light_at(target_scan, current_scan, f.phi_deg, f.d_mm, cfg) for f in rivals]
    figures["echo_light"] = here
    figures["echo_light_alternative"] = max((o for o in other if o is not None), default=None)
    ok = (here is not None and here >= cfg.echo_light_best and bool(rivals)
          and all(o is not None and o < cfg.echo_light_other for o in other))
    figures["echo_light_ok"] = ok
    return ok


def _light_under_bar(target_scan, current_scan, chosen, each, cfg, figures):
    """Where the echoes' best pose ``chosen`` lays fewer than ``echo_min_inliers`` of them and no
    other rule takes it: of the poses of ``each`` that lay within ``echo_margin`` of it, the one
    where the line sensors agree most (``light_at``), when it lays ``echo_light_under_inliers``
    or more, reads ``echo_light_under_best`` or more and every one of them of another turn
    (farther than ``rot_distinct_deg``) reads ``echo_light_under_gap`` less or under. People
    and a moved box take the truth's echoes, so it lays about as many as the room's outline
    turned, but where the truth's surfaces stand its light is what the target read; at the
    outline turned walls of other albedos stand there. → (the pick, its best distinct
    runner-up or None), with the pick's ``echo_light`` and ``echo_light_ok`` True in
    ``figures`` (the later checks that yield to the light yield to it); None otherwise. Only
    with ``echo_light_under_best`` > 0."""
    if cfg.echo_light_under_best <= 0 or target_scan is None or current_scan is None:
        return None
    near = [f for f in each if f is not None and f.inliers >= chosen.inliers - cfg.echo_margin]
    light = [light_at(target_scan, current_scan, f.phi_deg, f.d_mm, cfg) for f in near]
    if not near or any(v is None for v in light):
        return None
    k = int(np.argmax(light))
    pick, best = near[k], light[k]
    if best < cfg.echo_light_under_best or pick.inliers < cfg.echo_light_under_inliers:
        return None
    if any(v > best - cfg.echo_light_under_gap for f, v in zip(near, light)
           if abs(wrap180(f.phi_deg - pick.phi_deg)) > cfg.rot_distinct_deg):
        return None
    rest = sorted((f for f in each if f is not None and f is not pick and echofit.distinct(f, pick, cfg)),
                  key=lambda f: -f.inliers)
    figures["echo_light"] = best
    figures["echo_light_ok"] = True
    return pick, (rest[0] if rest else None)


def _joint_pick(sc, tc, cc, target_scan, current_scan, each, cfg, figures):
    """Of the fitted poses ``each``, the one the echoes and the light favour together: each
    scored by its net share (``echofit.net_share``: laid less read through what the target saw)
    plus ``echo_joint_light`` × its line sensors' agreement (``_joint_score``), the best when its net share is ``echo_joint_net`` or more, its light
    ``echo_joint_best`` or more, its score leads every distinct pose's (``echofit.distinct``) by
    ``echo_joint_margin``, its pose check is ``rot_min_pose`` or more, each place is in sight
    of the other at it (``_in_sight``) and its edges line up ``echo_floor_edges`` times as often
    as chance or more (``_edge_check``, ``_edge_chance``) → (the fit, its light), else None; the
    figures kept (``echo_joint``, ``echo_joint_alternative``, ``echo_joint_pose``,
    ``echo_joint_edges``). Only with ``echo_joint_margin`` > 0, and not in the echoes' search
    after a refused features' pose (``_echoes_after_refusal``)."""
    if (cfg.echo_joint_margin <= 0 or target_scan is None or current_scan is None
            or figures.get("echo_after_refusal")):
        # (after the features' pose was refused the echoes may lay that same pose, which the
        # score does not weigh against what refused it: room 351013 pair 0, a quarter turn the
        # features fixed on 3.5 pairs with σ_φ 4.4°, came back laid 45 % reading 0.67, 1294 mm
        # off with σ_v 23 mm)
        return None
    fits = [f for f in each if f is not None]
    if not fits:
        return None
    score, light = zip(*(_joint_score(tc, cc, target_scan, current_scan, f, cfg) for f in fits))
    k = int(np.argmax(score))
    best, lit = fits[k], light[k]
    other = max((s for f, s in zip(fits, score) if echofit.distinct(f, best, cfg)), default=None)
    figures["echo_joint"] = score[k]
    figures["echo_joint_alternative"] = other
    if (lit is None or lit < cfg.echo_joint_best
            or score[k] - cfg.echo_joint_light * lit < cfg.echo_joint_net
            or (other is not None and score[k] - other < cfg.echo_joint_margin)):
        return None
    pose = float(sc.pose(best.phi_deg, best.d_mm)) if sc.pose is not None else 0.0
    figures["echo_joint_pose"] = pose
    if pose < cfg.rot_min_pose or not _in_sight(target_scan, current_scan, best.phi_deg, best.d_mm, cfg):
        return None
    # (a pose whose edges line up less often than chance has nothing of the features behind it:
    # in a sparse room the right turn slid 2 m along its plain walls, 914013 pair 1's twin, laid
    # 54 % reading 0.59 with no edge of either scan in place)
    edges = float(_edge_check(sc.tgt, sc.cur, [best.phi_deg], [best.d_mm], cfg)[0])
    chance = _edge_chance(sc.tgt, sc.cur, cfg)
    figures["echo_joint_edges"] = edges
    if edges < cfg.echo_floor_edges * chance and not (
            cfg.echo_joint_bare_net > 0 and score[k] - cfg.echo_joint_light * lit >= cfg.echo_joint_bare_net):
        return None
    return best, lit


def _joint_score(tc, cc, target_scan, current_scan, fit, cfg):
    """A fitted pose's score as the echoes and the light weigh it together: its net share
    (``echofit.net_share``) plus ``echo_joint_light`` × its line sensors' agreement (``light_at``;
    0 where too few points are seen) → (the score, the agreement or None)."""
    light = light_at(target_scan, current_scan, fit.phi_deg, fit.d_mm, cfg)
    return (echofit.net_share(tc, cc, fit, cfg)
            + cfg.echo_joint_light * (light if light is not None else 0.0)), light


def _net_and_light(sc, tc, cc, target_scan, current_scan, each, cfg, figures):
    """Where the echoes leave the pose undecided and every rule before would refuse it: the pose
    the echoes' net share and the light favour together (``_joint_pick``). Neither reading alone
    separates the truth from the room's outline turned (a turned outline may read as little
    through the walls, or its walls be of like albedo), but they fail on different poses: the
    outline turned puts readings past the target's walls or walls of other albedos where the
    truth's stood, seldom neither. → (the pick, its covariance × ``echo_net_sigma_scale``² as
    ``_net_chosen``'s, the best distinct pose by the share laid), its figures kept
    (``echo_joint_lead``, and ``echo_light_ok`` True: the later checks that yield to the light
    yield to it); None otherwise."""
    got = _joint_pick(sc, tc, cc, target_scan, current_scan, each, cfg, figures)
    if got is None:
        return None
    best, lit = got
    fits = [f for f in each if f is not None]
    alt = next((f for f in echofit.ranked_all(fits) if echofit.distinct(f, best, cfg)), None)
    chosen = echofit.EchoFit(best.phi_deg, np.array(best.d_mm, float),
                             best.cov * cfg.echo_net_sigma_scale ** 2, best.inliers)
    figures.update({"echo_joint_lead": True, "echo_light": lit, "echo_light_ok": True,
                    "echo_inliers": chosen.inliers,
                    "echo_alternative_inliers": alt.inliers if alt is not None else 0.0,
                    "echo_alternative_deg": alt.phi_deg if alt is not None else None,
                    "echo_deg": chosen.phi_deg})
    return chosen, alt


def _joint_names(sc, tc, cc, target_scan, current_scan, chosen, each, cfg, figures):
    """Do the echoes and the light together (``_joint_pick``) favour the echoes' chosen pose
    (the same explanation: not ``echofit.distinct``)? The checks that yield to the light
    (``_light_agrees``) yield to this too. Only with ``echo_joint_checks``; kept among the
    figures (``echo_joint_names``)."""
    if not cfg.echo_joint_checks:
        return False
    if "echo_joint_names" not in figures:
        got = _joint_pick(sc, tc, cc, target_scan, current_scan, each, cfg, figures)
        figures["echo_joint_names"] = got is not None and not echofit.distinct(got[0], chosen, cfg)
    return figures["echo_joint_names"]


def _joint_leads(tc, cc, target_scan, current_scan, here, laid, rival, cfg, figures):
    """Does the answer ``here`` (laying ``laid`` of the echoes) lead the pose ``rival`` as
    ``_joint_pick`` weighs them — its net share plus ``echo_joint_light`` × its light leading
    the rival's by ``echo_joint_margin``, its net share ``echo_joint_net`` or more, its light
    ``echo_joint_best`` or more, each place in sight of the other? A check that would refuse it
    for that rival (``_outline_turned``) yields. Only with ``echo_joint_checks`` and not after a
    refused features' pose (as ``_joint_pick``); the two scores kept among the figures
    (``outline_joint``, ``outline_joint_rival``)."""
    if not cfg.echo_joint_checks or cfg.echo_joint_margin <= 0 or figures.get("echo_after_refusal"):
        return False
    lit = light_at(target_scan, current_scan, here.phi_deg, here.d_mm, cfg)
    if lit is None or lit < cfg.echo_joint_best:
        return False
    net = laid - echofit.seen_through(tc, cc, here.phi_deg, here.d_mm, cfg)
    theirs, _ = _joint_score(tc, cc, target_scan, current_scan, rival, cfg)
    mine = net + cfg.echo_joint_light * lit
    figures["outline_joint"], figures["outline_joint_rival"] = mine, theirs
    return (net >= cfg.echo_joint_net and mine - theirs >= cfg.echo_joint_margin
            and _in_sight(target_scan, current_scan, here.phi_deg, here.d_mm, cfg))


def _in_sight(target_scan, current_scan, phi_deg, d_mm, cfg):
    """Does the pose (φ, C − T) leave each place in sight of the other: the target's sonar,
    toward where the pose puts the current place, reads no nearer than it (its farthest reading
    within half a cone, ``fz_r_cone_deg``, of that bearing; none in range reads as far), and the
    current's toward the target place the same? The truth passes but where a thing stands
    between the two places; a room's outline turned often puts the robot beyond a wall."""
    d = np.asarray(d_mm, float)
    dist = float(math.hypot(*d))
    toward_c = math.degrees(math.atan2(d[1], d[0]))
    for scan, bearing in ((target_scan, toward_c), (current_scan, toward_c + 180.0 - float(phi_deg))):
        got = ranges.echoes(scan)
        if got is None:
            return False
        r, _p, ok = got
        n, step = len(r), scan.range_step_deg
        half = int(round(0.5 * cfg.fz_r_cone_deg / step))
        at = int(round((bearing % 360.0) / step))
        idx = np.arange(at - half, at + half + 1) % n
        if not (np.where(ok[idx], r[idx], np.inf) >= dist).any():
            return False
    return True


def _more_translations(sc, starts, cfg, target_scan, current_scan):
    """Where the echoes' fits from the registration's poses (``starts``) leave the pose undecided
    (``echofit.clear`` not met): at each start's φ, the registration's next best translations
    (``ranges.translations``: ``echo_more_translations`` in all, the best one's already fitted,
    each farther than ``echo_distinct_mm`` from every better one) laid by the echoes too → their
    fits (None where one did not converge). People and a moved box lay echoes of their own onto a
    wall, so the best translation of the true φ may be an alias of it along the wall; the truth's
    is then one of the next. [] with ``echo_more_translations`` 1 or less (no other start)."""
    k = cfg.echo_more_translations
    if k <= 1 or not starts:
        return []
    sep = cfg.echo_distinct_mm
    got = ranges.translations(target_scan, current_scan, [h.phi for h in starts], k, sep, cfg)
    if got is None:
        return []
    tc, cc = _clouds(sc, target_scan, current_scan, cfg)
    # (the start's own translation, fitted already, and any within sep_mm of it left out)
    return [echofit.fit(tc, cc, h.phi, d, cfg) for h, ds in zip(starts, got)
            for d in [d for d in ds if math.hypot(*(d - h.d)) > sep][:k - 1]]


def _net_lead(sc, rot, tc, cc, each, cfg, figures):
    """Where the echoes leave the pose undecided and would be refused: each fitted pose's share
    laid less the share it sees through what the target saw (``echofit.seen_through``) — its
    net share. People and a moved box hide the walls behind them from the current scan: at the
    truth their readings are short of the target's walls and count for nothing either way,
    while a wrong pose puts readings past the target's walls too. The pose whose net share is
    ``echo_net_share`` or more and leads every distinct pose's by ``echo_net_margin``, with
    ``rot_min_pairs`` consistent feature pairs or more at it, → (it, the best distinct pose by
    the share laid, for the checks after, the features' fit at it), else None. Only with
    ``echo_net_share`` > 0; the net shares kept among the figures (``echo_net``,
    ``echo_net_alternative``). Not where the features fixed a pose (``rot``): it stands."""
    if cfg.echo_net_share <= 0 or rot.fixed:
        return None
    # (a fit laying under echo_net_share − echo_net_margin can neither reach the share nor come
    # within the margin of a pose that does: its net share is not needed)
    fits = [f for f in each if f is not None
            and f.inliers >= cfg.echo_net_share - cfg.echo_net_margin]
    if not fits:
        return None
    net = [echofit.net_share(tc, cc, f, cfg) for f in fits]
    order = sorted(range(len(fits)), key=lambda i: -net[i])
    best = fits[order[0]]
    other = next((net[i] for i in order[1:] if echofit.distinct(fits[i], best, cfg)), 0.0)
    figures["echo_net"] = net[order[0]]
    figures["echo_net_alternative"] = other
    if net[order[0]] < cfg.echo_net_share or net[order[0]] - other < cfg.echo_net_margin:
        return None
    # a pose no feature pair confirms is the room's outline as often as the truth: on the
    # development rooms a quarter turn of a sparse room so taken was 2.1 m off
    at = _fit_at(sc, best.phi_deg, cfg, guide_mm=best.d_mm)
    figures["echo_net_pairs"] = at[1]["support"] if at is not None else 0.0
    if at is None or at[1]["support"] < cfg.rot_min_pairs:
        return None
    alt = next((f for f in echofit.ranked_all(each) if echofit.distinct(f, best, cfg)), None)
    return best, alt, at


def _net_behind(tc, cc, chosen, each, cfg, figures):
    """The echoes' chosen pose against the other fitted poses (``each``) net of what each reads
    through the target's surfaces (``echofit.seen_through``): a pose distinct from ``chosen``
    whose net share leads the chosen's by ``echo_net_behind_margin`` or more → that pose (the
    chosen is refused: the echoes it lays beyond the others' are a room's outline turned, read
    through walls the target saw), else None. Only poses laying more than the chosen's net share
    can lead it, so only those are read. The figures: ``echo_through`` (the chosen's),
    ``echo_net_other`` (the best distinct net share, or None where none could lead). Only with
    ``echo_net_behind``; the figures always."""
    through = echofit.seen_through(tc, cc, chosen.phi_deg, chosen.d_mm, cfg)
    mine = chosen.inliers - through
    figures["echo_through"] = through
    best, best_net = None, None
    for f in each:
        if f is None or f.inliers <= mine or not echofit.distinct(f, chosen, cfg):
            continue
        net = echofit.net_share(tc, cc, f, cfg)
        if best_net is None or net > best_net:
            best, best_net = f, net
    figures["echo_net_other"] = best_net
    if best_net is not None:
        figures["echo_net_other_deg"] = best.phi_deg
    if cfg.echo_net_behind and best_net is not None and best_net - mine >= cfg.echo_net_behind_margin:
        return best
    return None


def _net_chosen(net, figures, cfg):
    """The pose ``_net_lead`` took and its runner-up, their figures kept as the echoes' own; the
    pose's covariance × ``echo_net_sigma_scale``² (a copy: the fit itself is left as it was).
    Such a pose lays under half of the echoes or about as many as another, and the residuals of
    those it lays say less than they do where it leads clearly: on the development rooms its φ
    erred by up to 3.4° where its σ said a few tenths."""
    chosen, alt, _at = net
    chosen = echofit.EchoFit(chosen.phi_deg, np.array(chosen.d_mm, float),
                             chosen.cov * cfg.echo_net_sigma_scale ** 2, chosen.inliers)
    figures["echo_net_lead"] = True
    figures.update({"echo_inliers": chosen.inliers,
                    "echo_alternative_inliers": alt.inliers if alt is not None else 0.0,
                    "echo_alternative_deg": alt.phi_deg if alt is not None else None,
                    "echo_deg": chosen.phi_deg})
    return chosen, alt


def _pooled(sc, echo, cfg, kept, figures):
    """The echoes' best pose ``echo`` lays fewer than ``echo_min_inliers`` of them but
    ``echo_pooled_inliers`` or more, and the features at it confirm it as they would any echoes'
    pose: ``echo_confirm_pairs`` or more consistent pairs matched at it, and its edges predicting
    the other scan's ``echo_alone_edges`` times as often as chance (``_edge_chance``) or more.
    People and a moved box take a quarter of the echoes a sparse room's pose lays; the features
    that stayed still say where it is. The features' fit at the pose is appended to ``kept`` for
    the checks that follow, the edge check kept among the figures (``echo_pooled_edges``). Only
    with ``echo_pooled_inliers`` > 0."""
    if cfg.echo_pooled_inliers <= 0 or echo.inliers < cfg.echo_pooled_inliers:
        return False
    at = _fit_at(sc, echo.phi_deg, cfg, guide_mm=echo.d_mm)
    kept.append(at)
    if at is None or at[1]["support"] < cfg.echo_confirm_pairs:
        return False
    edges = float(_edge_check(sc.tgt, sc.cur, [echo.phi_deg], [echo.d_mm], cfg)[0])
    figures["echo_pooled_edges"] = edges
    return edges >= cfg.echo_alone_edges * _edge_chance(sc.tgt, sc.cur, cfg)


def _far_lead(sc, echo, echo_alt, cfg, figures):
    """The echoes' best pose ``echo`` lays fewer than ``echo_min_inliers`` of them but
    ``echo_far_inliers`` or more, puts the robot ``echo_far_mm`` or more from the place, leads
    every distinct pose (``echo_alt``) by ``echo_margin`` and its edges predict the other scan's
    ``echo_alone_edges`` times as often as chance or more (no pair need be matched at it). From
    a metre or more away each scan sees walls the other does not, and people or a moved box take
    more of the echoes the two scans share, so the truth lays fewer of them than from near
    (``echo_near_share_per_m``); the room's outline turned, which lays them nearly as well, is
    what the lead and the edges keep out. The edge check kept among the figures
    (``echo_far_edges``). Only with ``echo_far_inliers`` > 0."""
    if cfg.echo_far_inliers <= 0 or echo.inliers < cfg.echo_far_inliers:
        return False
    if math.hypot(*echo.d_mm) < cfg.echo_far_mm:
        return False
    if echo.inliers - (echo_alt.inliers if echo_alt is not None else 0.0) < cfg.echo_margin:
        return False
    edges = float(_edge_check(sc.tgt, sc.cur, [echo.phi_deg], [echo.d_mm], cfg)[0])
    figures["echo_far_edges"] = edges
    return edges >= cfg.echo_alone_edges * _edge_chance(sc.tgt, sc.cur, cfg)


def _confirmed_of_two(sc, echo, echo_alt, cfg, kept, figures):
    """Of the echoes' best pose ``echo`` and a distinct runner-up ``echo_alt`` that lay about as
    many of them (within ``echo_margin``; both ``echo_min_inliers`` or more), the one the features
    confirm — ``echo_confirm_pairs`` or more consistent pairs matched at it and its edges
    predicting the other scan's ``echo_alone_edges`` times as often as chance or more — where the
    other has fewer than ``echo_confirm_pairs`` pairs at it: → that pose, or None. The features'
    fit at the pose returned is put first in ``kept`` for the checks that follow; both poses'
    pairs are kept among the figures (``echo_two_pairs``). Only with ``echo_confirm_of_two``."""
    if not cfg.echo_confirm_of_two or echo_alt is None or echo_alt.inliers < cfg.echo_min_inliers:
        return None
    at_b = kept[0] if kept else _fit_at(sc, echo.phi_deg, cfg, guide_mm=echo.d_mm)
    at_a = _fit_at(sc, echo_alt.phi_deg, cfg, guide_mm=echo_alt.d_mm)
    pb = at_b[1]["support"] if at_b is not None else 0.0
    pa = at_a[1]["support"] if at_a is not None else 0.0
    figures["echo_two_pairs"] = (pb, pa)
    edges = _edge_check(sc.tgt, sc.cur, [echo.phi_deg, echo_alt.phi_deg], [echo.d_mm, echo_alt.d_mm], cfg)
    bar = cfg.echo_alone_edges * _edge_chance(sc.tgt, sc.cur, cfg)
    for mine, other, at, pose in ((pb, pa, at_b, echo), (pa, pb, at_a, echo_alt)):
        k = 0 if pose is echo else 1
        if mine >= cfg.echo_confirm_pairs and float(edges[k]) >= bar and other < cfg.echo_confirm_pairs:
            kept[:] = [at]
            return pose
    return None


def _light_pick_tie(chosen, alt, figures, cfg):
    """A pose the light took under the bar (``_light_under_bar``) whose runner-up is the same turn
    (within ``rot_distinct_deg``) with C − T elsewhere: the light asks only that the other turns
    read it less, so between two positions of one turn, each laying under half the echoes, it
    chose on little. Their difference joins σ (``echo_tie_spread_mm``, ``_tie_spread``), as
    where the edges chose between two such positions. Only with ``echo_light_pick_tie``."""
    if (cfg.echo_light_pick_tie and alt is not None
            and abs(wrap180(alt.phi_deg - chosen.phi_deg)) <= cfg.rot_distinct_deg):
        tie = np.asarray(chosen.d_mm, float) - np.asarray(alt.d_mm, float)
        figures["echo_tie_spread_mm"] = float(math.hypot(*tie))


def _tie_spread(chosen, alt):
    """An echoes' pose chosen over a runner-up of the same turn (within ``rot_distinct_deg``)
    whose C − T lies elsewhere, the two laying about as many echoes (``_edges_break_tie``): the
    echoes hold the turn but not the position along the line between the two — a room that
    repeats along a wall lays its echoes from anywhere along it, and the truth may lie beyond
    either. Their difference joins the chosen pose's σ along its direction, as a second reading
    does (``EchoFit.disagreement_mm``; the larger of the two where the features' pairs gave one
    already), so the answer says how far along that line it is known."""
    tie = np.asarray(chosen.d_mm, float) - np.asarray(alt.d_mm, float)
    have = chosen.disagreement_mm
    if have is None or math.hypot(*tie) > math.hypot(*np.asarray(have, float)):
        chosen.disagreement_mm = tie


def _corroborating_reading(chosen, fit, figures, cfg):
    """The features' own best fit (``fit``), the same explanation as the echoes' pose ``chosen``
    that it corroborates (``_corroborated``), is a second reading of C − T from the features'
    bearings: where it differs from the echoes' by more than their combined σ allows
    (``echofit.conflict``), the difference joins the chosen pose's σ along its direction (the
    larger where another reading gave one already), as the features' fit at the echoes' pose
    does (``_disagreement``). Each reading, short of its own margin, holds φ a few degrees off
    the other's; the echoes' C − T turns with their φ. Only with ``echo_corroborated_reading``."""
    diff = np.asarray(chosen.d_mm, float) - np.asarray(fit["d_mm"], float)
    figures["echo_corroborated_mm"] = float(math.hypot(*diff))
    if not cfg.echo_corroborated_reading:
        return
    both = chosen.d_cov(cfg) + np.asarray(fit["cov"], float)[1:, 1:] * cfg.rot_sigma_scale ** 2
    have = chosen.disagreement_mm
    if echofit.conflict(diff, both, cfg) and (
            have is None or math.hypot(*diff) > math.hypot(*np.asarray(have, float))):
        chosen.disagreement_mm = diff


def _edges_alone(sc, echo, echo_alt, edges, chance, lead, figures, cfg):
    """An echoes' pose that nothing but the echoes holds (no pair, not named by the features)
    leading a distinct runner-up ``echo_alt`` by ``echo_margin`` or more (``lead``) but less than
    ``echo_alone_margin``: its edges (``edges``) predict the other scan's ``echo_alone_edges``
    times as often as chance (``chance``) or more, the runner-up's fewer than ``echo_edge_chance``
    times — the room's outline turned lays the echoes nearly as well, but moves no edge into
    place. The runner-up's edges kept among the figures. Only with ``echo_alone_edges`` > 0."""
    if cfg.echo_alone_edges <= 0 or echo_alt is None or lead < cfg.echo_margin:
        return False
    if edges < cfg.echo_alone_edges * chance:
        return False
    return _alt_edges(sc, echo_alt, figures, cfg) < cfg.echo_edge_chance * chance


def _alt_edges_lead(sc, chosen, edges, alt, figures, cfg):
    """True where the echoes' runner-up ``alt`` — another turn (farther than
    ``rot_distinct_deg``) that they lay nearly as well as their best ``chosen`` (within
    ``echo_alone_margin``) — moves more of the features' edges into place than the best does
    (``edges``, its edge check), and
    at least ``echo_tiebreak_edges`` times as often as chance: the edges would break the tie for
    it. Neither the best's small lead nor two weak readings agreeing on it (``_corroborated``)
    outweigh that. Only with ``echo_runner_up_edges``; both edge checks kept among the
    figures."""
    if (not cfg.echo_runner_up_edges or alt is None
            or abs(wrap180(alt.phi_deg - chosen.phi_deg)) <= cfg.rot_distinct_deg
            or chosen.inliers - alt.inliers >= cfg.echo_alone_margin):
        return False
    other = _alt_edges(sc, alt, figures, cfg)
    figures["echo_edges_agreement"] = edges
    return other > edges and other >= cfg.echo_tiebreak_edges * _edge_chance(sc.tgt, sc.cur, cfg)


def _alt_edges(sc, alt, figures, cfg):
    """The edge check at the echoes' runner-up pose ``alt``, computed once and kept among the
    figures (``echo_alternative_edges_agreement``)."""
    other = figures.get("echo_alternative_edges_agreement")
    if other is None:
        other = float(_edge_check(sc.tgt, sc.cur, [alt.phi_deg], [alt.d_mm], cfg)[0])
        figures["echo_alternative_edges_agreement"] = other
    return other


def _edges_break_tie(sc, echo, echo_alt, cfg, kept):
    """The echoes' best pose ``echo`` and a distinct runner-up ``echo_alt`` lay about as many of
    them (within ``echo_margin``), but the features tell them apart: at least ``rot_min_pairs``
    consistent pairs at the best, whose edges predict the other scan's ``echo_tiebreak_edges``
    times as often as chance (``_edge_chance``) or more, while the runner-up's edges stay below
    ``echo_edge_chance`` times chance — the runner-up is a half or quarter turn of the room's
    outline that nothing but the outline supports. The features' fit at the best is appended to
    ``kept`` for the checks that follow. Only with ``echo_tiebreak_edges`` > 0."""
    if cfg.echo_tiebreak_edges <= 0 or echo_alt is None:
        return False
    at = _fit_at(sc, echo.phi_deg, cfg, guide_mm=echo.d_mm)
    kept.append(at)
    if at is None or at[1]["support"] < cfg.rot_min_pairs:
        return False
    edges = _edge_check(sc.tgt, sc.cur, [echo.phi_deg, echo_alt.phi_deg], [echo.d_mm, echo_alt.d_mm], cfg)
    chance = _edge_chance(sc.tgt, sc.cur, cfg)
    return (float(edges[0]) >= cfg.echo_tiebreak_edges * chance
            and float(edges[1]) < cfg.echo_edge_chance * chance)


def _corroborated(rot, echo, echo_alt, cfg):
    """The features' best explanation, refused (its lead over a distinct alternative below
    ``rot_margin``, or its evidence below ``rot_min_evidence``) but held on ``rot_min_pairs`` or more
    consistent pairs (no fewer than its runner-up's) with a pose check of ``rot_min_pose`` or more,
    is the same explanation as the
    echoes' best fit ``echo`` (φ within ``rot_distinct_deg``, C − T within ``echo_distinct_mm``),
    which lays ``echo_min_inliers`` or more of the echoes but leads its runner-up ``echo_alt`` by
    less than ``echo_margin``; and the two runners-up are different poses (φ farther apart than
    ``rot_distinct_deg``). The two readings are independent (the features' bearings and
    intensities, the echoes' surfaces) and each one's doubt lies elsewhere, so together they tell;
    where both doubt the same pose (a symmetric corridor's half turn) they do not. Only with
    ``echo_corroborate`` (docs/ROTATION.md)."""
    if not cfg.echo_corroborate or rot.fixed or rot.translation_mm is None:
        return False
    phi = rot.evidence.get("chosen_deg")
    if phi is None or rot.support < cfg.rot_min_pairs:
        return False
    if rot.evidence.get("pose_agreement", 1.0) < cfg.rot_min_pose:
        return False
    if rot.alternative_deg is not None and rot.alternative_support > rot.support:
        return False  # the features are split: their runner-up holds more pairs
    if (echo_alt is not None and rot.alternative_deg is not None
            and abs(wrap180(echo_alt.phi_deg - rot.alternative_deg)) <= cfg.rot_distinct_deg):
        return False  # both readings doubt the same other pose
    feat = echofit.EchoFit(float(phi), np.asarray(rot.translation_mm, float), echo.cov, echo.inliers)
    return echo.inliers >= cfg.echo_min_inliers and not echofit.distinct(echo, feat, cfg)


def _same_turn_reading(sc, echo, fits, pairs, edges, figures, cfg):
    """A fit of the features' own (``fits``) at the echoes' pose's turn (within
    ``rot_distinct_deg``) with C − T elsewhere (farther than ``echo_distinct_mm``) that holds
    ``echo_same_turn_pairs`` or more consistent pairs, more than the echoes' pose does
    (``pairs``), and lines up at least as many of the features' edges as it (``edges``, its edge
    check) is a second reading of where the robot stands at that turn: people and a moved box
    take a third of the echoes, the rest lay the room's outline a few hundred millimetres along a
    wall from the truth, and the features matched with no guide find the place. The echoes
    cannot tell which, so the farthest such fit's difference joins the pose's σ along its
    direction (``EchoFit.disagreement_mm``, the larger where another reading gave one already).
    The figures: ``echo_same_turn_mm``, ``echo_same_turn_pairs`` and ``echo_same_turn_edges``,
    that fit's distance, pairs and edge check. 0 pairs: off."""
    if cfg.echo_same_turn_pairs <= 0 or not fits:
        return
    here = np.asarray(echo.d_mm, float)
    tie, most, lined = None, 0.0, 0.0
    for f in fits:
        if abs(wrap180(f[0] - echo.phi_deg)) > cfg.rot_distinct_deg:
            continue
        n = f[1]["support"]
        diff = here - np.asarray(f[1]["d_mm"], float)
        if (n < cfg.echo_same_turn_pairs or n <= pairs
                or math.hypot(*diff) <= cfg.echo_distinct_mm
                or (tie is not None and math.hypot(*diff) <= math.hypot(*tie))):
            continue
        got = float(_edge_check(sc.tgt, sc.cur, [float(f[0])], [np.asarray(f[1]["d_mm"], float)], cfg)[0])
        if got >= edges:
            tie, most, lined = diff, n, got
    if tie is None:
        return
    figures["echo_same_turn_mm"] = float(math.hypot(*tie))
    figures["echo_same_turn_pairs"] = float(most)
    figures["echo_same_turn_edges"] = lined
    _widened(echo, tie)


def _disagreement(echo, fit, figures, cfg):
    """The features' fit ``fit`` at the echoes' pose is a second reading of C − T: where the two
    differ by more than ``echo_conflict_sigmas`` of their combined σ (the echoes' and the fit's
    own, χ²-scaled), the difference joins the echoes' σ along its direction."""
    diff = np.asarray(echo.d_mm, float) - np.asarray(fit["d_mm"], float)
    both = echo.d_cov(cfg) + np.asarray(fit["cov"], float)[1:, 1:] * cfg.rot_sigma_scale ** 2
    figures["echo_disagreement_mm"] = float(math.hypot(*diff))
    if echofit.conflict(diff, both, cfg):
        echo.disagreement_mm = diff


def _decide(sc, fits, cfg, prior, n_tried, warm=False, edges=True, choice=None):
    """Stage 3 on the fits: the choice (``edges``: as ``_choose`` takes it; ``choice``: its
    answer on these fits, when taken already), the chosen pose matched once more at its fitted
    pose and fitted to its fixed point, and the ``Rotation`` (or why none)."""
    if not fits:
        return unfixed("too few matched pairs to fix the rotation", n_tried)
    chosen, alt, figures = _choose(sc, fits, cfg, edges) if choice is None else choice
    # the same fit chosen again (once the range profiles' poses have joined) has the same final fit
    final = next((got for f, pr, got in sc.finals if f is chosen and pr == prior), False)
    if final is False:
        final = _fit_at(sc, chosen[0], cfg, guide_mm=chosen[1]["d_mm"], prior=prior, settle=True,
                        warm=warm)
        if final is None or final[1]["support"] < 0.9 * chosen[1]["support"]:
            final = _fit_pairs(sc, chosen[0], *chosen[2], cfg, prior=prior, settle=True)
        sc.finals.append((chosen, prior, final))
    return _result(final if final is not None else chosen, alt, figures, cfg, prior, n_tried)


def _range_hypotheses(reg, cfg, near=False, n=None):
    """The poses the range profiles' registration proposes (``reg``: ``ranges.register``'s) as
    hypotheses to fit: its strongest ``rot_range_poses`` distinct φ (or ``n``), each with its
    translation; ``near``: the one best pose of a registration made near a chosen φ."""
    if reg is None:
        return []
    phis, score, ds = reg
    if near:
        k = int(np.argmax(score))
        return [_Peak(float(phis[k]), 1.0, ds[k], None)]
    step = 360.0 / len(phis)
    out = []
    for phi, share in _peaks(score, step, cfg.rot_range_poses if n is None else n, cfg.rot_peak_sep_deg):
        k = int(round(phi / step)) % len(phis)
        out.append(_Peak(phi, share, ds[k], None))
    return out


def _range_spread(reg, phi, cfg):
    """|φ − the registration's φ|: its best φ within ``rot_distinct_deg`` of ``phi``, between grid
    steps by the parabola through the best and its two neighbours (degrees); None when no φ of the
    registration lies that near."""
    phis, score, _ds = reg
    off = np.abs((phis - phi + 180.0) % 360.0 - 180.0)
    idx = np.nonzero(off <= cfg.rot_distinct_deg)[0]
    if len(idx) == 0:
        return None
    k = int(idx[np.argmax(score[idx])])
    best = float(phis[k])
    step = cfg.rot_range_step_deg
    lo = np.nonzero(np.abs((phis - (best - step) + 180.0) % 360.0 - 180.0) < 1e-6)[0]
    hi = np.nonzero(np.abs((phis - (best + step) + 180.0) % 360.0 - 180.0) < 1e-6)[0]
    if len(lo) and len(hi):
        s0, s1, s2 = float(score[lo[0]]), float(score[k]), float(score[hi[0]])
        curv = s0 - 2.0 * s1 + s2
        if curv < 0:
            best += float(np.clip(0.5 * (s0 - s2) / curv * step, -0.5 * step, 0.5 * step))
    return abs(float(wrap180(best - phi)))


def _result(chosen, alt, figures, cfg, prior, n_tried):
    """The ``Rotation`` of the chosen fit, or no rotation and the reason: fewer than
    ``rot_min_pairs`` consistent pairs, evidence below ``rot_min_evidence``, a pose check below
    ``rot_min_pose`` (where the scans carry range profiles), or an alternative whose
    evidence comes within ``rot_margin`` of the chosen's (the better of two weak explanations is no
    answer)."""
    phi, fit, (ic, it) = chosen
    top = fit["support"]
    alt_deg = alt[0] if alt else None
    alt_support = alt[1]["support"] if alt else 0.0
    # the fit's own σ, and the disagreement left with a nearby fit about as well supported
    sigma = math.hypot(math.sqrt(max(float(fit["cov"][0, 0]), 0.0)) * cfg.rot_sigma_scale,
                       figures.get("near_spread_deg", 0.0))
    # the pairs the fit gives no weight are set aside (reported as rejected) unless matching is
    # the paper's steps alone (match_consensus_tol_mm 0: no consensus check of any kind)
    keep = fit["weights"] > 0 if cfg.match_consensus_tol_mm > 0 else np.ones(len(ic), bool)
    drop = fit.get("dropped") or (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
    rejected = tuple(np.concatenate([a, b]) for a, b in zip(drop, (ic[~keep], it[~keep],
                                                                   fit["off_mm"][~keep])))
    rot = Rotation(phi_deg=phi, sigma_deg=sigma, fixed=True, support=top, alternative_deg=alt_deg,
                   alternative_support=alt_support, candidates=n_tried, pairs=(ic[keep], it[keep]),
                   rejected=rejected, evidence=figures,
                   translation_mm=np.asarray(fit["d_mm"], float), fit=fit)
    if prior is not None and prior[1] <= 0.0:
        rot.phi_deg, rot.sigma_deg = prior[0], 0.0  # held, not fitted
    margin = figures["evidence"] - figures["alternative_evidence"]
    if top < cfg.rot_min_pairs:
        rot.fixed = False
        rot.reason = ("only %.1f consistent matched pair(s): too few to fix the rotation" % top)
    elif prior is None and figures["evidence"] < cfg.rot_min_evidence:
        rot.fixed = False
        rot.reason = ("too little in common to fix the rotation: the best explanation (%.1f°) keeps"
                      " %.1f consistent pairs%s" % (
                          phi, top, "" if "pose_agreement" not in figures else
                          " and %.0f %% of the range profiles agree" % (100 * figures["pose_agreement"])))
    elif prior is None and figures.get("pose_agreement", 1.0) < cfg.rot_min_pose:
        rot.fixed = False
        rot.reason = ("too little in common to fix the rotation: the best explanation (%.1f°, %.1f"
                      " consistent pairs) moves only %.0f %% of the range profiles into place"
                      % (phi, top, 100 * figures["pose_agreement"]))
    elif prior is None and alt is not None and margin < cfg.rot_margin:
        rot.fixed = False
        rot.reason = ("two rotations explain the scans about equally well (%.1f° with %.1f consistent"
                      " pairs, %.1f° with %.1f%s): the scans cannot fix the rotation (too few"
                      " landmarks in common, or a symmetric place)"
                      % (phi, top, alt_deg, alt_support,
                         "" if "pose_agreement" not in figures else
                         "; %.0f %% and %.0f %% of the range profiles agree"
                         % (100 * figures["pose_agreement"],
                            100 * (figures["alternative_pose_agreement"] or 0.0))))
    if not rot.fixed:
        figures["chosen_deg"] = phi  # the better of the two (homing explores between them)
        rot.phi_deg = rot.sigma_deg = None
        rot.pairs = rot.rejected = None
    return rot


def echo_poses(target_scan, current_scan, cfg=DEFAULT):
    """The poses the echoes lay best where nothing else need be known: the range profiles'
    registration's strongest ``rot_range_poses`` poses (``ranges.register``), each laid by the
    echoes point by point (``echofit.fit``); distinct ones only (``echofit.distinct``), the most
    points laid first. [] without range profiles or echoes. Not an answer — ``estimate`` decides
    whether one of them fixes the pose —: where nothing does, a way to look (the homing loop
    explores towards the best one's home direction)."""
    tc, cc = echofit.cloud(target_scan, cfg), echofit.cloud(current_scan, cfg)
    if tc is None or cc is None or cfg.rot_range_poses <= 0:
        return []
    starts = _range_hypotheses(ranges.register(target_scan, current_scan, cfg), cfg)
    return _distinct_fits(echofit.fitted(tc, cc, [(h.phi, h.d) for h in starts], cfg), cfg)


def _distinct_fits(fits, cfg):
    """Of fits in order, each one distinct (``echofit.distinct``) from every one kept before it."""
    out = []
    for f in fits:
        if all(echofit.distinct(f, g, cfg) for g in out):
            out.append(f)
    return out
