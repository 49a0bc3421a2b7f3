"""Bench section ``core``: speed of one solve beside its peers, accuracy on generated scenes, exactness.

* ``solve_ms``: median wall time of one fuzzy solve (matching to fused answer, 21 levels) on a scene
  pair with about 40 features each, the rotation between the scans estimated beforehand
  (``rotation_ms``: that estimate's own time; ``solve_with_rotation_ms``: both; ``solve_cpu_ms``:
  the solve's CPU time, what other work on a shared machine does not inflate); ``skfuzzy_ms`` /
  ``vertex_ms``: the same pipeline with the
  pair arithmetic done by scikit-fuzzy's chained operations / the vertex method (peers in
  ``omnihoming.peers``), their answers reported beside ours. scikit-fuzzy takes seconds per pair,
  so it is timed on one pair and scaled to all of them (``skfuzzy_pairs_timed`` says how many);
  matching, fuzzification and fusion are included once. ``homing bench --full`` times it on
  4 pairs and also runs its whole solve for its answer (about a minute more).
* ``accuracy``: every mode and both baselines on generated scene pairs (``evaluation.scenes``,
  the bench's own seed range, distinct from calibration's): median and 90th-percentile errors of the
  distance |l − l_true| (mm), the bearing |α − α_true| (degrees) and the position |v − v_true| (mm).
  A pair with no answer counts as an infinite error (so it can only raise the percentiles).
* ``turned``: the robot turned between the scans: the first ``TURNED_PAIRS`` of the same pairs with
  the current place scanned again at a random heading (rendered by the simulator at that heading),
  per mode, with the rotation error and the home heading's error (in the current scan's frame);
  beside them the same pairs aligned, the visual-compass baseline (φ from the intensity profiles'
  circular cross-correlation, then the solver) and ``rolled_arrays``: current scans turned by
  rolling their recorded arrays by whole degrees. ``accuracy`` carries the compass baseline too.
* ``short_baselines``: the same figures at 30–300 mm (the end of a homing run), where the paper's
  fuzzy distance is biased upwards (the COA of an l̃ whose support reaches 0).
* ``mismatch``: fuzzy and robust modes on pair sets with wrong matches (``mismatch_experiment``).
* ``exactness``: worst gap between our cuts and the brute-force sup-min oracle (``evaluation.oracle``).
"""

import time

import numpy as np

from omnihoming.bench import median_time_s
from omnihoming.evaluation import oracle, scenes
from omnihoming.evaluation.evaluate import evaluate, pair_rotation, scored_answer, summarise
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, pair_vectors_mm, polar_to_xy
from omnihoming.method import rotation as rot_mod
from omnihoming.method.match import _admissible, feature_arrays, match
from omnihoming.method.solve import estimate_rotation, solve
from omnihoming.peers import skfuzzy_chain, solve_with, vertex

SECTION = "core"

#: Seeds of the bench's evaluation scenes (calibration uses scenes.CALIBRATION_SEED).
BENCH_SEED = 20260
#: ... and of its short-baseline scenes (30–300 mm).
SHORT_SEED = 30260
#: Pairs of the turned-robot figures (the first of the bench's pairs, the current scan rendered at
#: a random heading), and of the array-rolled check.
TURNED_PAIRS = 120
ROLLED_PAIRS = 40


def _timing_pair(scene_pairs, want=40):
    """The scene pair whose feature counts are closest to ``want`` each."""
    return min(scene_pairs, key=lambda sp: abs(len(sp.target.features) - want)
               + abs(len(sp.current.features) - want))


def _speed(sp, quick, full=False):
    out = {"features_target": len(sp.target.features), "features_current": len(sp.current.features)}
    tgt = feature_arrays(sp.target.features)
    cur = feature_arrays(sp.current.features)
    repeats = 3 if quick else 7
    # The rotation between the scans, estimated once: its own time, and the whole solve's with it.
    # The fuzzy pipeline and its peers are then timed on the same rotation (the pair arithmetic is
    # what they differ in).
    rot = estimate_rotation(tgt, cur)
    out["rotation_ms"] = 1e3 * median_time_s(lambda: estimate_rotation(tgt, cur), repeats=repeats)
    out["solve_with_rotation_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "fuzzy", details=False),
                                                        repeats=repeats)
    ours = solve(tgt, cur, "fuzzy", details=False, rotation=rot)
    turned = rot_mod.turn_features(cur, rot.phi_deg) if rot.fixed else cur
    out["pairs_matched"] = len(match(turned, tgt)[0])
    out["solve_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "fuzzy", details=False, rotation=rot),
                                          repeats=repeats)
    out["solve_cpu_ms"] = 1e3 * median_time_s(
        lambda: solve(tgt, cur, "fuzzy", details=False, rotation=rot), repeats=repeats,
        clock=time.process_time)
    out["measured_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "measured", details=False,
                                                           rotation=rot), repeats=repeats)
    vert = solve_with(vertex.solve_pair, tgt, cur, "fuzzy", rotation=rot)
    out["vertex_ms"] = 1e3 * median_time_s(lambda: solve_with(vertex.solve_pair, tgt, cur, "fuzzy",
                                                         rotation=rot), repeats=repeats)
    # scikit-fuzzy: time k pairs through its chain, scale to all pairs, add our own pipeline's time.
    ic, it = match(turned, tgt)
    k = min(len(ic), 4 if full else 1)
    sub = (ic[:k], it[:k])
    t0 = time.perf_counter()
    solve_with(skfuzzy_chain.solve_pairs, tgt, cur, "fuzzy", pairs=sub, rotation=rot)
    per_pair_s = (time.perf_counter() - t0) / max(k, 1)
    out["skfuzzy_pairs_timed"] = k
    # The time of k pairs (matching, fuzzification and fusion included) scaled to all pairs: the
    # chain's per-pair seconds dominate, so the pipeline's share (< 1%) is counted k/n times only.
    out["skfuzzy_ms"] = 1e3 * per_pair_s * len(ic)
    full_sk = None
    if full:
        full_sk = solve_with(skfuzzy_chain.solve_pairs, tgt, cur, "fuzzy", rotation=rot)
    out["skfuzzy_speedup"] = out["skfuzzy_ms"] / out["solve_ms"] if out["solve_ms"] > 0 else None
    truth = sp.truth_l_mm, sp.truth_alpha_deg
    out["answers"] = {
        "truth": {"l_mm": round(truth[0], 2), "alpha_deg": round(truth[1], 3)},
        "ours": _ans(ours),
        "vertex": _ans(vert),
        "skfuzzy": _ans(full_sk) if full_sk is not None else "not run (homing bench --full)",
    }
    return out


def _ans(sol):
    if sol is None or not sol.answerable:
        return None
    return {"l_mm": round(sol.l_mm, 2), "alpha_deg": round(sol.alpha_deg, 3)}


def mismatch_experiment(scene_pairs, modes=("fuzzy", "robust"), cfg=None):
    """Modes on pair sets that contain wrong matches, like the paper's (9, 8) (off by 79 cm).

    * ``paper_matching``: the paper's five matching steps alone (no consensus check), which keep
      whatever wrong pairs "nearest θ" picks;
    * ``one_injected``: our matched pairs plus one wrong pair: the admissible candidate (steps 1–3)
      whose vector lies farthest from the truth, among those 0.5–1.5 m off.
    Returns {experiment: {mode: errors}} in ``evaluate``'s shape.
    """
    cfg = cfg or DEFAULT
    paper = cfg.replace(match_consensus_tol_mm=0.0)
    out = {"paper_matching": {m: {"l": [], "alpha": [], "pos": []} for m in modes},
           "one_injected": {m: {"l": [], "alpha": [], "pos": []} for m in modes}}
    injected = 0
    for sp in scene_pairs:
        # the rotation is estimated once; the pair sets are matched on the turned current features
        rot = pair_rotation(sp, cfg)
        tgt = feature_arrays(sp.target.features)
        cur = feature_arrays(sp.current.features)
        if rot.fixed:
            cur = rot_mod.turn_features(cur, rot.phi_deg)
        sets = {"paper_matching": match(cur, tgt, paper)}
        ic, it = match(cur, tgt, cfg)
        ok, _ = _admissible(cur, tgt, cfg)
        ci, tj = np.nonzero(ok)
        if len(ci) and len(ic):
            v = pair_vectors_mm(tgt["r_mm"][tj], cur["r_mm"][ci], tgt["theta_deg"][tj], cur["theta_deg"][ci])
            tx, ty = polar_to_xy(sp.truth_l_mm, sp.truth_alpha_deg)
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
                errs = errors_vs_truth(*scored_answer(s, sp), sp.truth_l_mm, sp.truth_alpha_deg)
                for key, e in zip(("l", "alpha", "pos"), errs):
                    out[name][m][key].append(e)
    return out, injected


def _turned(pairs, quick):
    """The turned-robot figures (see the module docstring) for the first of ``pairs``."""
    n_turned = 12 if quick else TURNED_PAIRS
    t0 = time.perf_counter()
    turned = scenes.turned_pairs(n_turned, seed=BENCH_SEED)
    gen_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = summarise(evaluate(turned, baselines=False, compass=True))
    out["pairs"] = len(turned)
    out["generation_s"] = round(gen_s, 2)
    out["evaluation_s"] = round(time.perf_counter() - t0, 2)
    out["aligned_same_pairs"] = summarise(evaluate(pairs[:n_turned], modes=("fuzzy", "robust"),
                                                   baselines=False))
    # the same pairs' current scans turned by rolling the recorded arrays (whole degrees)
    rng = np.random.default_rng(BENCH_SEED)
    rolled = []
    for sp in pairs[:4 if quick else ROLLED_PAIRS]:
        k = int(rng.integers(0, 360))
        rolled.append(scenes.ScenePair(sp.target, scenes.rolled_scan(sp.current, k), sp.truth_l_mm,
                                       sp.truth_alpha_deg, sp.room_seed, None, float(k)))
    out["rolled_arrays"] = summarise(evaluate(rolled, modes=("fuzzy", "robust"), baselines=False))
    out["rolled_arrays"]["pairs"] = len(rolled)
    return out


def run(quick, full=False):
    n_pairs = 24 if quick else 240
    t0 = time.perf_counter()
    pairs = scenes.generate_pairs(n_pairs, seed=BENCH_SEED)
    gen_s = time.perf_counter() - t0
    report = {"speed": _speed(_timing_pair(pairs), quick, full)}
    acc = summarise(evaluate(pairs, compass=True))
    acc["pairs"] = len(pairs)
    acc["seed"] = BENCH_SEED
    acc["generation_s"] = round(gen_s, 2)
    report["accuracy"] = acc
    report["turned"] = _turned(pairs, quick)
    # The last approach of a homing run: baselines 30–300 mm (outside the 0.3–1.5 m goal range).
    short = scenes.generate_pairs(8 if quick else 80, seed=SHORT_SEED, min_baseline_mm=30.0,
                                  max_baseline_mm=300.0)
    report["short_baselines"] = summarise(evaluate(short, baselines=False))
    report["short_baselines"]["pairs"] = len(short)
    mis, injected = mismatch_experiment(pairs)
    report["mismatch"] = {name: summarise(e) for name, e in mis.items()}
    report["mismatch"]["pairs_with_injected_mismatch"] = injected
    rng = np.random.default_rng(4)
    report["exactness"] = oracle.exactness_report(8 if quick else 60, rng)
    return report
