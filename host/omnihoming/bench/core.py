"""Bench section ``core``: speed of one solve beside its peers, accuracy on generated scenes, exactness.

* ``solve_ms``: median wall time of one fuzzy solve (matching to fused answer, 21 levels) on a scene
  pair with about 40 features each; ``skfuzzy_ms`` / ``vertex_ms``: the same pipeline with the
  pair arithmetic done by scikit-fuzzy's chained operations / the vertex method (peers in
  ``omnihoming.peers``), their answers reported beside ours. scikit-fuzzy takes seconds per pair,
  so it is timed on a few of the pairs and scaled to all of them (``skfuzzy_pairs_timed`` says how
  many); matching, fuzzification and fusion are included once.
* ``accuracy``: every mode and both baselines on generated scene pairs (``omnihoming.scenes``,
  the bench's own seed range, distinct from calibration's): median and 90th-percentile errors of the
  distance |l − l_true| (mm), the bearing |α − α_true| (degrees) and the position |v − v_true| (mm).
  A pair with no answer counts as an infinite error (so it can only raise the percentiles).
* ``short_baselines``: the same figures at 30–300 mm (the end of a homing run), where the paper's
  fuzzy distance is biased upwards (the COA of an l̃ whose support reaches 0).
* ``mismatch``: fuzzy and robust modes on pair sets with wrong matches (``mismatch_experiment``).
* ``exactness``: worst gap between our cuts and the brute-force sup-min oracle (``fuzzy``).
"""

import math
import time

import numpy as np

SECTION = "core"

#: Seeds of the bench's evaluation scenes (calibration uses scenes.CALIBRATION_SEED).
BENCH_SEED = 20260
#: ... and of its short-baseline scenes (30–300 mm).
SHORT_SEED = 30260
#: Pairs of the turned-robot figures (the first of the bench's pairs, the current scan rendered at
#: a random heading), and of the array-rolled check.
TURNED_PAIRS = 120
ROLLED_PAIRS = 40


def _pct(values, q):
    v = np.asarray(values, float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return None
    # No answer counts as an infinite error; a sentinel keeps the interpolation finite.
    r = float(np.percentile(np.where(np.isinf(v), 1e15, v), q))
    return round(r, 3) if r < 1e14 else None


def _timing_pair(scene_pairs, want=40):
    """The scene pair whose feature counts are closest to ``want`` each."""
    return min(scene_pairs, key=lambda sp: abs(len(sp.target.features) - want)
               + abs(len(sp.current.features) - want))


def _speed(sp, quick):
    from omnihoming.bench import median_time_s
    from omnihoming.match import feature_arrays, match
    from omnihoming.peers import skfuzzy_chain, vertex
    from omnihoming.solve import solve

    out = {"features_target": len(sp.target.features), "features_current": len(sp.current.features)}
    tgt = feature_arrays(sp.target.features)
    cur = feature_arrays(sp.current.features)
    ours = solve(tgt, cur, "fuzzy", details=False)
    out["pairs_matched"] = len(match(cur, tgt)[0])
    repeats = 3 if quick else 7
    out["solve_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "fuzzy", details=False), repeats=repeats)
    out["measured_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "measured", details=False),
                                             repeats=repeats)
    vert = solve(tgt, cur, "fuzzy", engine=vertex.solve_pair)
    out["vertex_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "fuzzy", engine=vertex.solve_pair),
                                           repeats=repeats)
    # scikit-fuzzy: time k pairs through its chain, scale to all pairs, add our own pipeline's time.
    ic, it = match(cur, tgt)
    k = min(len(ic), 1 if quick else 4)
    sub = (ic[:k], it[:k])
    t0 = time.perf_counter()
    solve(tgt, cur, "fuzzy", pairs=sub, engine=skfuzzy_chain.solve_pairs)
    per_pair_s = (time.perf_counter() - t0) / max(k, 1)
    out["skfuzzy_pairs_timed"] = k
    # The time of k pairs (matching, fuzzification and fusion included) scaled to all pairs: the
    # chain's per-pair seconds dominate, so the pipeline's share (< 1%) is counted k/n times only.
    out["skfuzzy_ms"] = 1e3 * per_pair_s * len(ic)
    full_sk = None
    if not quick:
        full_sk = solve(tgt, cur, "fuzzy", engine=skfuzzy_chain.solve_pairs)
    out["skfuzzy_speedup"] = out["skfuzzy_ms"] / out["solve_ms"] if out["solve_ms"] > 0 else None
    truth = sp.truth_l_mm, sp.truth_alpha_deg
    out["answers"] = {
        "truth": {"l_mm": round(truth[0], 2), "alpha_deg": round(truth[1], 3)},
        "ours": _ans(ours),
        "vertex": _ans(vert),
        "skfuzzy": _ans(full_sk) if full_sk is not None else "not run in quick mode",
    }
    return out


def _ans(sol):
    if sol is None or not sol.answerable:
        return None
    return {"l_mm": round(sol.l_mm, 2), "alpha_deg": round(sol.alpha_deg, 3)}


def _wrap(x):
    return abs((x + 180.0) % 360.0 - 180.0)


def evaluate(scene_pairs, modes=("fuzzy", "singleton", "measured", "robust"), baselines=True, cfg=None,
             compass=False):
    """Per-method error lists over scene pairs: {method: {"l": [...], "alpha": [...], "pos": [...],
    "rot": [...], "home": [...]}}.

    The rotation is estimated once per pair from the scans (``solve.estimate_rotation``) and every
    mode solves with it; ``rot`` is its error against the pair's true φ and ``home`` the error of the
    home heading in the current scan's frame (α + 180° − φ), degrees. With ``compass`` the
    visual-compass baseline runs too (``compass_<mode>`` for robust and fuzzy: φ from the intensity
    profiles' cross-correlation, then the mode with that φ taken as exact).
    """
    from omnihoming import baselines as bl
    from omnihoming import rotation as rot_mod
    from omnihoming.config import DEFAULT
    from omnihoming.solve import estimate_rotation, solve

    cfg = cfg or DEFAULT
    compass_modes = [m for m in ("robust", "fuzzy") if m in modes] if compass else []
    methods = list(modes) + ["compass_" + m for m in compass_modes] + (["alv", "icp"] if baselines else [])
    errs = {m: {"l": [], "alpha": [], "pos": [], "l_z": [], "alpha_z": [], "rot": [], "home": [],
                "rot_z": []} for m in methods}
    for sp in scene_pairs:
        rot = estimate_rotation(sp.target, sp.current, cfg)
        answers = {}
        sigmas = {}
        rots = {}
        for m in modes:
            s = solve(sp.target, sp.current, m, cfg=cfg, rotation=rot, details=False)
            answers[m] = _answer_of(s, sp)
            sigmas[m] = (s.uncertainty.get("l_sigma_mm"), s.uncertainty.get("alpha_sigma_deg"))
            rots[m] = (rot.phi_deg, rot.sigma_deg, s.home_heading_deg if s.answerable else None)
        if compass_modes:
            phi_c = rot_mod.compass(sp.target, sp.current)
            given = rot_mod.given(phi_c if phi_c is not None else 0.0)
            for m in compass_modes:
                s = solve(sp.target, sp.current, m, cfg=cfg, rotation=given, details=False)
                answers["compass_" + m] = _answer_of(s, sp)
                rots["compass_" + m] = (phi_c, None, s.home_heading_deg if s.answerable else None)
        if baselines:
            answers["alv"] = bl.alv(sp.target.features, sp.current.features)
            answers["icp"] = bl.icp(sp.target, sp.current)
        true_home = (sp.truth_alpha_deg + 180.0 - sp.truth_rotation_deg) % 360.0
        for m, (l, a) in answers.items():
            e = errs[m]
            if m in rots:
                phi, phi_sig, home = rots[m]
                e["rot"].append(math.inf if phi is None else _wrap(phi - sp.truth_rotation_deg))
                if phi is not None and phi_sig:
                    e["rot_z"].append(e["rot"][-1] / phi_sig)
                e["home"].append(math.inf if home is None else _wrap(home - true_home))
            if a is None:
                e["alpha"].append(math.inf)
                e["l"].append(math.inf)
                e["pos"].append(math.inf)
                continue
            e["alpha"].append(_wrap(a - sp.truth_alpha_deg))
            if l is None:  # bearing-only (ALV): no distance
                e["l"].append(math.nan)
                e["pos"].append(math.nan)
                continue
            e["l"].append(abs(l - sp.truth_l_mm))
            if m in sigmas and sigmas[m][0]:
                # error in units of the reported σ (a calibrated σ gives |z| ≤ 2 about 95% of the time)
                e["l_z"].append(e["l"][-1] / sigmas[m][0])
                e["alpha_z"].append(e["alpha"][-1] / max(sigmas[m][1] or 0.0, 1e-9))
            dx = l * math.cos(math.radians(a)) - sp.truth_l_mm * math.cos(math.radians(sp.truth_alpha_deg))
            dy = l * math.sin(math.radians(a)) - sp.truth_l_mm * math.sin(math.radians(sp.truth_alpha_deg))
            e["pos"].append(math.hypot(dx, dy))
    return errs


def _answer_of(sol, sp):
    """(l, α) of a solution; a "here" answer (no bearing) is scored along the true bearing."""
    if not sol.answerable:
        return None, None
    return sol.l_mm, sol.alpha_deg if sol.alpha_deg is not None else sp.truth_alpha_deg


def _errors(l, a, sp):
    if a is None or l is None:
        return math.inf, math.inf, math.inf
    dx = l * math.cos(math.radians(a)) - sp.truth_l_mm * math.cos(math.radians(sp.truth_alpha_deg))
    dy = l * math.sin(math.radians(a)) - sp.truth_l_mm * math.sin(math.radians(sp.truth_alpha_deg))
    return abs(l - sp.truth_l_mm), abs((a - sp.truth_alpha_deg + 180.0) % 360.0 - 180.0), math.hypot(dx, dy)


def mismatch_experiment(scene_pairs, modes=("fuzzy", "robust"), cfg=None):
    """Modes on pair sets that contain wrong matches, like the paper's (9, 8) (off by 79 cm).

    * ``paper_matching``: the paper's five matching steps alone (no consensus check), which keep
      whatever wrong pairs "nearest θ" picks;
    * ``one_injected``: our matched pairs plus one wrong pair: the admissible candidate (steps 1–3)
      whose vector lies farthest from the truth, among those 0.5–1.5 m off.
    Returns {experiment: {mode: errors}} in ``evaluate``'s shape.
    """
    from omnihoming.config import DEFAULT
    from omnihoming.match import _admissible, feature_arrays, match, pair_vectors_mm
    from omnihoming import rotation as rot_mod
    from omnihoming.rotation import turn_features
    from omnihoming.solve import estimate_rotation, solve

    cfg = cfg or DEFAULT
    paper = cfg.replace(match_consensus_tol_mm=0.0)
    out = {"paper_matching": {m: {"l": [], "alpha": [], "pos": []} for m in modes},
           "one_injected": {m: {"l": [], "alpha": [], "pos": []} for m in modes}}
    injected = 0
    for sp in scene_pairs:
        rot = estimate_rotation(sp.target, sp.current, cfg)
        tgt = feature_arrays(sp.target.features)
        cur = feature_arrays(sp.current.features)
        if rot.fixed:
            cur = turn_features(cur, rot.phi_deg)
        sets = {"paper_matching": match(cur, tgt, paper)}
        ic, it = match(cur, tgt, cfg)
        ok, _ = _admissible(cur, tgt, cfg)
        ci, tj = np.nonzero(ok)
        if len(ci) and len(ic):
            v = pair_vectors_mm(tgt["r_mm"][tj], cur["r_mm"][ci], tgt["theta_deg"][tj], cur["theta_deg"][ci])
            tx = sp.truth_l_mm * math.cos(math.radians(sp.truth_alpha_deg))
            ty = sp.truth_l_mm * math.sin(math.radians(sp.truth_alpha_deg))
            off = np.hypot(v[:, 0] - tx, v[:, 1] - ty)
            cand = np.nonzero((off >= 500.0) & (off <= 1500.0) & ~np.isin(ci, ic))[0]
            if len(cand):
                k = cand[np.argmax(off[cand])]
                sets["one_injected"] = (np.append(ic, ci[k]), np.append(it, tj[k]))
                injected += 1
        for name, pairs in sets.items():
            for m in modes:
                s = solve(tgt, cur, m, cfg=cfg, pairs=pairs, details=False,
                          rotation=rot_mod.given(0.0) if rot.fixed else rot)
                errs = _errors(s.l_mm, s.alpha_deg, sp) if s.answerable else (math.inf,) * 3
                for key, e in zip(("l", "alpha", "pos"), errs):
                    out[name][m][key].append(e)
    return out, injected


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


def run(quick):
    from omnihoming import fuzzy, scenes

    n_pairs = 24 if quick else 240
    t0 = time.perf_counter()
    pairs = scenes.generate_pairs(n_pairs, seed=BENCH_SEED)
    gen_s = time.perf_counter() - t0
    report = {"speed": _speed(_timing_pair(pairs), quick)}
    acc = summarise(evaluate(pairs, compass=True))
    acc["pairs"] = len(pairs)
    acc["seed"] = BENCH_SEED
    acc["generation_s"] = round(gen_s, 2)
    report["accuracy"] = acc
    # The robot turned between the scans: the first of the same pairs, the current place scanned
    # again at a random heading (rendered by the simulator at that heading), beside the aligned
    # figures of the same pairs; the visual compass measured in the same run.
    n_turned = 12 if quick else TURNED_PAIRS
    t0 = time.perf_counter()
    turned = scenes.turned_pairs(n_turned, seed=BENCH_SEED)
    gen_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    tur = summarise(evaluate(turned, baselines=False, compass=True))
    tur_s = time.perf_counter() - t0
    tur["pairs"] = len(turned)
    tur["generation_s"] = round(gen_s, 2)
    tur["evaluation_s"] = round(tur_s, 2)
    tur["aligned_same_pairs"] = summarise(evaluate(pairs[:n_turned], modes=("fuzzy", "robust"),
                                                   baselines=False))
    # the same pairs' current scans turned by rolling the recorded arrays (whole degrees)
    rng = np.random.default_rng(BENCH_SEED)
    rolled = []
    for sp in pairs[:ROLLED_PAIRS if not quick else 4]:
        k = int(rng.integers(0, 360))
        rolled.append(scenes.ScenePair(sp.target, scenes.rolled_scan(sp.current, k), sp.truth_l_mm,
                                       sp.truth_alpha_deg, sp.room_seed, None, float(k)))
    tur["rolled_arrays"] = summarise(evaluate(rolled, modes=("fuzzy", "robust"), baselines=False))
    report["turned"] = tur
    # The last approach of a homing run: baselines 30–300 mm (outside the 0.3–1.5 m goal range).
    short = scenes.generate_pairs(8 if quick else 80, seed=SHORT_SEED, min_baseline_mm=30.0,
                                  max_baseline_mm=300.0)
    report["short_baselines"] = summarise(evaluate(short, baselines=False))
    report["short_baselines"]["pairs"] = len(short)
    mis, injected = mismatch_experiment(pairs)
    report["mismatch"] = {name: summarise(e) for name, e in mis.items()}
    report["mismatch"]["pairs_with_injected_mismatch"] = injected
    rng = np.random.default_rng(4)
    report["exactness"] = fuzzy.exactness_report(8 if quick else 60, rng)
    return report
