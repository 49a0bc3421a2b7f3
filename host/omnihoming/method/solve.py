"""The homing pipeline: match → fuzzify → α-cuts → centre of area → fusion (paper §2.4–§3.4).

``solve(target, current, mode)`` takes two scans (``Scan``, a list of ``Feature`` or
``match.feature_arrays`` dicts) and returns a ``Solution``: the vector from the target place to the
current place (l, α), the homing heading α + 180°, an uncertainty, and every matched pair with its
inputs and cuts — everything ``homing solve --json`` prints. When the pairs cannot support an answer
(no matches, every bearing undefined) the solution says so (``answerable`` false, ``reason``) and
carries no numbers.

Modes:

* ``measured``  — crisp eq. 3.1 on the measured values, fused by eq. 3.6 (paper Table 1, column 1);
* ``singleton`` — the fuzzy path with zero spreads (column 2);
* ``fuzzy``     — the full fuzzy path (column 3);
* ``robust``    — beyond the paper: each pair's vector from the centroids of its fuzzy inputs, with
  a covariance from their spreads, fused by robust (Tukey-reweighted) generalised least squares.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from omnihoming.errors import BadInput
from omnihoming.method import fusion, fuzzify, fuzzy
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import pair_polar, pair_vectors_mm
from omnihoming.method.match import feature_arrays, match

MODES = ("fuzzy", "singleton", "measured", "robust")
PAPER_MODES = ("measured", "singleton", "fuzzy")

_SQRT6 = math.sqrt(6.0)


@dataclass
class PairResult:
    current: int  # index into the current scan's features
    target: int  # index into the target scan's features
    l_mm: float
    alpha_deg: float | None  # None: the pair says nothing about bearing (its l-cut holds 0)
    weight: float
    inputs: dict  # r_t, r_c, theta_t, theta_c: [m, a, b] (mm, degrees)
    l_cuts: list  # [[level, lo, hi], ...]
    alpha_cuts: list  # [[level, lo, hi], ...] unwrapped around the core; omitted levels undefined

    def to_json(self):
        return {
            "current": self.current, "target": self.target, "l_mm": _r(self.l_mm),
            "alpha_deg": _r(self.alpha_deg), "weight": _r(self.weight), "inputs": self.inputs,
            "l_cuts": self.l_cuts, "alpha_cuts": self.alpha_cuts,
        }


@dataclass
class Solution:
    mode: str
    l_mm: float | None
    alpha_deg: float | None
    home_heading_deg: float | None
    answerable: bool
    reason: str | None
    uncertainty: dict
    pairs: list = field(default_factory=list)
    n_current: int = 0
    n_target: int = 0

    def to_json(self):
        return {
            "l_mm": _r(self.l_mm),
            "alpha_deg": _r(self.alpha_deg),
            "home_heading_deg": _r(self.home_heading_deg),
            "mode": self.mode,
            "answerable": self.answerable,
            "reason": self.reason,
            "uncertainty": {k: _r(v) if isinstance(v, float) else v for k, v in self.uncertainty.items()},
            "features": {"current": self.n_current, "target": self.n_target},
            "pairs": [p.to_json() for p in self.pairs],
        }


def _r(v, nd=4):
    if v is None:
        return None
    v = float(v)
    return round(v, nd) if math.isfinite(v) else None


def as_arrays(scan):
    """A scan (``Scan``, a list of ``Feature`` or ``feature_arrays`` dict) as feature arrays."""
    if isinstance(scan, dict):
        return scan
    features = getattr(scan, "features", scan)
    return feature_arrays(features or [])


def levels_for(cfg):
    return np.linspace(0.0, 1.0, cfg.levels)


def fuzzy_pairs(numbers, cfg=DEFAULT):
    """Cuts and COA of l̃ and α̃ (eq. 3.2, §3.2–3.3) for fuzzified pairs.

    Returns (l_coa, α_coa (NaN when undefined at every level), levels, l_lo, l_hi, a_lo, a_hi,
    a_defined), the cut arrays of shape (n_pairs, n_levels).
    """
    # fuzzy.py takes (P, 3) arrays of (m, a, b).
    r_t, r_c, th_t, th_c = (np.stack(x, axis=1) for x in numbers)
    levels = levels_for(cfg)
    l_lo, l_hi, a_lo, a_hi, a_def = fuzzy.pair_cuts(r_t, r_c, th_t, th_c, levels)
    l_coa = np.asarray(fuzzy.coa(levels, l_lo, l_hi), float)
    a_coa = np.asarray(fuzzy.coa_angle(levels, a_lo, a_hi, a_def), float)
    return l_coa, a_coa, levels, l_lo, l_hi, a_lo, a_hi, a_def


def _tri_list(number, k):
    return [_r(number[0][k]), _r(number[1][k]), _r(number[2][k])]


def _sigma(number):
    """σ of a triangular number, as a symmetric triangle of half-width (a + b)/2."""
    return (np.asarray(number[1]) + np.asarray(number[2])) / (2.0 * _SQRT6)


def solve(target, current, mode="fuzzy", cfg=DEFAULT, pairs=None, details=True, engine=None):
    """The homing vector from ``target`` to ``current`` (see the module docstring).

    ``pairs`` = (current indices, target indices) skips matching (the table compares modes on the
    same pairs); ``details`` false skips building the per-pair JSON lists (the bench's timed path).
    ``engine(r_t, r_c, theta_t, theta_c, levels) -> (l, alpha)`` (inputs (P, 3) arrays) replaces our
    exact cuts + COA by a peer's (``omnihoming.peers``), for the bench; it implies ``details`` false.
    """
    if mode not in MODES:
        raise BadInput("unknown mode %r (choose from %s)" % (mode, ", ".join(MODES)))
    tgt = as_arrays(target)
    cur = as_arrays(current)
    ic, it = match(cur, tgt, cfg) if pairs is None else (np.asarray(pairs[0], int), np.asarray(pairs[1], int))
    n = len(ic)
    if n == 0:
        return _unanswerable(mode, "no feature of the current scan matches the target scan",
                             cur, tgt)
    numbers = fuzzify.fuzzify_pairs(cur, tgt, ic, it, cfg)
    if mode in ("measured", "singleton"):
        numbers = tuple(fuzzify.singleton(x) for x in numbers)
    r_t, r_c, th_t, th_c = numbers
    cuts = None
    if engine is not None and mode != "measured":
        details = False
        l_pair, a_pair = (np.asarray(x, float) for x in engine(
            *(np.stack(x, axis=1) for x in numbers), levels_for(cfg)))
        a_pair = a_pair % 360.0
        l_sig = a_sig = None
    elif mode == "measured":
        l_pair, a_pair = pair_polar(r_t[0], r_c[0], th_t[0], th_c[0])
        l_sig = a_sig = None
    else:
        cuts = fuzzy_pairs(numbers, cfg)
        l_pair, a_pair = cuts[0], cuts[1] % 360.0
        levels, l_lo, l_hi, a_lo, a_hi, a_def = cuts[2:]
        # Each pair's own spread: the support W of the triangle with the same area as the cuts
        # (W = 2∫width dh), as σ = W / (2√6). A level whose α-cut is undefined (its l-cut holds 0)
        # counts as the whole circle, so a bearing defined only near the core is weak, not strong.
        l_sig = 2.0 * np.trapezoid(l_hi - l_lo, levels, axis=1) / (2.0 * _SQRT6)
        a_width = np.where(a_def, a_hi - a_lo, 360.0)
        a_sig = np.where(a_def.any(axis=1), 2.0 * np.trapezoid(a_width, levels, axis=1) / (2.0 * _SQRT6),
                         np.nan)
    weights = fusion.paper_weights(r_t[0], r_c[0], th_t[0], th_c[0], cfg)
    if mode == "robust":
        # Each pair's vector from the centroids of its fuzzy inputs (m + (b − a)/3), not from the
        # COA of l̃ and α̃: |v| ≥ 0 biases the COA of a short l̃ upwards, the centroids are not.
        cen = [x[0] + (x[2] - x[1]) / 3.0 for x in (r_t, r_c, th_t, th_c)]
        vec = pair_vectors_mm(*cen)
        covs = fusion.pair_covariances(r_t[0], r_c[0], th_t[0], th_c[0],
                                       (_sigma(r_t), _sigma(r_c), _sigma(th_t), _sigma(th_c)),
                                       floor_mm=cfg.robust_sigma_floor_mm)
        ans, weights = fusion.fuse_robust(vec, covs, cfg)
    else:
        ans = fusion.fuse_paper(l_pair, a_pair, weights, l_sig, a_sig,
                                spread_weights=(mode == "fuzzy" and cfg.fuse_spread_weights))
    pair_list = []
    if details:
        for k in range(n):
            inputs = {"r_t": _tri_list(r_t, k), "r_c": _tri_list(r_c, k),
                      "theta_t": _tri_list(th_t, k), "theta_c": _tri_list(th_c, k)}
            if cuts is None:
                l_c = [[1.0, _r(l_pair[k]), _r(l_pair[k])]]
                a_c = [] if not np.isfinite(a_pair[k]) else [[1.0, _r(a_pair[k]), _r(a_pair[k])]]
            else:
                l_c = [[_r(levels[q]), _r(l_lo[k, q]), _r(l_hi[k, q])] for q in range(len(levels))]
                a_c = [[_r(levels[q]), _r(a_lo[k, q]), _r(a_hi[k, q])]
                       for q in range(len(levels)) if a_def[k, q]]
            pair_list.append(PairResult(
                current=int(ic[k]), target=int(it[k]), l_mm=float(l_pair[k]),
                alpha_deg=float(a_pair[k]) if np.isfinite(a_pair[k]) else None,
                weight=float(weights[k]), inputs=inputs, l_cuts=l_c, alpha_cuts=a_c))
    alpha = ans["alpha_deg"]
    unc = {k: ans[k] for k in ("l_sigma_mm", "alpha_sigma_deg", "agreement", "pairs_used",
                               "pairs_effective")}
    unc["pairs_matched"] = n
    return Solution(
        mode=mode, l_mm=ans["l_mm"], alpha_deg=alpha,
        home_heading_deg=None if alpha is None else (alpha + 180.0) % 360.0,
        answerable=ans["answerable"], reason=ans["reason"], uncertainty=unc, pairs=pair_list,
        n_current=len(cur["theta_deg"]), n_target=len(tgt["theta_deg"]))


def _unanswerable(mode, reason, cur, tgt):
    unc = {"l_sigma_mm": None, "alpha_sigma_deg": None, "agreement": 0.0, "pairs_used": 0,
           "pairs_effective": 0.0, "pairs_matched": 0}
    return Solution(mode=mode, l_mm=None, alpha_deg=None, home_heading_deg=None, answerable=False,
                    reason=reason, uncertainty=unc, n_current=len(cur["theta_deg"]),
                    n_target=len(tgt["theta_deg"]))
