"""Errors of every mode and baseline against the truth of generated scene pairs, and their summary
(median and 90th percentile), as ``homing bench`` and the calibration report them.

A pair with no answer counts as an infinite error (so it can only raise the percentiles); a
bearing-only answer (ALV) has no distance error.
"""

import math

import numpy as np

from omnihoming.method import baselines as bl
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.match import feature_arrays, match
from omnihoming.method.solve import solve


def _pct(values, q):
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return None
    # No answer counts as an infinite error; a sentinel keeps the interpolation finite.
    r = float(np.percentile(np.where(np.isinf(v), 1e15, v), q))
    return round(r, 3) if r < 1e14 else None


def evaluate(scene_pairs, modes=("fuzzy", "singleton", "measured", "robust"), baselines=True, cfg=None):
    """Per-method error lists over scene pairs: {method: {"l": [...], "alpha": [...], "pos": [...]}}."""
    cfg = cfg or DEFAULT
    methods = list(modes) + (["alv", "icp"] if baselines else [])
    errs = {m: {"l": [], "alpha": [], "pos": [], "l_z": [], "alpha_z": []} for m in methods}
    for sp in scene_pairs:
        tgt = feature_arrays(sp.target.features)
        cur = feature_arrays(sp.current.features)
        pairs = match(cur, tgt, cfg)
        answers = {}
        sigmas = {}
        for m in modes:
            s = solve(tgt, cur, m, cfg=cfg, pairs=pairs, details=False)
            answers[m] = (s.l_mm, s.alpha_deg) if s.answerable else (None, None)
            sigmas[m] = (s.uncertainty["l_sigma_mm"], s.uncertainty["alpha_sigma_deg"])
        if baselines:
            answers["alv"] = bl.alv(sp.target.features, sp.current.features)
            answers["icp"] = bl.icp(sp.target, sp.current)
        for m, (l, a) in answers.items():
            e = errs[m]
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
                e["alpha_z"].append(e["alpha"][-1] / max(sigmas[m][1], 1e-9))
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
        row["answered"] = int(np.isfinite(np.asarray(e["alpha"], float)).sum())
        if e.get("l_z"):
            # How honest the reported uncertainty is: the share of answers within 2 σ of the truth.
            row["within_2sigma_l"] = round(float(np.mean(np.asarray(e["l_z"]) <= 2.0)), 3)
            row["within_2sigma_alpha"] = round(float(np.mean(np.asarray(e["alpha_z"]) <= 2.0)), 3)
        out[m] = row
    return out
