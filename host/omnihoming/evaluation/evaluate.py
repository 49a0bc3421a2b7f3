"""Errors of every mode and baseline against the truth of generated scene pairs, and their summary
(median and 90th percentile), as ``homing bench`` and the calibration report them.

A pair with no answer counts as an infinite error (so it can only raise the percentiles); a
bearing-only answer (ALV) has no distance error. The rotation between the scans is estimated once
per pair and every mode solves with it; its error, and that of the home heading in the current
scan's frame, are reported beside the position errors.
"""

import math

import numpy as np

from omnihoming.method import baselines as bl
from omnihoming.method import rotation as rot_mod
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.solve import estimate_rotation, solve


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
                "rot_z": []} for m in methods}
    for sp in scene_pairs:
        rot = pair_rotation(sp, cfg)
        answers = {}
        sigmas = {}
        rots = {}
        for m in modes:
            s = solve(sp.target, sp.current, m, cfg=cfg, rotation=rot, details=False)
            answers[m] = scored_answer(s, sp)
            sigmas[m] = (s.uncertainty.get("l_sigma_mm"), s.uncertainty.get("alpha_sigma_deg"))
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
        if e.get("l_z"):
            # How honest the reported uncertainty is: the share of answers within 2 σ of the truth.
            row["within_2sigma_l"] = round(float(np.mean(np.asarray(e["l_z"]) <= 2.0)), 3)
            row["within_2sigma_alpha"] = round(float(np.mean(np.asarray(e["alpha_z"]) <= 2.0)), 3)
        out[m] = row
    return out
