"""How the rotation's choice constants were chosen (docs/CALIBRATION.md, "The rotation's choice").

On development scenes — apart from the evaluation's changed-world sets (``evaluation.changed.SETS``,
rooms 60260 onwards) and the bench's (20260, 30260) — every hypothesis of ``rotation.estimate`` is
fitted once and its support, pose check and edge check kept, the fits of the poses the range
profiles propose (``ranges``) apart; then the choice is replayed for each combination of
``rot_pose_weight``, ``rot_edge_weight``, ``rot_margin``, ``rot_min_evidence``, ``rot_min_pose``
and ``rot_min_pairs`` — on the features' fits, and where that fixes no φ on all of them, as
``estimate`` does —, counting the pairs whose φ would be fixed more than 3° from the truth
("wrong") and the pairs left without a rotation ("refused"). The constants in ``method/config.py``
are the combination with the fewest refused for 3 wrong — near misses, 3.4–4.8° off (the σ of one
of them the check of a fixed pose widens to cover it; docs/CALIBRATION.md, "The rotation's choice").

    .venv/bin/python tools/rotation_choice.py            # ~15 minutes on this 2-core machine, busy
    .venv/bin/python tools/rotation_choice.py --echoes   # the echoes' registration, ~5 minutes

With ``--echoes``: on the sparse development sets, where the features fix no φ or fix it on fewer
than ``rot_few_pairs`` pairs, every pose the range profiles propose is laid by the echoes
(``echofit.fit``) once, and the echoes' choice is replayed over a grid of ``echo_min_inliers`` and
``echo_margin``, counting answers off by more than max(100 mm, 3σ) ("wrong") and refused, and the
share within 2σ for σ scales around ``echo_sigma_scale``.
"""

import argparse
import itertools
import json
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from omnihoming.evaluation import changed, scenes
from omnihoming.method import rotation as R
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import as_arrays

#: (kind of change, kind of room, pairs, first room): the development sets.
DEV_SETS = (("people", "evaluation", 30, 80000), ("furniture", "evaluation", 30, 81000),
            ("light", "evaluation", 30, 82000), ("all", "evaluation", 40, 83000),
            ("all", "sparse", 50, 84000), ("unchanged", "sparse", 30, 85000),
            ("all", "sparse", 50, 86000), ("people", "sparse", 30, 87000),
            ("furniture", "sparse", 30, 88000))
#: ... and the calibration rooms with the robot turned (headings of their own seed).
TURNED = (150, scenes.CALIBRATION_SEED, 4242)

GRID = {"rot_pose_weight": (0.0, 5.0, 10.0, 15.0), "rot_edge_weight": (0.0, 5.0, 10.0, 15.0),
        "rot_margin": (1.0, 1.5, 2.0, 2.5, 3.0), "rot_min_evidence": (0.0, 6.0, 7.0, 8.0, 9.0),
        "rot_min_pose": (0.12, 0.16, 0.2), "rot_min_pairs": (1.5, 2.0)}


def fitted(sp, cfg=DEFAULT):
    """(true φ, [(φ, support, pose check, edge check, from the range profiles)]) of every fit of
    one pair."""
    return sp.truth_rotation_deg, R.candidates(as_arrays(sp.target), as_arrays(sp.current), cfg,
                                               sp.target, sp.current)


def _choice(fits, pose_w, edge_w, margin, floor, min_pose, min_pairs, cfg):
    """The replayed choice over fits: (chosen φ, fixed)."""
    ev = [f[1] + pose_w * f[2] + edge_w * f[3] for f in fits]
    k = int(np.argmax(ev))
    alt = max((ev[j] for j, f in enumerate(fits)
               if abs(wrap180(f[0] - fits[k][0])) > cfg.rot_distinct_deg), default=0.0)
    ok = (fits[k][1] >= min_pairs and ev[k] >= floor and ev[k] - alt >= margin
          and fits[k][2] >= min_pose)
    return fits[k][0], ok


def replay(rows, pose_w, edge_w, margin, floor, min_pose=DEFAULT.rot_min_pose,
           min_pairs=DEFAULT.rot_min_pairs, cfg=DEFAULT):
    """(wrong, refused) of the choice with these constants over ``fitted`` rows: on the features'
    fits, and where those fix no φ, on every fit (the range profiles' poses joining)."""
    wrong = refused = 0
    for truth, fits in rows:
        alone = [f for f in fits if not (len(f) > 4 and f[4])]
        got = _choice(alone, pose_w, edge_w, margin, floor, min_pose, min_pairs, cfg) if alone else None
        if (got is None or not got[1]) and len(alone) < len(fits):
            got = _choice(fits, pose_w, edge_w, margin, floor, min_pose, min_pairs, cfg)
        if got is None or not got[1]:
            refused += 1
        elif abs(wrap180(got[0] - truth)) > 3.0:
            wrong += 1
    return wrong, refused


def _set_rows(job):
    kind, rooms, n, seed = job
    return [fitted(sp) for sp in changed.changed_scene_pairs(kind, n, seed, rooms)]


def _turned_rows(_):
    n, seed, heading_seed = TURNED
    return [fitted(sp) for sp in scenes.turned_pairs(n, seed, heading_seed=heading_seed)]


#: The echoes' registration (method/echofit.py): the sparse development sets it serves, and the
#: grid its choice is replayed over.
ECHO_SETS = tuple(s for s in DEV_SETS if s[1] == "sparse")
ECHO_GRID = {"echo_min_inliers": (0.4, 0.45, 0.5, 0.55, 0.6), "echo_margin": (0.05, 0.1, 0.15, 0.2)}


def _echo_set_rows(job):
    """Per pair of one development set where the features fix no φ or fix it on fewer than
    rot_few_pairs: [(the fits of every pose the registration proposes: (φ, C − T x, y mm,
    inliers, position error mm, the fit's 3 × 3 covariance as 9 floats))]."""
    from omnihoming.method import echofit, ranges
    kind, rooms, n, seed = job
    out = []
    for sp in changed.changed_scene_pairs(kind, n, seed, rooms):
        rot = R.estimate(as_arrays(sp.target), as_arrays(sp.current), DEFAULT.replace(echo_min_inliers=0.0),
                         sp.target, sp.current)
        if rot.fixed and rot.support >= DEFAULT.rot_few_pairs:
            continue
        tc, cc = echofit.cloud(sp.target), echofit.cloud(sp.current)
        reg = ranges.register(sp.target, sp.current)
        if tc is None or cc is None or reg is None:
            continue
        (tx, ty, _), (cx, cy, _) = sp.target.true_pose(), sp.current.true_pose()
        fits = []
        for h in R._range_hypotheses(reg, DEFAULT):
            f = echofit.fit(tc, cc, h.phi, h.d)
            if f is not None:
                fits.append((f.phi_deg, float(f.d_mm[0]), float(f.d_mm[1]), f.inliers,
                             float(np.hypot(f.d_mm[0] - (cx - tx), f.d_mm[1] - (cy - ty))),
                             [float(v) for v in np.asarray(f.cov, float).ravel()]))
        out.append(fits)
    return out


def echo_replay(rows, min_inliers, margin, scale):
    """(wrong, refused, answered, share within 2σ) of the echoes' choice with these constants,
    made by echofit's own ``ranked`` and ``clear`` on the stored fits; wrong is off by more than
    max(100 mm, 3σ) with σ_v = √(trace of C − T's covariance) at ``echo_sigma_scale`` = scale."""
    from omnihoming.method import echofit
    cfg = DEFAULT.replace(echo_min_inliers=min_inliers, echo_margin=margin, echo_sigma_scale=scale)
    wrong = refused = 0
    within = []
    for row in rows:
        fits = [echofit.EchoFit(f[0], np.array(f[1:3], float), np.reshape(np.asarray(f[5], float), (3, 3)),
                                f[3]) for f in row]
        off = {id(ef): f[4] for ef, f in zip(fits, row)}
        chosen, alt = echofit.ranked(fits, cfg)
        if not echofit.clear(chosen, alt, cfg):
            refused += 1
            continue
        sigma = math.sqrt(max(float(np.trace(chosen.d_cov(cfg))), 0.0))
        wrong += off[id(chosen)] > max(100.0, 3.0 * sigma)
        within.append(off[id(chosen)] <= 2.0 * sigma)
    return wrong, refused, len(within), float(np.mean(within)) if within else float("nan")


def echoes_main(args):
    """The echoes' constants: the grid's trade-off, and the σ scale that puts 95 % within 2σ."""
    if args.rows and os.path.exists(args.rows):
        with open(args.rows) as f:
            rows = json.load(f)
    else:
        with ProcessPoolExecutor(2) as ex:
            rows = [r for part in ex.map(_echo_set_rows, ECHO_SETS) for r in part]
        if args.rows:
            with open(args.rows, "w") as f:
                json.dump(rows, f)
    print("%d development pairs the features fix no rotation or few pairs" % len(rows), file=sys.stderr)
    print("wrong refused answered within2σ  " + "  ".join(ECHO_GRID))
    for combo in itertools.product(*ECHO_GRID.values()):
        w, r, a, share = echo_replay(rows, *combo, DEFAULT.echo_sigma_scale)
        print("%5d %7d %8d %9.3f  %s" % (w, r, a, share, "  ".join("%g" % v for v in combo)))
    for scale in (1.0, 2.0, 2.5, 3.0, 3.5, 4.0):
        w, r, a, share = echo_replay(rows, DEFAULT.echo_min_inliers, DEFAULT.echo_margin, scale)
        print("σ scale %.1f: within 2σ %.3f (wrong %d of %d answered)" % (scale, share, w, a))
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rows", help="JSON file of the fitted rows: read when it exists, else written")
    p.add_argument("--no-ranges", action="store_true",
                   help="replay without the fits of the poses the range profiles propose")
    p.add_argument("--echoes", action="store_true",
                   help="the echoes' registration's constants (method/echofit.py) on the sparse sets")
    args = p.parse_args(argv)
    if args.echoes:
        return echoes_main(args)
    if args.rows and os.path.exists(args.rows):
        with open(args.rows) as f:
            rows = [(t, [tuple(x) for x in fits]) for t, fits in json.load(f)]
    else:
        with ProcessPoolExecutor(2) as ex:
            parts = list(ex.map(_set_rows, DEV_SETS))
            parts.append(ex.submit(_turned_rows, None).result())
        rows = [r for part in parts for r in part]
        if args.rows:
            with open(args.rows, "w") as f:
                json.dump(rows, f)
    print("%d development pairs" % len(rows), file=sys.stderr)
    if args.no_ranges:  # the choice as it was before the range profiles proposed poses
        rows = [(t, [f for f in fits if not (len(f) > 4 and f[4])]) for t, fits in rows]
    results = sorted((*replay(rows, *combo), combo) for combo in itertools.product(*GRID.values()))
    # the fewest refused for each number of wrong φ (the trade-off), three combinations each
    print("wrong refused  " + "  ".join(GRID))
    for wrong in range(0, 8):
        for w, refused, combo in [r for r in results if r[0] == wrong][:3]:
            print("%5d %7d  %s" % (w, refused, "  ".join("%g" % v for v in combo)))
    # every development scene carries range profiles, where the choice weighs no edge check
    # (rot_edge_weight serves scans without them): the grid's edge weight is the one beside the
    # pose check, which the configuration's is 0
    current = tuple(0.0 if k == "rot_edge_weight" else getattr(DEFAULT, k) for k in GRID)
    print("the configuration's %s: wrong %d, refused %d" % (current, *replay(rows, *current)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
