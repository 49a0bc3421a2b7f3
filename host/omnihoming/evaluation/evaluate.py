"""Errors of every mode and baseline against the truth of generated scene pairs, and their summary
(median and 90th percentile), as ``homing bench`` and the calibration report them.

A pair with no answer counts as an infinite error (so it can only raise the percentiles); a
bearing-only answer (ALV) has no distance error. The rotation between the scans is estimated once
per pair and every mode solves with it; its error, and that of the home heading in the current
scan's frame, are reported beside the position errors.

How honest an answer's own uncertainty is, per mode with a σ (``summarise``):

* the answer's position σ is ``position_sigma_mm``: σ_v = √(σ_l² + (l · σ_α)²), with σ_l the
  answer's ``l_sigma_mm``, σ_α its ``alpha_sigma_deg`` in radians and l its own distance: the
  position error splits into a part along the bearing (σ_l) and one across it (l · σ_α, the arc a
  bearing error sweeps at that distance), and σ_v² is the expected squared error of the two
  together (a "here" answer, which has no bearing, has σ_v = σ_l);
* ``within_2sigma_pos``: the share of the answers whose position error is at most 2 σ_v. A σ that
  describes the errors gives 95–98 % (95.4 % when one of the two parts dominates — one Gaussian
  within 2σ —, 98.2 % when they are equal: a 2-D Gaussian within 2√2 of its per-axis σ);
* ``confident_wrong``: the answers whose position error exceeds max(``CONFIDENT_WRONG_MIN_MM``,
  3 σ_v) — wrong by more than a homing step can absorb, and more than the answer allows for;
  ``confident_wrong_answers`` lists each one's error and σ_v. An answer without a σ cannot be
  confident: it is not counted;
* ``unanswered``: the pairs with no answer.
"""

import math

import numpy as np

from omnihoming.method import baselines as bl
from omnihoming.method import rotation as rot_mod
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.solve import estimate_rotation, solve


#: An answer off by more than this (and by more than 3 of its own σ) is a confident wrong answer.
CONFIDENT_WRONG_MIN_MM = 100.0
#: ... and by more than this many of its own σ (the position σ, ``position_sigma_mm``).
CONFIDENT_WRONG_SIGMAS = 3.0


def position_sigma_mm(l_mm, l_sigma_mm, alpha_sigma_deg):
    """The σ of an answer's position, mm: √(σ_l² + (l · σ_α)²) (the module docstring); None
    without a distance σ. ``alpha_sigma_deg`` None (a "here" answer): σ_l alone."""
    if l_sigma_mm is None or not math.isfinite(l_sigma_mm):
        return None
    across = 0.0 if alpha_sigma_deg is None or l_mm is None else l_mm * math.radians(alpha_sigma_deg)
    return math.hypot(l_sigma_mm, across)


def confident_wrong(pos_err_mm, pos_sigma_mm):
    """True when an answer's position error exceeds max(CONFIDENT_WRONG_MIN_MM, 3 σ_v)."""
    if pos_sigma_mm is None or not math.isfinite(pos_err_mm):
        return False
    return pos_err_mm > max(CONFIDENT_WRONG_MIN_MM, CONFIDENT_WRONG_SIGMAS * pos_sigma_mm)


def _pct(values, q):
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return None
    # No answer counts as an infinite error; a sentinel keeps the interpolation finite.
    r = float(np.percentile(np.where(np.isinf(v), 1e15, v), q))
    return round(r, 3) if r < 1e14 else None


def pair_rotation(sp, cfg=DEFAULT):
    """The rotation estimated for a scene pair, kept on the pair for the next evaluation with the
    same constants (the bench evaluates the same pairs several ways)."""
    cached = getattr(sp, "_rotation", None)
    if cached is not None and cached[0] == cfg:
        return cached[1]
    rot = estimate_rotation(sp.target, sp.current, cfg)
    sp._rotation = (cfg, rot)
    return rot


def scored_answer(sol, sp):
    """(l, α) of a solution for scoring; a "here" answer (no bearing) is scored along the true
    bearing, (None, None) when there is no answer."""
    if not sol.answerable:
        return None, None
    return sol.l_mm, sol.alpha_deg if sol.alpha_deg is not None else sp.truth_alpha_deg


def error_and_sigma(sol, sp):
    """(position error, σ_v) of an answerable solution against scene pair ``sp``'s truth, mm: the
    error as the tables score it (``scored_answer``), σ_v as ``position_sigma_mm`` (None without a
    distance σ)."""
    l_mm, alpha_deg = scored_answer(sol, sp)
    _dl, _da, err = errors_vs_truth(l_mm, alpha_deg, sp.truth_l_mm, sp.truth_alpha_deg)
    return err, position_sigma_mm(sol.l_mm, sol.uncertainty.get("l_sigma_mm"),
                                  sol.uncertainty.get("alpha_sigma_deg"))


def evaluate(scene_pairs, modes=("fuzzy", "singleton", "measured", "robust"), baselines=True, cfg=None,
             compass=False, known=False):
    """Per-method error lists over scene pairs: {method: {"l": [...], "alpha": [...], "pos": [...],
    "rot": [...], "home": [...], ...}}.

    ``rot`` is the estimated rotation's error against the pair's true φ and ``home`` the error of
    the home heading in the current scan's frame (α + 180° − φ), degrees. With ``compass`` the
    visual-compass baseline runs too (``compass_<mode>`` for robust and fuzzy: φ from the intensity
    profiles' circular cross-correlation, then the mode with that φ taken as exact). With ``known``
    ``known_robust`` runs too: the turn told to the solver (``estimate_rotation(prior=(φ, 0))``, what
    ``solve --rotation`` does), as for a robot that knows its heading.
    """
    cfg = cfg or DEFAULT
    compass_modes = [m for m in ("robust", "fuzzy") if m in modes] if compass else []
    known_modes = ["robust"] if known and "robust" in modes else []
    methods = (list(modes) + ["compass_" + m for m in compass_modes] + ["known_" + m for m in known_modes]
               + (["alv", "icp"] if baselines else []))
    errs = {m: {"l": [], "alpha": [], "pos": [], "l_z": [], "alpha_z": [], "rot": [], "home": [],
                "rot_z": [], "pos_sigma": []} for m in methods}
    for sp in scene_pairs:
        rot = pair_rotation(sp, cfg)
        answers = {}
        sigmas = {}
        rots = {}
        for m in modes:
            s = solve(sp.target, sp.current, m, cfg=cfg, rotation=rot, details=False)
            answers[m] = scored_answer(s, sp)
            sigmas[m] = (s.uncertainty.get("l_sigma_mm"), s.uncertainty.get("alpha_sigma_deg"),
                         position_sigma_mm(s.l_mm, s.uncertainty.get("l_sigma_mm"),
                                           s.uncertainty.get("alpha_sigma_deg")) if s.answerable else None)
            rots[m] = (rot.phi_deg, rot.sigma_deg, s.home_heading_deg if s.answerable else None)
        if compass_modes:
            phi_c = rot_mod.compass(sp.target, sp.current)
            given = rot_mod.given(phi_c if phi_c is not None else 0.0)
            for m in compass_modes:
                s = solve(sp.target, sp.current, m, cfg=cfg, rotation=given, details=False)
                answers["compass_" + m] = scored_answer(s, sp)
                rots["compass_" + m] = (phi_c, None, s.home_heading_deg if s.answerable else None)
        if known_modes:
            told = estimate_rotation(sp.target, sp.current, cfg, prior=(sp.truth_rotation_deg, 0.0))
            for m in known_modes:
                s = solve(sp.target, sp.current, m, cfg=cfg, rotation=told, details=False)
                answers["known_" + m] = scored_answer(s, sp)
                rots["known_" + m] = (told.phi_deg, None, s.home_heading_deg if s.answerable else None)
        if baselines:
            answers["alv"] = bl.alv(sp.target.features, sp.current.features)
            answers["icp"] = bl.icp(sp.target, sp.current)
        true_home = (sp.truth_alpha_deg + 180.0 - sp.truth_rotation_deg) % 360.0
        for m, (l, a) in answers.items():
            e = errs[m]
            if m in rots:
                phi, phi_sig, home = rots[m]
                e["rot"].append(math.inf if phi is None else abs(wrap180(phi - sp.truth_rotation_deg)))
                if phi is not None and phi_sig:
                    e["rot_z"].append(e["rot"][-1] / phi_sig)
                e["home"].append(math.inf if home is None else abs(wrap180(home - true_home)))
            if m in sigmas:
                # the answer's position σ beside its error (nan: no answer, or no σ)
                sig = sigmas[m][2]
                e["pos_sigma"].append(math.nan if sig is None or a is None else sig)
            if a is None:
                e["alpha"].append(math.inf)
                e["l"].append(math.inf)
                e["pos"].append(math.inf)
                continue
            if l is None:  # bearing-only (ALV): no distance
                e["alpha"].append(abs(wrap180(a - sp.truth_alpha_deg)))
                e["l"].append(math.nan)
                e["pos"].append(math.nan)
                continue
            l_err, a_err, pos_err = errors_vs_truth(l, a, sp.truth_l_mm, sp.truth_alpha_deg)
            e["alpha"].append(a_err)
            e["l"].append(l_err)
            if m in sigmas and sigmas[m][0]:
                # error in units of the reported σ (a calibrated σ gives |z| ≤ 2 about 95% of the time)
                e["l_z"].append(e["l"][-1] / sigmas[m][0])
                e["alpha_z"].append(e["alpha"][-1] / max(sigmas[m][1] or 0.0, 1e-9))
            e["pos"].append(pos_err)
    return errs


def summarise(errs):
    out = {}
    for m, e in errs.items():
        row = {}
        for key, unit in (("l", "mm"), ("alpha", "deg"), ("pos", "mm")):
            v = np.asarray(e[key], float)
            if np.all(np.isnan(v)):
                row["%s_err_%s" % (key, unit)] = "no distance (bearing-only)"
                continue
            row["%s_err_median_%s" % (key, unit)] = _pct(v, 50)
            row["%s_err_p90_%s" % (key, unit)] = _pct(v, 90)
        if e.get("rot"):
            row["rotation_err_median_deg"] = _pct(e["rot"], 50)
            row["rotation_err_p90_deg"] = _pct(e["rot"], 90)
            row["home_heading_err_median_deg"] = _pct(e["home"], 50)
            row["home_heading_err_p90_deg"] = _pct(e["home"], 90)
        if e.get("rot_z"):
            row["within_2sigma_rotation"] = round(float(np.mean(np.asarray(e["rot_z"]) <= 2.0)), 3)
        row["answered"] = int(np.isfinite(np.asarray(e["alpha"], float)).sum())
        row["pairs"] = len(e["alpha"])
        if e.get("pos_sigma"):
            pos = np.asarray(e["pos"], float)
            sig = np.asarray(e["pos_sigma"], float)
            answered = np.isfinite(pos)
            has = answered & np.isfinite(sig)
            row["unanswered"] = int((~answered & ~np.isnan(pos)).sum())
            row["within_2sigma_pos"] = round(float(np.mean(pos[has] <= 2.0 * sig[has])), 3) \
                if has.any() else None
            wrong = [(float(p), float(q)) for p, q in zip(pos[has], sig[has]) if confident_wrong(p, q)]
            row["confident_wrong"] = len(wrong)
            row["confident_wrong_answers"] = [{"pos_err_mm": round(p, 1), "pos_sigma_mm": round(q, 1)}
                                              for p, q in sorted(wrong, reverse=True)]
        if e.get("l_z"):
            # How honest the reported uncertainty is: the share of answers within 2 σ of the truth.
            row["within_2sigma_l"] = round(float(np.mean(np.asarray(e["l_z"]) <= 2.0)), 3)
            row["within_2sigma_alpha"] = round(float(np.mean(np.asarray(e["alpha_z"]) <= 2.0)), 3)
        out[m] = row
    return out


def concat_errs(parts):
    """Per-method error lists of several ``evaluate`` (or ``bench.core.mismatch_experiment``)
    results, in the parts' order: what one call over all their pairs returns."""
    out = {}
    for errs in parts:
        for m, e in errs.items():
            row = out.setdefault(m, {key: [] for key in e})
            for key, values in e.items():
                row[key].extend(values)
    return out
