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
from omnihoming.method import echofit, fusion, fuzzify, fuzzy
from omnihoming.method import rotation as rotation_mod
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
    alpha_cuts: list  # [[level, lo, hi], ...] unwrapped around the core, whose middle is in [0, 360)
    #                   like alpha_deg (so lo may be below 0, hi above 360); omitted levels undefined

    def to_json(self):
        return {
            "current": self.current, "target": self.target, "l_mm": _r(self.l_mm),
            "alpha_deg": _r(self.alpha_deg), "weight": _r(self.weight), "inputs": self.inputs,
            "l_cuts": self.l_cuts, "alpha_cuts": self.alpha_cuts,
        }


def _alpha_cut_list(levels, lo, hi, defined):
    """A pair's α-cuts as ``[[level, lo, hi], ...]`` (defined levels only), unwrapped around the
    core and shifted by whole turns so that the core's middle lies in [0°, 360°), the range of
    every bearing the solver reports."""
    qs = [q for q in range(len(levels)) if defined[q]]
    if not qs:
        return []
    top = max(qs, key=lambda q: levels[q])
    shift = 360.0 * math.floor((lo[top] + hi[top]) / 2.0 / 360.0)
    return [[_r(levels[q]), _r(lo[q] - shift), _r(hi[q] - shift)] for q in qs]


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
    rotation: object = None  # rotation.Rotation: φ of the current frame against the target's
    here: bool = False  # the places coincide within the uncertainty: a distance, no bearing
    #: features matched in appearance and set aside because their vector disagrees with the
    #: answer (a moved box, a person, a mismatch): [{"current", "target", "off_mm", "by"}]
    rejected: list = field(default_factory=list)

    @property
    def rotation_deg(self):
        return None if self.rotation is None else self.rotation.phi_deg

    def to_json(self):
        rot = (self.rotation or rotation_mod.Rotation(None, None, False)).to_json()
        return {
            "l_mm": _r(self.l_mm),
            "alpha_deg": _r(self.alpha_deg),
            "home_heading_deg": _r(self.home_heading_deg),
            "rotation_deg": rot.pop("rotation_deg"),
            "rotation_sigma_deg": rot.pop("rotation_sigma_deg"),
            "rotation_fixed": rot.pop("rotation_fixed"),
            "rotation_reason": rot.pop("rotation_reason"),
            "here": self.here,
            "mode": self.mode,
            "answerable": self.answerable,
            "reason": self.reason,
            "rotation": rot["rotation"],
            "uncertainty": {k: _r(v) if isinstance(v, float) else v for k, v in self.uncertainty.items()},
            "features": {"current": self.n_current, "target": self.n_target},
            "pairs": [p.to_json() for p in self.pairs],
            "rejected": self.rejected,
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
    """The α-levels 0 … 1 (``cfg.levels`` of them), made once per count (read only)."""
    got = _LEVELS.get(cfg.levels)
    if got is None:
        got = _LEVELS[cfg.levels] = np.linspace(0.0, 1.0, cfg.levels)
        got.flags.writeable = False
    return got


_LEVELS = {}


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


def estimate_rotation(target, current, cfg=DEFAULT, prior=None):
    """φ of the current scan's frame against the target's (``rotation.estimate``), using the
    profiles when ``target`` and ``current`` are ``Scan``s that carry them; ``prior`` (φ₀, σ₀) is
    the turn when it is known from elsewhere (``(0, 0)``: a robot that keeps its heading)."""
    return rotation_mod.estimate(as_arrays(target), as_arrays(current), cfg,
                                 target_scan=_with_profiles(target), current_scan=_with_profiles(current),
                                 prior=prior)


def _with_profiles(scan):
    """The ``Scan`` itself when it is one (its profiles serve the estimate's pose check), else None."""
    return scan if hasattr(scan, "intensity") else None


@dataclass
class PairInputs:
    """What the per-pair arithmetic starts from: the matched pairs and their fuzzy inputs
    (``numbers``: r_t, r_c, θ_t, θ_c, each an (m, a, b) triple of arrays), in the target's frame."""

    mode: str
    cfg: object
    rotation: object
    tgt: dict
    cur: dict
    ic: np.ndarray
    it: np.ndarray
    numbers: tuple


def solve(target, current, mode="fuzzy", cfg=DEFAULT, pairs=None, details=True, rotation=None):
    """The homing vector from ``target`` to ``current`` (see the module docstring).

    The current scan may be turned against the target by any angle: ``rotation`` (a
    ``rotation.Rotation``, e.g. ``rotation.given(0)`` for scans known to be aligned) is estimated
    from the scans when None; the current features are turned into the target's frame and φ's σ is
    added to every θ_c's spread. α stays in the target's frame; the home heading is in the current
    scan's frame (α + 180° − φ).

    ``pairs`` = (current indices, target indices) skips matching (the table compares modes on the
    same pairs); ``details`` false skips building the per-pair JSON lists (the bench's timed path).

    The three stages — ``pair_inputs`` (matching, fuzzification), ``pair_answers`` (each pair's
    l and α) and ``fuse`` (fusion, the Solution) — are public so that the bench can put a peer's
    pair arithmetic in the middle one (``omnihoming.peers.solve_with``).
    """
    prep = pair_inputs(target, current, mode, cfg, pairs, rotation)
    if isinstance(prep, Solution):
        return prep
    return fuse(prep, *pair_answers(prep), details=details)


def pair_inputs(target, current, mode="fuzzy", cfg=DEFAULT, pairs=None, rotation=None):
    """Rotation, matching and fuzzification: a ``PairInputs``, or the unanswerable ``Solution``
    when the scans cannot give one (no rotation fixed, no match)."""
    if mode not in MODES:
        raise BadInput("unknown mode %r (choose from %s)" % (mode, ", ".join(MODES)))
    tgt = as_arrays(target)
    cur = as_arrays(current)
    if rotation is None:  # the scans' features made into arrays once, for the estimate and here
        rotation = rotation_mod.estimate(tgt, cur, cfg, target_scan=_with_profiles(target),
                                         current_scan=_with_profiles(current))
    rot = rotation
    if not rot.fixed:
        sol = _unanswerable(mode, "cannot fix the rotation between the scans: %s" % rot.reason,
                            cur, tgt)
        sol.rotation = rot
        return sol
    cur = rotation_mod.turn_features(cur, rot.phi_deg)
    if pairs is None:
        pairs = rot.pairs if rot.pairs is not None else match(cur, tgt, cfg)
    ic, it = np.asarray(pairs[0], int), np.asarray(pairs[1], int)
    n = len(ic)
    if n == 0 and mode == "robust" and rot.echo is not None:
        return _echo_solution(mode, rot, cfg, cur, tgt)
    if n == 0:
        sol = _unanswerable(mode, "no feature of the current scan matches the target scan", cur, tgt)
        sol.rotation = rot
        return sol
    numbers = fuzzify.fuzzify_pairs(cur, tgt, ic, it, cfg,
                                    bias_gain=cfg.robust_bias_gain if mode == "robust" else None)
    if mode in ("measured", "singleton"):
        numbers = tuple(fuzzify.singleton(x) for x in numbers)
    elif rot.sigma_deg:
        # φ̃'s spread joins each θ_c's (triangles of half-width w: σ = w/√6, added in quadrature),
        # the share rot_spread_share of it (robust also adds φ's error once to its fused vector)
        m, a, b = numbers[3]
        w_phi2 = 6.0 * (cfg.rot_spread_share * rot.sigma_deg) ** 2
        numbers = numbers[:3] + ((m, np.sqrt(a * a + w_phi2), np.sqrt(b * b + w_phi2)),)
    return PairInputs(mode, cfg, rot, tgt, cur, ic, it, numbers)


def pair_answers(prep):
    """Each pair's (l, α, σ_l, σ_α, cuts): crisp eq. 3.1 in ``measured`` mode (no σ, no cuts), else
    our exact α-cuts and their centre of area, σ from the cuts' area."""
    cfg = prep.cfg
    numbers = prep.numbers
    r_t, r_c, th_t, th_c = numbers
    cuts = None
    if prep.mode == "measured":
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
    return l_pair, a_pair, l_sig, a_sig, cuts


def fuse(prep, l_pair, a_pair, l_sig, a_sig, cuts, details=True):
    """Fusion of the pairs' answers (paper or robust, by ``prep.mode``) into the ``Solution``;
    ``cuts`` None (crisp answers, or a peer's) lists each pair's answer as its only cut."""
    mode, cfg, rot, tgt, cur, ic, it = (prep.mode, prep.cfg, prep.rotation, prep.tgt, prep.cur,
                                        prep.ic, prep.it)
    r_t, r_c, th_t, th_c = prep.numbers
    n = len(ic)
    if cuts is not None:
        levels, l_lo, l_hi, a_lo, a_hi, a_def = cuts[2:]
    weights = fusion.paper_weights(r_t[0], r_c[0], th_t[0], th_c[0], cfg)
    # the pairs the rotation's joint fit set aside (they are not among the pairs solved), then the
    # ones robust fusion gives no weight
    rejected = [] if rot.rejected is None else [_rejected(c, t, o, "rotation")
                                                 for c, t, o in zip(*rot.rejected)]
    if mode == "robust":
        # Each pair's vector from the centroids of its fuzzy inputs (m + (b − a)/3), not from the
        # COA of l̃ and α̃: |v| ≥ 0 biases the COA of a short l̃ upwards, the centroids are not.
        cen = [fuzzify.centroid(x) for x in (r_t, r_c, th_t, th_c)]
        vec = pair_vectors_mm(*cen)
        covs = fusion.pair_covariances(r_t[0], r_c[0], th_t[0], th_c[0],
                                       tuple(fuzzify.sigma(x) for x in (r_t, r_c, th_t, th_c)),
                                       floor_mm=cfg.robust_sigma_floor_mm,
                                       range_corr=cfg.robust_range_corr)
        ans, weights = fusion.fuse_robust(vec, covs, cfg)
        if ans["answerable"]:
            x = np.array([math.cos(math.radians(ans["alpha_deg"])),
                          math.sin(math.radians(ans["alpha_deg"]))]) * ans["l_mm"]
            off = np.hypot(*(vec - x).T)
            rejected += [_rejected(ic[k], it[k], off[k], "fusion") for k in np.nonzero(weights <= 0)[0]]
        if rot.sigma_deg and ans["answerable"]:
            _add_rotation_error(ans, weights, cen[1], cen[3], rot.sigma_deg)
        if rot.echo is None and rot.echo_reading is not None and ans["answerable"]:
            _add_echo_disagreement(ans, rot.echo_reading, cfg)
        if rot.echo is not None:
            # the echoes fixed the pose where the features were too few: their C − T is the
            # answer (its covariance holds φ's error), joined by the pairs matched at it where
            # the two readings agree (``_joined``); the pairs matched at it are listed
            ans = dict(ans, **_joined(ans, rot.echo, cfg))
            rejected = [r for r in rejected if r["by"] == "rotation"]
        if ans["answerable"]:
            _distance_floor(ans, cfg)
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
                a_c = _alpha_cut_list(levels, a_lo[k], a_hi[k], a_def[k])
            pair_list.append(PairResult(
                current=int(ic[k]), target=int(it[k]), l_mm=float(l_pair[k]),
                alpha_deg=float(a_pair[k]) if np.isfinite(a_pair[k]) else None,
                weight=float(weights[k]), inputs=inputs, l_cuts=l_c, alpha_cuts=a_c))
    unc = {k: ans[k] for k in ("l_sigma_mm", "alpha_sigma_deg", "agreement", "pairs_used",
                               "pairs_effective")}
    unc["pairs_matched"] = n
    if "joined" in ans:  # a pose the echoes fixed: did the pairs' answer join theirs?
        unc["pairs_joined_echoes"] = ans["joined"]
    unc["rotation_sigma_deg"] = rot.sigma_deg
    l_mm, alpha, answerable, reason = ans["l_mm"], ans["alpha_deg"], ans["answerable"], ans["reason"]
    here = False
    if not answerable and any(np.isfinite(l_pair)) and ans["pairs_used"] == 0 and \
            "coincide" in (reason or ""):
        # every pair's distance cut reaches 0: the places coincide (the paper's modes). The
        # distance is the fused core (level 1) of the pairs' l̃: a COA of cuts that reach 0 is
        # biased upwards by the spreads alone.
        core = l_pair if cuts is None else 0.5 * (cuts[3][:, -1] + cuts[4][:, -1])
        l_ok = np.isfinite(core)
        w = np.asarray(weights, float)[l_ok]
        l_mm = float(np.sum(w * core[l_ok]) / np.sum(w)) if np.sum(w) > 0 else float(np.mean(core[l_ok]))
        here, answerable, reason = True, True, None
    elif answerable and unc["l_sigma_mm"] is not None and l_mm <= cfg.here_sigmas * unc["l_sigma_mm"]:
        here = True
    if here:
        alpha = None
        unc["alpha_sigma_deg"] = None
    return Solution(
        mode=mode, l_mm=l_mm, alpha_deg=alpha,
        home_heading_deg=None if alpha is None else (alpha + 180.0 - rot.phi_deg) % 360.0,
        answerable=answerable, reason=reason, uncertainty=unc, pairs=pair_list,
        n_current=len(cur["theta_deg"]), n_target=len(tgt["theta_deg"]), rotation=rot, here=here,
        rejected=rejected)


def _echo_answer(echo, cfg):
    """The homing vector of a pose the echoes fixed (``echofit.EchoFit``): l, α of its C − T and
    their σ from its covariance (``echo_sigma_scale`` applied)."""
    l_mm, alpha, s_l, s_a = fusion.polar(echo.d_mm, echo.d_cov(cfg))
    return {"l_mm": l_mm, "alpha_deg": alpha, "l_sigma_mm": s_l, "alpha_sigma_deg": s_a,
            "answerable": True, "reason": None}


def _joined(feat, echo, cfg):
    """The answer of a pose the echoes fixed, joined by the feature pairs' robust answer at that
    pose (``feat``) where the two are readings of one C − T: the pairs' answer holds at least
    ``echo_join_pairs`` pairs, the echoes' fit met no disagreement of its own (a σ widened by
    one, ``echofit.EchoFit.disagreement_mm``, says one of two readings is wrong, not which), and
    the two lie within ``echo_conflict_sigmas`` of their combined covariance. Then the answer is
    their mean weighted by information (each covariance's inverse) with that mean's covariance;
    else the echoes' answer alone (``_echo_answer``). ``joined`` says which it is."""
    ans = _echo_answer(echo, cfg)
    ans["joined"] = False
    if not cfg.echo_join_pairs or not feat.get("answerable") or feat.get("alpha_deg") is None or \
            (feat.get("pairs_used") or 0) < cfg.echo_join_pairs or echo.disagreement_mm is not None:
        return ans
    x_f, cov_f = _cartesian(feat)
    x_e, cov_e = np.asarray(echo.d_mm, float), echo.d_cov(cfg)
    if echofit.conflict(x_f - x_e, cov_f + cov_e, cfg):
        return ans
    try:
        info_f, info_e = np.linalg.inv(cov_f), np.linalg.inv(cov_e)
        cov = np.linalg.inv(info_f + info_e)
    except np.linalg.LinAlgError:
        return ans
    x = cov @ (info_f @ x_f + info_e @ x_e)
    ans["l_mm"], ans["alpha_deg"], ans["l_sigma_mm"], ans["alpha_sigma_deg"] = fusion.polar(x, cov)
    ans["joined"] = True
    return ans


def _cartesian(ans):
    """A polar answer (l, α, σ_l, σ_α) as C − T (mm) and its 2 × 2 covariance: σ_l along the
    vector, l·σ_α across it (``fusion.polar``'s inverse)."""
    a = math.radians(ans["alpha_deg"])
    u_r, u_t = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    return (ans["l_mm"] * u_r, ans["l_sigma_mm"] ** 2 * np.outer(u_r, u_r)
            + (ans["l_mm"] * math.radians(ans["alpha_sigma_deg"])) ** 2 * np.outer(u_t, u_t))


def _echo_solution(mode, rot, cfg, cur, tgt):
    """The robust answer of a pose the echoes fixed when no feature pair is left at it."""
    ans = _echo_answer(rot.echo, cfg)
    _distance_floor(ans, cfg)
    unc = {"l_sigma_mm": ans["l_sigma_mm"], "alpha_sigma_deg": ans["alpha_sigma_deg"],
           "agreement": 0.0, "pairs_used": 0, "pairs_effective": 0.0, "pairs_matched": 0,
           "rotation_sigma_deg": rot.sigma_deg}
    here = ans["l_mm"] <= cfg.here_sigmas * ans["l_sigma_mm"]
    alpha = None if here else ans["alpha_deg"]
    if here:
        unc["alpha_sigma_deg"] = None
    rejected = [] if rot.rejected is None else [_rejected(c, t, o, "rotation")
                                                 for c, t, o in zip(*rot.rejected)]
    return Solution(
        mode=mode, l_mm=ans["l_mm"], alpha_deg=alpha,
        home_heading_deg=None if alpha is None else (alpha + 180.0 - rot.phi_deg) % 360.0,
        answerable=True, reason=None, uncertainty=unc, n_current=len(cur["theta_deg"]),
        n_target=len(tgt["theta_deg"]), rotation=rot, here=here, rejected=rejected)


def _distance_floor(ans, cfg):
    """Raise a robust answer's position σ to ``robust_sigma_per_distance`` of its distance where
    it is less: σ_l and σ_α (the arc l·σ_α) scaled alike, so σ_v = √(σ_l² + (l·σ_α)²) meets the
    floor and the ellipse keeps its shape; an answer with no σ_α (no direction) raises σ_l
    alone. The fits' covariances hold what the scans' noise explains, not the error that grows
    with the distance (config's provenance); nothing but σ changes."""
    f, l_mm, s_l = cfg.robust_sigma_per_distance, ans.get("l_mm"), ans.get("l_sigma_mm")
    if not f or l_mm is None or s_l is None or not l_mm > 0:
        return
    s_a = ans.get("alpha_sigma_deg")
    across = 0.0 if s_a is None else l_mm * math.radians(s_a)
    sigma_v, floor = math.hypot(s_l, across), f * l_mm
    if sigma_v >= floor:
        return
    if sigma_v > 0:
        s_l, across = s_l * floor / sigma_v, across * floor / sigma_v
    else:  # (no σ at all: the floor shared alike)
        s_l, across = (floor / math.sqrt(2.0),) * 2 if s_a is not None else (floor, 0.0)
    ans["l_sigma_mm"] = s_l
    if s_a is not None:
        ans["alpha_sigma_deg"] = min(math.degrees(across / l_mm), 180.0)


def _rejected(current, target, off_mm, by):
    """A pair set aside: its features, how far its vector lies from the agreed one, and which
    stage set it aside (``rotation``: the joint fit of φ and C − T; ``fusion``: robust fusion)."""
    return {"current": int(current), "target": int(target), "off_mm": _r(off_mm, 1), "by": by}


def _add_echo_disagreement(ans, reading, cfg):
    """Widen a robust answer's σ_l, σ_α by its disagreement with the echoes' reading of C − T
    (``rotation.Rotation.echo_reading``: the echoes laid from the features' pose): where the two
    differ by more than ``echo_conflict_sigmas`` of their combined σ, the difference joins the
    answer's covariance along its direction (as the features' reading joins the echoes' σ,
    ``rotation._disagreement``)."""
    if ans.get("l_sigma_mm") is None or ans.get("alpha_sigma_deg") is None or ans.get("alpha_deg") is None:
        return
    x, cov = _cartesian(ans)
    diff = x - np.asarray(reading.d_mm, float)
    if echofit.conflict(diff, cov + reading.d_cov(cfg), cfg):
        _l, _a, ans["l_sigma_mm"], ans["alpha_sigma_deg"] = fusion.polar(x, cov + np.outer(diff, diff))


def _add_rotation_error(ans, weights, r_c, theta_c_deg, sigma_phi_deg):
    """Widen a robust answer's σ_l, σ_α by φ's error. φ errs alike for every pair (one turn of the
    whole current scan), so it is no per-pair spread: turning θ_c by δ moves each pair's vector by
    δ·r_c·(sin θ_c, −cos θ_c), and the fused vector by the weighted mean of those."""
    w = np.asarray(weights, float)
    if w.sum() <= 0:
        return
    a = np.radians(theta_c_deg)
    dd = np.array([np.sum(w * r_c * np.sin(a)), np.sum(w * -r_c * np.cos(a))]) / w.sum()
    s = math.radians(sigma_phi_deg)
    l = max(ans["l_mm"], 1e-9)
    u_r = np.array([math.cos(math.radians(ans["alpha_deg"])), math.sin(math.radians(ans["alpha_deg"]))])
    u_t = np.array([-u_r[1], u_r[0]])
    ans["l_sigma_mm"] = math.hypot(ans["l_sigma_mm"], float(u_r @ dd) * s)
    ans["alpha_sigma_deg"] = min(math.hypot(ans["alpha_sigma_deg"],
                                            math.degrees(float(u_t @ dd) * s / l)), 180.0)


def _unanswerable(mode, reason, cur, tgt):
    unc = {"l_sigma_mm": None, "alpha_sigma_deg": None, "agreement": 0.0, "pairs_used": 0,
           "pairs_effective": 0.0, "pairs_matched": 0}
    return Solution(mode=mode, l_mm=None, alpha_deg=None, home_heading_deg=None, answerable=False,
                    reason=reason, uncertainty=unc, n_current=len(cur["theta_deg"]),
                    n_target=len(tgt["theta_deg"]))
