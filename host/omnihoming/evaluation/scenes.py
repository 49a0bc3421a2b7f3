"""Generated scene pairs with known truth, from the virtual board's own world and edge code.

Each scene is a random room from ``evaluation/worlds.random_scene`` (3–8 m rooms, textured walls,
3–7 textured boxes) with place pairs 0.3–1.5 m apart. Every place is scanned with the virtual board's
sensor physics (``boards/virtual/sensors``: blur, illumination drift, ADC noise, wide-beam
nearest-echo sonar with dropouts and range noise; computed by ``evaluation/render``, the same
bytes on numpy) and its features are extracted by the firmware's
``edges`` module, exactly what the board would send. Nothing is cached; everything is deterministic
in the seed. Truth (the places' positions) is in each scan's ``meta.pose``.

``python -m omnihoming.evaluation.scenes --calibrate`` reruns the calibration of docs/CALIBRATION.md.
"""

import argparse
import json
import math
import random
import sys
from array import array
from dataclasses import dataclass

import numpy as np

from omnihoming.evaluation import render
from omnihoming.evaluation.evaluate import evaluate, summarise
from omnihoming.evaluation.worlds import random_scene
from omnihoming.fw import FIRMWARE_DIR, edges, sensors, world as world_mod
from omnihoming.method import fuzzify, solve
from omnihoming.method.config import DEFAULT
from omnihoming.method.fuzzify import range_bias_mm, range_number
from omnihoming.method.geometry import truth_from_places
from omnihoming.scanfile import Feature, Scan

#: Scenes used to calibrate the method's constants (docs/CALIBRATION.md); the bench evaluates on
#: ``bench.core.BENCH_SEED`` onwards, a range that never overlaps this one (the two differ by 10⁴
#: and neither set has 10⁴ scenes).
CALIBRATION_SEED = 10260
#: Place pairs per generated room.
PAIRS_PER_ROOM = 4


@dataclass
class ScenePair:
    target: object  # scanfile.Scan, meta.pose = target place
    current: object  # scanfile.Scan, meta.pose = current place
    truth_l_mm: float
    truth_alpha_deg: float
    room_seed: int
    world: object = None  # the boards.virtual.world.World (for calibration's true ranges)
    truth_rotation_deg: float = 0.0  # φ = current heading − target heading (ccw, degrees)
    kind: str = "unchanged"  # the world's change between the scans (evaluation/changes.KINDS)
    changes: list = None  # what changed (changes.changed_world's list), None when nothing did


def scan_at(world_obj, pose_mm, noise_seed, name="", heading_deg=0.0):
    """One simulated 360° scan at ``pose_mm``: raw profiles and the firmware's features.

    ``heading_deg``: the world bearing of the scanner's index mark (ccw), rendered in hundredths of a
    degree (the rig's unit); ``meta.pose.heading_deg`` records the heading rendered.
    """
    heading_cdeg = int(round(heading_deg * 100.0)) % 36000
    # sensors.simulate_scan(sensors.Rig(world_obj, pose_mm, ...)) byte for byte, on numpy
    intensity, ranges = render.scan(world_obj, pose_mm, seed=noise_seed, heading_cdeg=heading_cdeg)
    records = edges.extract(intensity, ranges)
    return Scan(intensity=list(intensity), intensity_step_deg=0.1, ranges_mm=list(ranges),
                range_step_deg=360.0 / len(ranges), max_mm=sensors.SONAR_MAX_MM,
                features=[Feature.from_record(r) for r in records],
                meta={"board": "virtual", "scene": name, "noise_seed": noise_seed,
                      "pose": {"x_mm": pose_mm[0], "y_mm": pose_mm[1],
                               "heading_deg": heading_cdeg / 100.0}})


def room_pairs(room, limit=None, keep_world=False, min_baseline_mm=300.0, max_baseline_mm=1500.0):
    """The ScenePairs of generated room ``room``: its PAIRS_PER_ROOM place pairs (fewer if its free
    space holds fewer), the first ``limit`` of them if given, baselines uniform in
    [min_baseline_mm, max_baseline_mm]."""
    # random_scene keeps both places of a pair inside the walls and clear of every surface
    d, places = random_scene(room, n_pairs=PAIRS_PER_ROOM, min_baseline_mm=min_baseline_mm,
                             max_baseline_mm=max_baseline_mm)
    w = world_mod.World.from_dict(d)
    out = []
    for k, (t, c) in enumerate(places[:limit]):
        name = "room %d pair %d" % (room, k)
        # Distinct noise streams per scan (a real sensor draws fresh noise every scan).
        ts = scan_at(w, t, noise_seed=(room * 64 + 2 * k + 1) & 0x7FFFFFFF, name=name)
        cs = scan_at(w, c, noise_seed=(room * 64 + 2 * k + 2) & 0x7FFFFFFF, name=name)
        out.append(ScenePair(ts, cs, *truth_from_places(t, c), room, w if keep_world else None))
    return out


def generate_pairs(n, seed, keep_world=False, min_baseline_mm=300.0, max_baseline_mm=1500.0):
    """``n`` ScenePairs from rooms ``seed``, ``seed + 1``, … (``room_pairs`` of each in turn),
    baselines uniform in [min_baseline_mm, max_baseline_mm] (default: local homing's 0.3–1.5 m, docs/METHOD.md)."""
    out = []
    room = seed
    while len(out) < n:
        out.extend(room_pairs(room, n - len(out), keep_world, min_baseline_mm, max_baseline_mm))
        room += 1
    return out


def turned_headings(n, seed):
    """The headings (degrees, hundredths, uniform in [0, 360)) of ``turned_pairs(n, seed)``."""
    rng = random.Random(seed)
    return [rng.randrange(36000) / 100.0 for _ in range(n)]


def turned_pair(sp, heading_deg):
    """ScenePair ``sp`` (its world kept) with the current place scanned again at ``heading_deg``
    (same noise stream), rendered by the simulator at that heading; the world is not kept."""
    meta = sp.current.meta
    pose = (meta["pose"]["x_mm"], meta["pose"]["y_mm"])
    cs = scan_at(sp.world, pose, meta["noise_seed"], name=meta["scene"], heading_deg=heading_deg)
    return ScenePair(sp.target, cs, sp.truth_l_mm, sp.truth_alpha_deg, sp.room_seed, None, heading_deg)


def turned_pairs(n, seed, heading_seed=None, **kw):
    """``n`` ScenePairs as ``generate_pairs(n, seed)``, with the robot turned between the scans:
    the current place is scanned at a heading uniform in [0, 360) (hundredths of a degree, drawn
    from ``heading_seed``, default ``seed``), rendered by the simulator at that heading; the target
    at heading 0. Same rooms, places and noise streams as the aligned pairs of that seed."""
    headings = turned_headings(n, seed if heading_seed is None else heading_seed)
    return [turned_pair(sp, h) for sp, h in zip(generate_pairs(n, seed, keep_world=True, **kw), headings)]


def rolled_scan(scan, turn_deg):
    """The scan a robot turned by ``turn_deg`` (a whole number of degrees) would have recorded,
    made by rolling the raw profiles (sample k of the result is sample k + turn of the input) and
    extracting the features again with the firmware's edge code."""
    k_i = int(round(turn_deg / scan.intensity_step_deg))
    k_r = int(round(turn_deg / scan.range_step_deg))
    n_i, n_r = len(scan.intensity), len(scan.ranges_mm)
    inten = array("H", (scan.intensity[(i + k_i) % n_i] for i in range(n_i)))
    ranges = array("H", (scan.ranges_mm[(i + k_r) % n_r] for i in range(n_r)))
    meta = dict(scan.meta)
    if isinstance(meta.get("pose"), dict):
        meta["pose"] = dict(meta["pose"], heading_deg=(meta["pose"].get("heading_deg", 0.0)
                                                       + turn_deg) % 360.0)
    return Scan(intensity=list(inten), intensity_step_deg=scan.intensity_step_deg,
                ranges_mm=list(ranges), range_step_deg=scan.range_step_deg, max_mm=scan.max_mm,
                features=[Feature.from_record(r) for r in edges.extract(inten, ranges)], meta=meta)


def default_world_pair(noise_seed=1):
    """The default world's target and current scans (the paper-like experiment, l = 67 cm, α = 244°)."""
    w = world_mod.World.load(str(FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json"))
    t, c = w.places["target"], w.places["current"]
    ts = scan_at(w, t, 2 * noise_seed + 1, "default")
    cs = scan_at(w, c, 2 * noise_seed + 2, "default")
    return ScenePair(ts, cs, *truth_from_places(t, c), -1, w)


def true_range_mm(world_obj, pose_mm, theta_deg):
    """The true distance from ``pose_mm`` to the first surface along ``theta_deg`` (ray cast)."""
    hit = world_obj.cast(float(pose_mm[0]), float(pose_mm[1]), math.radians(theta_deg))
    return None if hit is None else hit[0]


# --- calibration (docs/CALIBRATION.md) ----------------------------------------------------------


def feature_true_range_mm(world_obj, scan, theta_deg):
    """The true range of a feature of ``scan`` at θ̂ = ``theta_deg`` (its own frame): the nearest of
    the ray casts from the scan's true place at θ̂ and θ̂ ± 0.2° (so a feature on an occluding edge
    takes the near surface, the landmark itself), turned by the scan's heading; None: no hit."""
    pose = scan.meta["pose"]
    at = (pose["x_mm"], pose["y_mm"])
    heading = pose.get("heading_deg") or 0.0
    hits = [h for h in (true_range_mm(world_obj, at, theta_deg + heading + d) for d in (-0.2, 0.0, 0.2))
            if h]
    return min(hits) if hits else None


def feature_truth(scene_pairs):
    """Per feature of every scan: (r̂, true range, w_c, w_m, |g|) as an (n, 5) array.

    The true range is the ray cast from the true place at θ̂ (the nearest of θ̂ and θ̂ ± 0.2°, so a
    feature on an occluding edge takes the near surface, the landmark itself).
    """
    rows = []
    for sp in scene_pairs:
        for scan in (sp.target, sp.current):
            for f in scan.features:
                if f.r_mm <= 0:
                    continue
                true = feature_true_range_mm(sp.world, scan, f.theta_deg)
                if true is not None:
                    rows.append((f.r_mm, true, f.wc_deg, f.wm_deg, abs(f.g)))
    return np.array(rows)


def fit_range_bias(table, inlier_mm=400.0):
    """(fz_r_slope_gain, fz_r_min_wc_deg) minimising the median |truth − r̂ − bias| over inliers.

    Inliers: |truth − r̂| < inlier_mm (beyond that the reading is another object's echo, which
    no per-feature rule can predict; matching's consensus has to drop those pairs).
    """
    r, tr, wc = table[:, 0], table[:, 1], table[:, 2]
    err = tr - r
    inl = np.abs(err) < inlier_mm
    best = None
    for gain in np.arange(0.5, 1.51, 0.02):
        for wmin in np.arange(1.0, 10.01, 0.5):
            cfg = DEFAULT.replace(fz_r_slope_gain=float(gain), fz_r_min_wc_deg=float(wmin))
            mad = float(np.median(np.abs(err[inl] - range_bias_mm(r[inl], wc[inl], cfg))))
            if best is None or mad < best[0]:
                best = (mad, round(float(gain), 2), float(wmin))
    return {"fz_r_slope_gain": best[1], "fz_r_min_wc_deg": best[2], "residual_mad_mm": round(best[0], 1),
            "raw_mad_mm": round(float(np.median(np.abs(err[inl]))), 1),
            "inlier_fraction": round(float(inl.mean()), 3)}


def pair_range_errors(scene_pairs, cfg=DEFAULT):
    """The range errors of both readings of each matched landmark: (e_t, σ_t, e_c, σ_c), (n, 4).

    Pairs are matched with the turn told (``estimate_rotation(prior=(φ, 0))``, so the figure does
    not depend on the rotation's estimate); e is the centroid of the pair's r̃ (m + (b − a)/3, what
    robust fusion uses) less the true range ray-cast at its θ̂ as in ``feature_truth``, σ the
    triangle's (a + b)/(2√6). Needs the pairs' worlds (``keep_world``).
    """
    rows = []
    for sp in scene_pairs:
        rot = solve.estimate_rotation(sp.target, sp.current, cfg, prior=(sp.truth_rotation_deg or 0.0, 0.0))
        if not rot.fixed or rot.pairs is None or len(rot.pairs[0]) == 0:
            continue
        tgt, cur = solve.as_arrays(sp.target), solve.as_arrays(sp.current)
        ic, it = (np.asarray(x, int) for x in rot.pairs)
        r_t, r_c = fuzzify.fuzzify_pairs(cur, tgt, ic, it, cfg, bias_gain=cfg.robust_bias_gain)[:2]
        cols = []
        for number, scan, arrays, idx in ((r_t, sp.target, tgt, it), (r_c, sp.current, cur, ic)):
            true = [feature_true_range_mm(sp.world, scan, arrays["theta_deg"][k]) for k in idx]
            cols += [fuzzify.centroid(number) - np.array([np.nan if t is None else t for t in true]),
                     fuzzify.sigma(number)]
        rows.append(np.stack(cols, axis=1))
    out = np.concatenate(rows) if rows else np.zeros((0, 4))
    return out[np.isfinite(out).all(axis=1)]


def range_error_correlation(errors, inlier_mm=400.0):
    """Correlation of the two readings' errors of one landmark, each over its σ (Pearson), over the
    pairs whose readings both lie within ``inlier_mm`` of the truth (beyond, the echo is another
    surface's: matching's consensus drops those pairs). ``errors``: ``pair_range_errors``'s rows."""
    e = np.asarray(errors, float)
    inl = (np.abs(e[:, 0]) < inlier_mm) & (np.abs(e[:, 2]) < inlier_mm)
    zt, zc = e[inl, 0] / e[inl, 1], e[inl, 2] / e[inl, 3]
    return {"corr": round(float(np.corrcoef(zt, zc)[0, 1]), 3), "pairs": int(inl.sum()),
            "inlier_fraction": round(float(inl.mean()), 3)}


def range_coverage(table, cfg):
    """Fraction of features whose true range lies in the support of r̃, and the median width."""
    r, tr, wc, wm = table[:, 0], table[:, 1], table[:, 2], table[:, 3]
    m, a, b = range_number(r, wc, wm, cfg)
    inside = (tr >= m - a) & (tr <= m + b)
    inl = np.abs(tr - r) < 400.0
    return {"covered_all": round(float(inside.mean()), 3),
            "covered_inliers": round(float(inside[inl].mean()), 3),
            "support_median_mm": round(float(np.median(a + b)), 1)}


def _objective(summary, mode="fuzzy"):
    row = summary[mode]
    med, p90 = row["pos_err_median_mm"], row["pos_err_p90_mm"]
    if med is None or p90 is None:
        return float("inf")
    return med + 0.3 * p90


def calibrate(n_pairs=160, rounds=2, log=None):
    """Coordinate search of the method's tunable constants on the calibration scenes.

    Objective: fuzzy mode's median + 0.3 × p90 position error (mm). Returns a report dict.
    """
    log = log or (lambda *a: None)
    pairs = generate_pairs(n_pairs, CALIBRATION_SEED, keep_world=True)
    table = feature_truth(pairs)
    fit = fit_range_bias(table)
    log("range bias fit: %s" % fit)
    cfg = DEFAULT.replace(fz_r_slope_gain=fit["fz_r_slope_gain"], fz_r_min_wc_deg=fit["fz_r_min_wc_deg"])
    grid = {
        "fz_r_bias_gain": [0.0, 1.0, 1.5, 2.0, 2.5, 3.0],
        "fz_r_base_mm": [3.0, 6.0, 12.0, 20.0],
        "fz_r_rel": [0.0, 0.004, 0.01],
        "fz_r_border_mm": [0.0, 40.0, 80.0, 120.0, 160.0, 240.0],
        "fz_t_base_deg": [0.1, 0.3, 0.6],
        "match_delta_g": [0.3, 0.6, 1.0, 1.5],
        "match_epsilon": [0.8, 1.2, 1.6, 2.4],
        "match_consensus_tol_mm": [80.0, 120.0, 150.0, 200.0, 300.0],
    }
    # Step 1b: robust fusion's range inputs. The two readings' error correlation is measured and
    # taken (to 0.05); its bias gain is searched with robust's objective, the rotation estimated
    # (the joint fit weighs its pairs as robust fusion does); the objective without the
    # correlation is reported beside.
    corr = range_error_correlation(pair_range_errors(pairs, cfg))
    log("range error correlation: %s" % corr)
    cfg = cfg.replace(robust_range_corr=round(corr["corr"] * 20.0) / 20.0)

    def robust_objective(trial):
        return _objective(summarise(evaluate(pairs, modes=("robust",), baselines=False, cfg=trial)),
                          "robust")

    gain_trials = [(robust_objective(cfg.replace(robust_bias_gain=g)), g) for g in (1.0, 1.5, 2.0, 2.5, 3.0)]
    robust_score, gain = min(gain_trials, key=lambda x: x[0])
    cfg = cfg.replace(robust_bias_gain=gain)
    uncorrelated = robust_objective(cfg.replace(robust_range_corr=0.0))
    log("robust_bias_gain %s -> %s (%.2f; %.2f with the readings taken as uncorrelated)"
        % (["%.2f" % x for x, _ in gain_trials], gain, robust_score, uncorrelated))
    score = _objective(summarise(evaluate(pairs, modes=("fuzzy",), baselines=False, cfg=cfg)))
    log("start: %.2f" % score)
    for rnd in range(rounds):
        for name, values in grid.items():
            results = []
            for v in values:
                trial = cfg.replace(**{name: v})
                results.append((_objective(summarise(evaluate(pairs, modes=("fuzzy",), baselines=False,
                                                              cfg=trial))), v))
            s, v = min(results, key=lambda x: x[0])
            log("round %d %-24s %s -> %s (%.2f)" % (rnd, name, ["%.2f" % x for x, _ in results], v, s))
            if s < score:
                score, cfg = s, cfg.replace(**{name: v})
    final = summarise(evaluate(pairs, baselines=False, cfg=cfg))
    chosen = {name: getattr(cfg, name) for name in list(grid) + ["fz_r_slope_gain", "fz_r_min_wc_deg",
                                                                 "robust_range_corr", "robust_bias_gain"]}
    return {"pairs": len(pairs), "features": len(table), "seed": CALIBRATION_SEED,
            "range_bias_fit": fit, "range_error_correlation": corr,
            "robust_bias_gain_search": {str(g): round(x, 2) for x, g in gain_trials},
            "robust_objective_uncorrelated": round(uncorrelated, 2), "chosen": chosen,
            "objective": round(score, 2), "coverage": range_coverage(table, cfg), "accuracy": final}


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m omnihoming.evaluation.scenes",
                                description="calibrate the method's constants on generated scenes")
    p.add_argument("--calibrate", action="store_true", help="run the calibration of docs/CALIBRATION.md")
    p.add_argument("--pairs", type=int, default=160, help="calibration scene pairs (default 160)")
    args = p.parse_args(argv)
    if not args.calibrate:
        p.print_help()
        return 2
    report = calibrate(args.pairs, log=lambda msg: print(msg, file=sys.stderr))
    json.dump(report, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
