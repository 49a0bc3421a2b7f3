"""Bench section ``core``: speed of one solve beside its peers, accuracy on generated scenes, exactness.

* ``solve_ms``: median wall time of one fuzzy solve (matching to fused answer, 21 levels) on a scene
  pair with about 40 features each, the rotation between the scans estimated beforehand
  (``rotation_ms``: that estimate's own time; ``solve_with_rotation_ms``: both, and
  ``estimated_given_ratio`` the one over ``solve_ms``; ``robust_ms`` / ``robust_with_rotation_ms``
  and their ratio the same for the robust mode, estimated from the scans with their profiles as
  ``homing solve`` does; ``solve_cpu_ms``: the solve's CPU time, what other work on a shared
  machine does not inflate, and ``*_cpu_ms`` / ``estimated_given_cpu_ratio`` the others' in CPU
  time; ``solve_told_ms`` / ``solve_told_cpu_ms``: the fuzzy solve with the turn told instead
  (``rotation.given`` of the estimate's φ: no estimate's matched pairs to reuse, so it matches the
  features itself, as a robot that knows its heading solves), and ``estimated_told_ratio`` /
  ``estimated_told_cpu_ratio`` the estimated solve over it. These six (``solve``,
  ``solve_with_rotation``, ``solve_told``, ``rotation``, ``robust``, ``robust_with_rotation``)
  are timed side by side, ``SPEED_ROUNDS`` rounds each running every one
  in turn (``bench.interleaved_times``), wall and CPU time of the same calls: each figure is the
  median over the rounds, each ratio the median of the rounds' own ratios
  (``bench.interleaved_ratio``: a round's two times are a fraction of a second apart, so the load
  of that moment falls on both and cancels; the ratio of two medians taken apart would not), and
  ``*_ratio_iqr`` the rounds' quartiles of it, how much one run's ratio can vary;
  ``rotation_sparse_ms`` / ``rotation_sparse_cpu_ms``: the estimate on a sparse room's
  pair, ``sparse_pair`` (``SPARSE_TIMING``: a pair of the changed-world sets' sparse rooms,
  unchanged, whose features fix no rotation, so that the range profiles' whole registration and
  the echoes' fits from every start run — what a ``where`` costs in a room of plain walls and a
  few plain boxes); ``skfuzzy_ms`` /
  ``vertex_ms``: the same pipeline with the
  pair arithmetic done by scikit-fuzzy's chained operations / the vertex method (peers in
  ``omnihoming.peers``), their answers reported beside ours. scikit-fuzzy takes seconds per pair,
  so it is timed on one pair and scaled to all of them (``skfuzzy_pairs_timed`` says how many;
  none with ``--quick``, whose figures are not quoted);
  matching, fuzzification and fusion are included once. ``homing bench --full`` times it on
  4 pairs and also runs its whole solve for its answer (about a minute more).
* ``accuracy``: every mode on generated scene pairs (``evaluation.scenes``, the bench's own seed
  range, distinct from calibration's) and both heading-known baselines (ALV, ICP) on the first
  ``BASELINE_PAIRS`` of them (``baseline_pairs``): median and 90th-percentile errors of the
  distance |l − l_true| (mm), the bearing |α − α_true| (degrees) and the position |v − v_true| (mm).
  A pair with no answer counts as an infinite error (so it can only raise the percentiles).
* ``turned``: the robot turned between the scans: the first ``TURNED_PAIRS`` of the same pairs with
  the current place scanned again at a random heading (rendered by the simulator at that heading),
  per mode, with the rotation error and the home heading's error (in the current scan's frame);
  beside them the same pairs aligned (with ``known_robust``: the aligned pairs solved with the
  turn told, ``solve --rotation 0``, as a robot that keeps its heading would), the visual-compass
  baseline (φ from the intensity profiles' circular cross-correlation, then the solver) and
  ``rolled_arrays``: current scans turned by
  rolling their recorded arrays by whole degrees. ``accuracy`` carries the compass baseline too.
* ``short_baselines``: the same figures at 30–300 mm (the end of a homing run), where the paper's
  fuzzy distance is biased upwards (the COA of an l̃ whose support reaches 0).
* ``mismatch``: fuzzy and robust modes on pair sets with wrong matches (``mismatch_experiment``).
* ``exactness``: worst gap between our cuts and the brute-force sup-min oracle (``evaluation.oracle``).
* ``work``: how the figures were made: the accuracy sets are rendered and evaluated in ``workers``
  processes (``homing bench --workers N``; the figures are the same with any N, as one serial
  ``evaluate`` per set gives them), each pair rendered once (the turned set reuses the accuracy
  set's target scans and renders only the turned current ones) and each rotation estimated once per
  scan pair; ``render_s`` / ``evaluate_s``: the wall time of each stage. The ``speed`` figures are
  timed afterwards, in this process, with no worker left running (``speed_s``).
"""

import statistics
import time

import numpy as np

from omnihoming.bench import (Pool, cached, default_workers, interleaved_ratio, interleaved_times,
                              median_time_s)
from omnihoming.evaluation import changed, oracle, scenes
from omnihoming.evaluation.evaluate import evaluate, pair_rotation, scored_answer, summarise
from omnihoming.evaluation.evaluate import concat_errs as _concat
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, pair_vectors_mm, polar_to_xy
from omnihoming.method import rotation as rot_mod
from omnihoming.method.match import admissible, feature_arrays, match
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
#: Pairs of the heading-known baselines (ALV, ICP): the first of the bench's pairs. ICP's search
#: costs a third of the section's CPU time over all 240 (about 100 ms a pair); half of them keep
#: its figures (4× our errors) well apart from ours.
BASELINE_PAIRS = 120
#: Short-baseline pairs (30–300 mm) and random boxes of the exactness check.
SHORT_PAIRS = 80
EXACT_BOXES = 60
#: Rounds of the side-by-side timing of the solve with the rotation given and estimated
#: (``interleaved_times``: six calls, each repeated for 50 ms, about 0.3 s a round), and of
#: ``--quick``: 66 and 30 blocks of 50 ms, as many as the ten figures' seven (three) repeats each
#: took when they were timed one after another.
SPEED_ROUNDS = 11
SPEED_ROUNDS_QUICK = 5


def _timing_pair(scene_pairs, want=40):
    """The scene pair whose feature counts are closest to ``want`` each."""
    return min(scene_pairs, key=lambda sp: abs(len(sp.target.features) - want)
               + abs(len(sp.current.features) - want))


#: The sparse room's pair of ``rotation_sparse_ms``: (room, pair) of ``evaluation.changed``'s
#: sparse rooms (the "sparse all" set's first room), unchanged — one whose features fix no
#: rotation, so that the echoes' fits from every start run (``tests/test_bench_core_sparse.py``
#: checks that it still is).
SPARSE_TIMING = (changed.named_set("sparse all").seed, 1)


def _sparse_pair():
    """The ScenePair of ``SPARSE_TIMING`` (rendered once, then kept in the bench's cache)."""
    room, k = SPARSE_TIMING
    return cached("sparse_timing_pair", SPARSE_TIMING,
                  lambda: changed.room_changed_pairs(room, [k], "unchanged", rooms="sparse")[0])


def _sparse_speed(out, repeats):
    """``rotation_sparse_ms`` and its CPU twin into ``out``."""
    sp = _sparse_pair()
    out["sparse_pair"] = {"room": SPARSE_TIMING[0], "pair": SPARSE_TIMING[1],
                          "features_target": len(sp.target.features),
                          "features_current": len(sp.current.features)}
    out["rotation_sparse_ms"] = 1e3 * median_time_s(lambda: estimate_rotation(sp.target, sp.current),
                                                    repeats=repeats)
    out["rotation_sparse_cpu_ms"] = 1e3 * median_time_s(
        lambda: estimate_rotation(sp.target, sp.current), repeats=repeats, clock=time.process_time)


def _speed(sp, quick, full=False):
    out = {"features_target": len(sp.target.features), "features_current": len(sp.current.features)}
    tgt = feature_arrays(sp.target.features)
    cur = feature_arrays(sp.current.features)
    repeats = 3 if quick else 7
    # The rotation between the scans, estimated once: the fuzzy pipeline and its peers are timed
    # on it (the pair arithmetic is what they differ in).
    # The estimate reads the scans' profiles too (the pose check), as ``homing solve`` runs it.
    rot = estimate_rotation(sp.target, sp.current)
    ours = solve(tgt, cur, "fuzzy", details=False, rotation=rot)
    turned = rot_mod.turn_features(cur, rot.phi_deg) if rot.fixed else cur
    out["pairs_matched"] = len(match(turned, tgt)[0])
    # What not knowing the turn costs: the solve with the rotation estimated beside the solve with
    # it given, fuzzy and robust (robust's from the scans with their profiles, as ``homing solve``
    # and ``where`` run it: the pose check reads them), and the estimate alone — timed side by side
    # (``interleaved_times``: each round runs every one in turn), wall and CPU time of the same
    # calls. Each figure is the median over the rounds; each ratio the median of the rounds' own
    # ratios, whose two times were taken a fraction of a second apart under the same load.
    told = rot_mod.given(rot.phi_deg if rot.fixed else 0.0)
    timed = {
        "solve": lambda: solve(sp.target, sp.current, "fuzzy", details=False, rotation=rot),
        "solve_with_rotation": lambda: solve(sp.target, sp.current, "fuzzy", details=False),
        # the turn told (as a robot with a compass, or one that kept its heading, passes it):
        # ``rotation.given``, so the solve matches the features itself
        "solve_told": lambda: solve(sp.target, sp.current, "fuzzy", details=False, rotation=told),
        "rotation": lambda: estimate_rotation(sp.target, sp.current),
        "robust": lambda: solve(sp.target, sp.current, "robust", details=False, rotation=rot),
        "robust_with_rotation": lambda: solve(sp.target, sp.current, "robust", details=False),
    }
    rounds = SPEED_ROUNDS_QUICK if quick else SPEED_ROUNDS
    got = interleaved_times(timed, rounds=rounds)
    out["speed_rounds"] = rounds
    for name, (wall, cpu) in got.items():
        out[name + "_ms"] = 1e3 * statistics.median(wall)
        out[name + "_cpu_ms"] = 1e3 * statistics.median(cpu)
    for key, num, den in (("estimated_given", "solve_with_rotation", "solve"),
                          ("estimated_told", "solve_with_rotation", "solve_told"),
                          ("robust_estimated_given", "robust_with_rotation", "robust")):
        for clock, suffix in ((0, ""), (1, "_cpu")):
            ratio, quartiles = interleaved_ratio(got[num][clock], got[den][clock])
            out[key + suffix + "_ratio"] = ratio
            # the rounds' middle half: how far one run's ratio can be trusted
            out[key + suffix + "_ratio_iqr"] = (None if quartiles is None
                                                else [round(q, 3) for q in quartiles])
    out["measured_ms"] = 1e3 * median_time_s(lambda: solve(tgt, cur, "measured", details=False,
                                                           rotation=rot), repeats=repeats)
    _sparse_speed(out, repeats)
    vert = solve_with(vertex.solve_pair, tgt, cur, "fuzzy", rotation=rot)
    out["vertex_ms"] = 1e3 * median_time_s(lambda: solve_with(vertex.solve_pair, tgt, cur, "fuzzy",
                                                         rotation=rot), repeats=repeats)
    # scikit-fuzzy: time k pairs through its chain, scale to all pairs, add our own pipeline's time
    # (none in a quick run: its one pair takes seconds, and a quick run's figures are not quoted).
    ic, it = match(turned, tgt)
    k = 0 if quick else min(len(ic), 4 if full else 1)
    per_pair_s = None
    if k:
        sub = (ic[:k], it[:k])
        t0 = time.perf_counter()
        solve_with(skfuzzy_chain.solve_pairs, tgt, cur, "fuzzy", pairs=sub, rotation=rot)
        per_pair_s = (time.perf_counter() - t0) / k
    out["skfuzzy_pairs_timed"] = k
    # The time of k pairs (matching, fuzzification and fusion included) scaled to all pairs: the
    # chain's per-pair seconds dominate, so the pipeline's share (< 1%) is counted k/n times only.
    out["skfuzzy_ms"] = 1e3 * per_pair_s * len(ic) if k else None
    full_sk = None
    if full:
        full_sk = solve_with(skfuzzy_chain.solve_pairs, tgt, cur, "fuzzy", rotation=rot)
    out["skfuzzy_speedup"] = (out["skfuzzy_ms"] / out["solve_ms"]
                              if k and out["solve_ms"] > 0 else None)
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
        ok, _ = admissible(cur, tgt, cfg)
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


#: Scene pairs per evaluation task: small enough that the workers finish together.
CHUNK = 4


def _rendered(pool, sets):
    """``[scenes.generate_pairs(n, seed, keep_world=True, min_baseline_mm=lo,
    max_baseline_mm=hi) for n, seed, lo, hi in sets]``, the rooms of every set rendered by the
    pool at once (one wait for them all, not one per set)."""
    outs = [[] for _ in sets]
    rooms = [seed for _n, seed, _lo, _hi in sets]
    while True:
        batch = []  # (set, room) of every room still needed, each set's in order
        for k, (n, _seed, lo, hi) in enumerate(sets):
            more = range(rooms[k], rooms[k] + -(-(n - len(outs[k])) // scenes.PAIRS_PER_ROOM))
            batch += [(k, (r, lo, hi)) for r in more]
            rooms[k] = more.stop
        if not batch:
            return [out[:n] for out, (n, _seed, _lo, _hi) in zip(outs, sets)]
        got = pool.map(_render_room, [job for _k, job in batch], name="render %d rooms" % len(batch))
        for (k, _job), pairs in zip(batch, got):
            outs[k].extend(pairs)


def _render_room(args):
    room, min_baseline_mm, max_baseline_mm = args
    return cached("room_pairs", (room, min_baseline_mm, max_baseline_mm),
                  lambda: scenes.room_pairs(room, keep_world=True, min_baseline_mm=min_baseline_mm,
                                            max_baseline_mm=max_baseline_mm))


def _turned_pair(sp, heading_deg):
    """``scenes.turned_pair`` (its current scan rendered at ``heading_deg``), kept in the cache."""
    meta = sp.current.meta
    key = (sp.room_seed, meta["scene"], meta["noise_seed"], meta["pose"]["x_mm"],
           meta["pose"]["y_mm"], heading_deg)
    return cached("turned_pair", key, lambda: scenes.turned_pair(sp, heading_deg))


def _task(job):
    """One evaluation task (run in a worker): (kind, items, n_aligned, n_base) -> that kind's error
    lists.

    An accuracy task evaluates every mode and the compass on its pairs, the baselines (ALV, ICP) on
    its first ``n_base``, and its first ``n_aligned`` in fuzzy and robust mode alone (the turned
    figures' aligned twins), all on the one rotation estimated per pair.
    """
    kind, items, n_aligned, n_base = job
    if kind == "accuracy":
        errs = evaluate(items, compass=True, baselines=False)
        errs.update(evaluate(items[:n_base], modes=(), baselines=True))
        aligned = evaluate(items[:n_aligned], modes=("fuzzy", "robust"), baselines=False, known=True)
        return errs, mismatch_experiment(items), aligned
    if kind == "turned":
        return evaluate([_turned_pair(sp, h) for sp, h in items], baselines=False,
                        compass=True)
    if kind == "rolled":
        rolled = [scenes.ScenePair(sp.target, scenes.rolled_scan(sp.current, k), sp.truth_l_mm,
                                   sp.truth_alpha_deg, sp.room_seed, None, float(k))
                  for sp, k in items]
        return evaluate(rolled, modes=("fuzzy", "robust"), baselines=False)
    if kind == "short":
        return evaluate(items, baselines=False)
    raise ValueError(kind)


def _exactness(n, seed):
    return oracle.exactness_report(n, np.random.default_rng(seed))


def _chunks(kind, items, n_aligned=0, n_base=0):
    """Tasks of ``CHUNK`` items each; of the first ``n_aligned`` items the aligned twins, of the
    first ``n_base`` the baselines are evaluated too."""
    return [(kind, items[i:i + CHUNK], max(0, min(CHUNK, n_aligned - i)),
             max(0, min(CHUNK, n_base - i))) for i in range(0, len(items), CHUNK)]


def _light(sp):
    """``sp`` without its world (what the parent keeps of a rendered pair)."""
    return scenes.ScenePair(sp.target, sp.current, sp.truth_l_mm, sp.truth_alpha_deg, sp.room_seed,
                            None, sp.truth_rotation_deg)


def accuracy_figures(n_pairs, n_turned, n_rolled, n_short, n_exact, workers=None, n_base=None,
                     pool=None):
    """Every accuracy figure of the section (everything but ``speed``), and the pairs (worlds
    dropped) for the speed figures.

    The scene sets are rendered and evaluated in ``pool`` (else a ``Pool`` of ``workers``
    processes, default one per core): rooms, then chunks of ``CHUNK`` pairs, each a call of its own
    whose errors depend on its pairs only; the errors are put back together in pair order, so the
    figures are those of one serial ``evaluate`` per set.
    """
    if pool is None:
        with Pool(default_workers() if workers is None else workers) as own:
            return accuracy_figures(n_pairs, n_turned, n_rolled, n_short, n_exact, n_base=n_base,
                                    pool=own)
    t0 = time.perf_counter()
    exact = pool.submit(_exactness, n_exact, 4)
    pairs, short = _rendered(pool, [(n_pairs, BENCH_SEED, 300.0, 1500.0),
                                    (n_short, SHORT_SEED, 30.0, 300.0)])
    render_s = time.perf_counter() - t0
    headings = scenes.turned_headings(n_turned, BENCH_SEED)
    rng = np.random.default_rng(BENCH_SEED)
    rolls = [int(rng.integers(0, 360)) for _ in range(n_rolled)]
    light = [_light(sp) for sp in pairs]
    jobs = (_chunks("turned", list(zip(pairs[:n_turned], headings)))
            + _chunks("accuracy", light, n_turned, n_pairs if n_base is None else n_base)
            + _chunks("rolled", list(zip(light[:n_rolled], rolls)))
            + _chunks("short", [_light(sp) for sp in short]))
    results = pool.map(_task, jobs, name="evaluate")
    exactness = exact.result()
    by_kind = {}
    for (kind, _items, _n, _b), result in zip(jobs, results):
        by_kind.setdefault(kind, []).append(result)
    acc_errs = _concat([errs for errs, _mis, _aligned in by_kind["accuracy"]])
    report = {}
    acc = summarise(acc_errs)
    acc["pairs"] = len(pairs)
    acc["baseline_pairs"] = len(acc_errs["icp"]["pos"])
    acc["seed"] = BENCH_SEED
    report["accuracy"] = acc
    # The turned-robot figures: the first n_turned pairs, the current place scanned at a heading.
    turned = summarise(_concat(by_kind["turned"]))
    turned["pairs"] = n_turned
    # ... beside the same pairs aligned (the accuracy set's first pairs)
    turned["aligned_same_pairs"] = summarise(_concat([a for _e, _m, a in by_kind["accuracy"]]))
    # ... and the same pairs' current scans turned by rolling the recorded arrays (whole degrees)
    turned["rolled_arrays"] = summarise(_concat(by_kind["rolled"]))
    turned["rolled_arrays"]["pairs"] = n_rolled
    report["turned"] = turned
    # The last approach of a homing run: baselines 30–300 mm (outside the 0.3–1.5 m goal range).
    report["short_baselines"] = summarise(_concat(by_kind["short"]))
    report["short_baselines"]["pairs"] = len(short)
    mis = [m for _errs, (m, _n), _aligned in by_kind["accuracy"]]
    report["mismatch"] = {name: summarise(_concat([m[name] for m in mis])) for name in mis[0]}
    report["mismatch"]["pairs_with_injected_mismatch"] = sum(n for _e, (_m, n), _a in by_kind["accuracy"])
    report["exactness"] = exactness
    report["work"] = {"workers": pool.workers,
                      "scans_rendered": 2 * (len(pairs) + len(short)) + n_turned,
                      "render_s": round(render_s, 2),
                      "evaluate_s": round(time.perf_counter() - t0 - render_s, 2)}
    return report, light


#: ``homing bench`` calls this section's ``prepare`` after the others': it waits for its own calls
#: (the evaluation needs the rendered rooms), so theirs are queued before it waits.
PREPARE_ORDER = 1


def prepare(quick, full=False, pool=None):
    """The section's untimed work: every accuracy figure (``accuracy_figures`` at the section's
    sizes, in ``pool``, else in one process per core) and the pairs for the speed figures."""
    sizes = (24, 12, 4, 8, 8) if quick else (240, TURNED_PAIRS, ROLLED_PAIRS, SHORT_PAIRS, EXACT_BOXES)
    return accuracy_figures(*sizes, n_base=12 if quick else BASELINE_PAIRS, pool=pool)


def run(quick, full=False, workers=None, prepared=None):
    """The section's figures: ``prepared`` (else ``prepare`` in ``workers`` processes, default one
    per core), then the speed figures, timed in this process with no worker running."""
    if prepared is None:
        with Pool(default_workers() if workers is None else workers) as pool:
            prepared = prepare(quick, full, pool=pool)
    figures, pairs = prepared
    t0 = time.perf_counter()
    report = {"speed": _speed(_timing_pair(pairs), quick, full)}
    report.update(figures)
    report["work"] = dict(report["work"], speed_s=round(time.perf_counter() - t0, 2))
    return report
