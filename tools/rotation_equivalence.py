"""Does a change to the rotation estimate's speed leave its answers alone? Record, then compare.

The speed work on ``method/rotation.py`` (and the helpers it calls: matching, fusion's pair
covariances) must not change an answer. This tool records, on a fixed set of scene pairs, what
``rotation.estimate`` and the solves on it answer, and compares a later run with the record:

* the pairs: the bench's first 120 turned pairs (``bench.core``: ``BENCH_SEED``, the current place
  scanned at ``scenes.turned_headings``), the bench's timing pair (the one ``homing bench`` times,
  aligned, as it is timed) and the changed-world sets (``evaluation.changed.SETS``: every set whole,
  220 pairs), each estimated from its scans with their profiles as ``homing solve`` runs it; with
  ``--base ROOM`` (repeatable) also those sets moved to the rooms from ROOM on
  (``changed.rebased``, ``--pairs`` each, default 20), each changed pair with its unchanged twin
  (group ``base``; the rooms kept for the verdict, ``changed.VERDICT_ROOMS``, are refused);
* per pair: φ, σ_φ, fixed, the reason, support, the alternative and its support, the basins tried,
  every figure of the choice (evidence, pose and edge checks), the pairs kept and the pairs set
  aside (of the first 40 turned pairs also the estimate told the turn: the true φ held, and the
  true φ + 0.2° ± 0.5°); and the ``fuzzy`` and ``robust`` solves on that rotation (answerable, l, α, the home
  heading, the reason, the uncertainty — σ_l, σ_α and the rest — and the features set aside).

Floats agree when |a − b| ≤ ``ATOL`` + ``RTOL`` × |b| (default 1e-9 and 1e-9: a reordered sum
of a few dozen terms differs in the last bits, nothing more); integers, strings, booleans and
index arrays must be equal. The reason strings carry rounded figures, so they are compared
exactly too.

    python tools/rotation_equivalence.py record before.json       # on the code as it was
    python tools/rotation_equivalence.py check before.json        # on the code as it is: exit 1
                                                                  # and the differences if any
    python tools/rotation_equivalence.py record b.json --base 670000 --base 750000 --pairs 20

Exit status: 0 when every pair agrees (or the record is written), 1 when some differ, 2 for bad
input (a ``--base`` whose sets reach the verdict's rooms, a record whose scenes cannot be read).

The reference can come from another checkout: ``PYTHONPATH=<that checkout>/host python
tools/rotation_equivalence.py record …``. ``record`` keeps the scenes beside the record
(``<file>.scenes.pickle``) and ``check`` reads them from there, so both runs see the same scans
whatever the code renders now. Rendering them takes a few minutes the first time (they are kept in
the bench's cache too, ``$HOMING_BENCH_CACHE``, under the digest of the code that rendered them).
"""

import argparse
import json
import math
import pickle
import sys
import time

import numpy as np

#: Float tolerance of ``check`` (absolute and relative).
ATOL = 1e-9
RTOL = 1e-9
#: Turned bench pairs compared, and of them those also estimated with a prior.
TURNED = 120
PRIORS = 40


def _scene_pairs(which, bases=(), n_base=20):
    """[(set, name, ScenePair)] of the compared sets (``which``: a subset of turned, timing, changed, base;
    ``bases``: the first rooms of rebased changed sets, ``n_base`` pairs a set, twins beside)."""
    from omnihoming.bench import cached
    from omnihoming.bench.core import BENCH_SEED, _timing_pair, _turned_pair
    from omnihoming.evaluation import changed, scenes

    out = []
    if "turned" in which or "timing" in which:
        pairs, room = [], BENCH_SEED
        while len(pairs) < 240:
            pairs += cached("room_pairs", (room, 300.0, 1500.0),
                            lambda: scenes.room_pairs(room, keep_world=True, min_baseline_mm=300.0,
                                                      max_baseline_mm=1500.0))
            room += 1
        pairs = pairs[:240]
        if "timing" in which:
            out.append(("timing", "timing", _timing_pair(pairs)))
        if "turned" in which:
            heads = scenes.turned_headings(TURNED, BENCH_SEED)
            out += [("turned", "turned %d" % k, _turned_pair(sp, h))
                    for k, (sp, h) in enumerate(zip(pairs[:TURNED], heads))]
    if "changed" in which:
        for s in changed.SETS:
            got = cached("equivalence_changed", (s.name, s.pairs, s.seed, s.rooms),
                         lambda: [_light(sp) for sp in changed.set_pairs(s.name)])
            out += [("changed", "%s %d" % (s.name, k), sp) for k, sp in enumerate(got)]
    for base in bases if "base" in which else ():
        for s in changed.rebased(base, n_base):
            got = cached("equivalence_rebased", (s.name, s.pairs, s.seed, s.rooms),
                         lambda: [(_light(a), _light(b)) for a, b in changed.changed_scene_pairs(
                             s.kind, s.pairs, s.seed, s.rooms, unchanged=True)])
            for k, (sp, twin) in enumerate(got):
                out += [("base", "%d %s %d" % (base, s.name, k), sp),
                        ("base", "%d %s %d twin" % (base, s.name, k), twin)]
    return out


def _light(sp):
    from omnihoming.evaluation.scenes import ScenePair

    return ScenePair(sp.target, sp.current, sp.truth_l_mm, sp.truth_alpha_deg, sp.room_seed, None,
                     sp.truth_rotation_deg)


def _plain(v):
    """JSON-able: arrays as lists, numpy scalars as Python ones."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, np.generic):
        return v.item()
    return v


def _rotation(rot):
    """Everything a ``Rotation`` answers."""
    return {"phi_deg": rot.phi_deg, "sigma_deg": rot.sigma_deg, "fixed": rot.fixed,
            "reason": rot.reason, "support": rot.support, "alternative_deg": rot.alternative_deg,
            "alternative_support": rot.alternative_support, "candidates": rot.candidates,
            "pairs": rot.pairs, "rejected": rot.rejected, "evidence": rot.evidence}


def answers(sp, priors=False):
    """What the estimate and the solves on it answer for one pair (a JSON-able dict); with
    ``priors`` also the estimate told the turn (``prior``: the true φ held, and the true φ + 0.2°
    ± 0.5°, as ``homing solve --rotation`` passes it)."""
    from omnihoming.method.solve import estimate_rotation, solve

    rot = estimate_rotation(sp.target, sp.current)
    out = {"rotation": _rotation(rot)}
    if priors:
        truth = sp.truth_rotation_deg
        out["held"] = _rotation(estimate_rotation(sp.target, sp.current, prior=(truth, 0.0)))
        out["prior"] = _rotation(estimate_rotation(sp.target, sp.current, prior=(truth + 0.2, 0.5)))
    for mode in ("fuzzy", "robust"):
        s = solve(sp.target, sp.current, mode, details=False, rotation=rot)
        out[mode] = {k: getattr(s, k) for k in ("answerable", "l_mm", "alpha_deg", "home_heading_deg",
                                                "reason", "uncertainty", "rejected")}
    return _plain(out)


#: Over a ``check``: floats compared, those not bit-for-bit equal, the largest relative gap.
_STATS = {"floats": 0, "inexact": 0, "max_rel": 0.0}


def _diff(a, b, path, out):
    """Differences of two JSON values beyond the tolerance, appended to ``out`` as strings."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append("%s.%s: only in %s" % (path, k, "the record" if k in b else "this run"))
            else:
                _diff(a[k], b[k], "%s.%s" % (path, k), out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append("%s: %d items, the record %d" % (path, len(a), len(b)))
        else:
            for k, (x, y) in enumerate(zip(a, b)):
                _diff(x, y, "%s[%d]" % (path, k), out)
    elif isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return
        _STATS["floats"] += 1
        if a != b:
            _STATS["inexact"] += 1
            _STATS["max_rel"] = max(_STATS["max_rel"], abs(a - b) / max(abs(b), 1e-300))
        if not (a == b or abs(a - b) <= ATOL + RTOL * abs(b)):
            out.append("%s: %r, the record %r" % (path, a, b))
    elif isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)):
        if type(a) is not type(b) or a != b:
            out.append("%s: %r, the record %r" % (path, a, b))
    elif not (isinstance(b, (int, float)) and a == b):
        # an int against a float of the same value is one number (a sum of weights may be 3 or 3.0)
        out.append("%s: %r, the record %r" % (path, a, b))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=("record", "check"))
    ap.add_argument("file", help="the record (written by record, read by check)")
    ap.add_argument("--sets", default="timing,turned,changed,base",
                    help="which pairs: timing, turned, changed, base (the --base rooms';"
                         " comma-separated; default all)")
    ap.add_argument("--base", type=int, action="append", default=[], metavar="ROOM",
                    help="record: also the changed sets moved to the rooms from ROOM on, each pair"
                         " with its twin (repeatable)")
    ap.add_argument("--pairs", type=int, default=20, help="--base: pairs per set (default 20)")
    args = ap.parse_args(argv)
    which = set(args.sets.split(","))
    from omnihoming.evaluation import changed
    from omnihoming.errors import BadInput

    try:
        for base in args.base:
            changed.rebased(base, args.pairs)
            lo, hi = changed.VERDICT_ROOMS
            # the last set's rooms start 4000 on and hold at least one pair each
            if base < hi and base + 4000 + 5 * args.pairs >= lo:
                raise BadInput("rooms %d-%d are kept for the next held-out check" % (lo, hi - 1))
    except BadInput as e:
        print("rotation_equivalence: %s" % e, file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    scenes_file = args.file + ".scenes.pickle"
    if args.action == "record":
        pairs = _scene_pairs(which, args.base, args.pairs)
        with open(scenes_file, "wb") as fh:
            pickle.dump(pairs, fh, protocol=pickle.HIGHEST_PROTOCOL)
    else:
        try:
            with open(scenes_file, "rb") as fh:
                pairs = pickle.load(fh)
        except OSError as e:
            print("cannot read the record's scenes %s: %s (record again)" % (scenes_file, e.strerror),
                  file=sys.stderr)
            return 2
        pairs = [(group, name, sp) for group, name, sp in pairs if group in which]
    t1 = time.perf_counter()
    got, est_s = {}, 0.0
    for group, name, sp in pairs:
        t = time.process_time()
        got[name] = answers(sp, priors=group == "turned" and int(name.split()[-1]) < PRIORS)
        est_s += time.process_time() - t
    print("%d pairs (scenes %.0f s, answers %.1f s CPU)" % (len(pairs), t1 - t0, est_s),
          file=sys.stderr)
    if args.action == "record":
        with open(args.file, "w") as fh:
            json.dump(got, fh)
        print("recorded %d pairs in %s" % (len(got), args.file))
        return 0
    with open(args.file) as fh:
        ref = json.load(fh)
    got = json.loads(json.dumps(got))  # the same JSON round trip as the record's
    diffs = []
    for name in got:
        if name not in ref:
            diffs.append("%s: not in the record" % name)
        else:
            _diff(got[name], ref[name], name, diffs)
    for line in diffs[:60]:
        print(line)
    n_bad = len({d.split(".")[0].split(":")[0] for d in diffs})
    print("%d of %d pairs differ (float tolerance %g + %g×|x|); of %d floats %d not bit-for-bit"
          " equal, the largest relative gap %.2g" % (n_bad, len(got), ATOL, RTOL, _STATS["floats"],
                                                     _STATS["inexact"], _STATS["max_rel"]))
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
