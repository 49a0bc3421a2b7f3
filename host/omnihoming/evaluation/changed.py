"""Changed-world scene pairs with truth: the world changed between the two scans, and the table of
how the method answers on them beside the same pairs unchanged.

Each pair is a generated room (``worlds.random_scene``: the evaluation's rooms, or ``sparse`` ones:
plain walls, 2–4 plain boxes) and a place pair in it, as ``scenes.room_pairs`` makes them: the
target scanned in the room as it was, at heading 0; the current place scanned in a changed copy of
the room (``changes.changed_world``: people, furniture, light, or all at once) with the robot
turned by a heading uniform in [0°, 360°). Its *unchanged twin* is the same pair with the current
place scanned in the room as it was — same heading, same noise stream —, so the two differ by the
change alone. Truth: the places (``meta.pose``), the true rotation (``truth_rotation_deg``), and
what changed (``ScenePair.changes``). Deterministic in the seeds; the seeds (``SETS``, from
``CHANGED_SEED``) lie apart from the calibration's (``scenes.CALIBRATION_SEED``) and the bench's
(``bench.core.BENCH_SEED``, ``SHORT_SEED``, ``bench.locate.ROOM_SEED``, ``EMPTY_SEED``): no room is
in two of them.

Use::

    from omnihoming.evaluation import changed
    from omnihoming.evaluation.evaluate import evaluate, summarise

    pairs = changed.changed_scene_pairs("people", 40)            # [ScenePair], current scan changed
    twins = changed.changed_scene_pairs("people", 40, unchanged=True)   # [(changed, unchanged)]
    pairs = changed.set_pairs("sparse all")                      # one of the named SETS
    row = summarise(evaluate(pairs, modes=("robust",), baselines=False))["robust"]
    row["pos_err_median_mm"], row["pos_err_p90_mm"], row["unanswered"], row["confident_wrong"],
    row["within_2sigma_pos"]                                     # the table's figures
    table = changed.changed_table("robust", workers=2)           # every set, and its twins

The figures (``evaluate.summarise``; the σ and "confident wrong" are defined in ``evaluate``'s
docstring): median and 90th percentile of the position error (no answer counts as an infinite
error), the pairs with no answer, the confident wrong answers (error > max(100 mm, 3 σ_v)) and the
share of the answers within 2 σ_v. From the command line::

    python -m omnihoming.evaluation.changed                     # the table, robust mode, all sets
    python -m omnihoming.evaluation.changed --mode fuzzy --sets people,light --pairs 20 --json
    python -m omnihoming.evaluation.changed --base 220000 --pairs 60  # held out: rooms 220000 on
    python -m omnihoming.evaluation.changed --base 220000 --baselines 1500:2000  # the far band

``--baselines LO:HI`` (mm): the place pairs' baselines drawn in [LO, HI] instead of
``worlds.random_scene``'s 300–1500 mm (the same rooms, other pairs in them: a band's own check).
"""

import argparse
import json
import math
import os
import random
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from omnihoming.errors import BadInput
from omnihoming.evaluation.changes import KINDS, changed_world
from omnihoming.evaluation.evaluate import concat_errs, evaluate, summarise
from omnihoming.evaluation.scenes import PAIRS_PER_ROOM, ScenePair, scan_at
from omnihoming.evaluation.worlds import ROOM_MAKERS, random_scene
from omnihoming.fw import world as world_mod
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import truth_from_places
from omnihoming.method.solve import MODES

#: First room of the changed-world sets: 60260 onwards (calibration 10260, the core bench 20260 and
#: 30260, the locate bench 40260 and 90260; the sets below use under 5000 rooms, so no two meet).
CHANGED_SEED = 60260


@dataclass(frozen=True)
class ChangedSet:
    """A named changed-world set: ``pairs`` pairs of ``kind`` in ``rooms`` rooms from ``seed``;
    ``baselines``: (lo, hi) mm the pairs' baselines are drawn in (None: ``random_scene``'s)."""

    name: str
    kind: str
    rooms: str
    pairs: int
    seed: int
    baselines: tuple = None


#: The evaluation's changed-world sets, in the table's order: each kind alone and all at once in
#: the evaluation's rooms (9–27 features), and all at once in sparse rooms — 220 changed pairs.
#: Each set's rooms start 1000 apart (a set of n pairs uses about n / PAIRS_PER_ROOM rooms).
SETS = (
    ChangedSet("people", "people", "evaluation", 40, CHANGED_SEED),
    ChangedSet("furniture", "furniture", "evaluation", 40, CHANGED_SEED + 1000),
    ChangedSet("light", "light", "evaluation", 40, CHANGED_SEED + 2000),
    ChangedSet("all", "all", "evaluation", 60, CHANGED_SEED + 3000),
    ChangedSet("sparse all", "all", "sparse", 40, CHANGED_SEED + 4000),
)
SET_NAMES = tuple(s.name for s in SETS)


def named_set(name):
    """The ChangedSet called ``name`` (BadInput naming the sets when there is none)."""
    for s in SETS:
        if s.name == name:
            return s
    raise BadInput("unknown changed-world set %r (choose from %s)" % (name, ", ".join(SET_NAMES)))


#: The rooms [first, end) kept for the next held-out verdict (docs/CHANGED-WORLDS.md, "Used
#: ranges"): the development tools refuse to generate them, so nothing is chosen on them before.
VERDICT_ROOMS = (1400000, 1410000)


def rebased(base, pairs=None, baselines=None):
    """The SETS with their rooms moved to start at ``base`` (each set keeps its offset from
    CHANGED_SEED, its kind and its kind of room) and, with ``pairs``, that many pairs each: the
    same table on rooms the method was not chosen on (a held-out check). ``baselines``: (lo, hi)
    mm the pairs' baselines are drawn in (``baseline_bounds``; None: ``random_scene``'s)."""
    if int(base) < 0:
        raise BadInput("the first room must be 0 or more (got %d)" % int(base))
    if pairs is not None and int(pairs) < 1:
        raise BadInput("--pairs must be at least 1")
    bounds = baseline_bounds(baselines)
    return tuple(ChangedSet(s.name, s.kind, s.rooms, s.pairs if pairs is None else int(pairs),
                            int(base) + s.seed - CHANGED_SEED, bounds) for s in SETS)


def baseline_bounds(spec):
    """(lo, hi) mm from ``"LO:HI"`` or a pair (None stays None: ``random_scene``'s bounds);
    BadInput unless 0 < LO ≤ HI."""
    if spec is None:
        return None
    try:
        lo, hi = (float(v) for v in (spec.split(":") if isinstance(spec, str) else spec))
    except (TypeError, ValueError):
        raise BadInput("baselines must be LO:HI in mm (got %r)" % (spec,)) from None
    if not 0 < lo <= hi:
        raise BadInput("baselines must be 0 < LO <= HI mm (got %g:%g)" % (lo, hi))
    return lo, hi


def _scene(room, rooms, baselines):
    """``random_scene`` of ``room`` with PAIRS_PER_ROOM pairs, baselines in ``baselines``."""
    if baselines is None:
        return random_scene(room, n_pairs=PAIRS_PER_ROOM, rooms=rooms)
    return random_scene(room, n_pairs=PAIRS_PER_ROOM, min_baseline_mm=baselines[0],
                        max_baseline_mm=baselines[1], rooms=rooms)


def pair_heading_deg(room, k):
    """The robot's heading at the current place of pair ``k`` of ``room`` (hundredths of a degree,
    uniform in [0, 360); a string seed, so the same on every machine and run)."""
    return random.Random("changed heading %d %d" % (room, k)).randrange(36000) / 100.0


def change_seed(room, k, kind):
    """The seed of the change made for pair ``k`` of ``room`` (each kind its own)."""
    return ((room * 64 + k) * 8 + KINDS.index(kind) + 1) & 0x7FFFFFFF


def room_jobs(n, seed, rooms="evaluation", baselines=None):
    """[(room, [pair indices])]: the rooms from ``seed`` on and their pairs, ``n`` pairs in all
    (``baselines``: (lo, hi) mm, as ``room_changed_pairs``)."""
    if rooms not in ROOM_MAKERS:
        raise BadInput("unknown kind of room %r (choose from %s)" % (rooms, ", ".join(ROOM_MAKERS)))
    out, left, room = [], int(n), int(seed)
    while left > 0:
        _, places = _scene(room, rooms, baselines)
        ks = list(range(min(len(places), left)))
        if ks:
            out.append((room, ks))
            left -= len(ks)
        room += 1
    return out


def room_changed_pairs(room, ks, kind, rooms="evaluation", unchanged=False, keep_world=False,
                       baselines=None):
    """The changed ScenePairs of pairs ``ks`` of ``room`` (with ``unchanged``: (changed, twin)
    tuples). ``keep_world``: each pair keeps the world its current scan saw (the changed one; the
    twin's is the room as it was). ``baselines``: (lo, hi) mm the room's pairs' baselines are
    drawn in (None: ``random_scene``'s 300–1500 mm; other bounds, other pairs)."""
    if kind != "unchanged" and kind not in KINDS:
        raise BadInput("unknown kind of change %r (choose from unchanged, %s)" % (kind, ", ".join(KINDS)))
    d, places = _scene(room, rooms, baselines)
    w0 = world_mod.World.from_dict(d)
    out = []
    for k in ks:
        t, c = places[k]
        name = "%s room %d pair %d" % (rooms, room, k)
        # the noise streams of scenes.room_pairs (a real sensor draws fresh noise every scan)
        noise_t, noise_c = (room * 64 + 2 * k + 1) & 0x7FFFFFFF, (room * 64 + 2 * k + 2) & 0x7FFFFFFF
        heading = pair_heading_deg(room, k)
        ts = scan_at(w0, t, noise_t, name=name)
        truth = truth_from_places(t, c)
        if kind == "unchanged":
            wc, changes = w0, None
        else:
            dc, changes = changed_world(d, kind, change_seed(room, k, kind), keep_clear=(t, c))
            wc = world_mod.World.from_dict(dc)
        cs = scan_at(wc, c, noise_c, name=name, heading_deg=heading)
        cs.meta["change"] = kind
        sp = ScenePair(ts, cs, *truth, room, wc if keep_world else None, heading, kind, changes)
        if not unchanged:
            out.append(sp)
            continue
        cs0 = cs if kind == "unchanged" else scan_at(w0, c, noise_c, name=name, heading_deg=heading)
        out.append((sp, ScenePair(ts, cs0, *truth, room, w0 if keep_world else None, heading)))
    return out


def changed_scene_pairs(kind, n, seed=CHANGED_SEED, rooms="evaluation", unchanged=False,
                        keep_world=False, map=map):
    """``n`` changed-world ScenePairs of ``kind`` (``changes.KINDS``, or ``unchanged``) from the
    rooms ``seed``, ``seed + 1``, … of kind ``rooms`` (``evaluation`` or ``sparse``); with
    ``unchanged``: (changed, unchanged twin) tuples. ``map``: how the rooms are rendered (e.g. a
    process pool's ``map``; the pairs are the same with any)."""
    jobs = [(room, ks, kind, rooms, unchanged, keep_world) for room, ks in room_jobs(n, seed, rooms)]
    return [sp for got in map(_render_job, jobs) for sp in got]


def set_pairs(name, n=None, unchanged=False, keep_world=False, map=map):
    """The pairs of the named set (``SETS``), its first ``n`` if given."""
    s = named_set(name)
    return changed_scene_pairs(s.kind, s.pairs if n is None else min(int(n), s.pairs), s.seed,
                               s.rooms, unchanged, keep_world, map)


def _render_job(job):
    return room_changed_pairs(*job)


def evaluate_job(job):
    """Pairs of one room of a set, rendered and evaluated (a worker's call): (changed errs, twin
    errs)."""
    room, ks, kind, rooms, mode, cfg, baselines = job
    return evaluate_twins(room_changed_pairs(room, ks, kind, rooms, unchanged=True,
                                             baselines=baselines), mode, cfg)


def evaluate_twins(both, mode, cfg=None):
    """(changed errs, twin errs) of rendered (changed, unchanged twin) pairs in ``mode``."""
    return (evaluate([c for c, _ in both], modes=(mode,), baselines=False, cfg=cfg),
            evaluate([u for _, u in both], modes=(mode,), baselines=False, cfg=cfg))


#: The figures of each row of the table, from ``evaluate.summarise``.
FIGURES = ("pairs", "pos_err_median_mm", "pos_err_p90_mm", "unanswered", "confident_wrong",
           "within_2sigma_pos", "rotation_err_median_deg", "confident_wrong_answers")


def figures(row):
    """The table's figures of one ``summarise`` row."""
    return {k: row.get(k) for k in FIGURES}


def table_jobs(mode="robust", sets=None, n=None, cfg=None):
    """The work of ``changed_table``: (the ChangedSets, the jobs — one pair each, for
    ``evaluate_job`` —, the set name of each job). ``sets``: names of SETS or ChangedSets."""
    if mode not in MODES:
        raise BadInput("unknown mode %r (choose from %s)" % (mode, ", ".join(MODES)))
    cfg = cfg or DEFAULT
    chosen = [s if isinstance(s, ChangedSet) else named_set(s) for s in (sets or SET_NAMES)]
    jobs, owner = [], []
    for s in chosen:
        size = s.pairs if n is None else min(int(n), s.pairs)
        for room, ks in room_jobs(size, s.seed, s.rooms, s.baselines):
            for k in ks:  # one pair a job: small calls spread evenly over a pool
                jobs.append((room, [k], s.kind, s.rooms, mode, cfg, s.baselines))
                owner.append(s.name)
    return chosen, jobs, owner


def assemble_table(chosen, owner, results, mode="robust"):
    """The table from the results of ``table_jobs``'s jobs (``evaluate_job`` of each, in order)."""
    out = {}
    every_changed, every_twin = [], []
    for s in chosen:
        mine = [r for r, who in zip(results, owner) if who == s.name]
        ch = concat_errs([c for c, _ in mine])
        tw = concat_errs([u for _, u in mine])
        every_changed.append(ch)
        every_twin.append(tw)
        out[s.name] = {"kind": s.kind, "rooms": s.rooms, "seed": s.seed,
                       "changed": figures(summarise(ch)[mode]),
                       "unchanged": figures(summarise(tw)[mode])}
    out["all changed sets"] = {"changed": figures(summarise(concat_errs(every_changed))[mode]),
                               "unchanged": figures(summarise(concat_errs(every_twin))[mode])}
    return out


def changed_table(mode="robust", sets=None, n=None, cfg=None, map=map):
    """{set name: {"kind", "rooms", "seed", "changed": figures, "unchanged": figures}, …,
    "all changed sets": …} in ``mode``; ``sets``: names or ChangedSets (default all of SETS),
    ``n``: at most this many
    pairs per set; ``map``: how the rooms are evaluated (a pool's map; the table is the same)."""
    chosen, jobs, owner = table_jobs(mode, sets, n, cfg)
    return assemble_table(chosen, owner, list(map(evaluate_job, jobs)), mode)


def _mm(v):
    return "—" if v is None else ("%.1f" % v if v < 1e4 else "∞")


def format_table(table, mode="robust"):
    """The table as text, one row per set: the changed figures, then the unchanged twins'."""
    head = ("set", "pairs", "median", "p90", "unans.", "conf. wrong", "≤2σ", "| unchanged:", "median",
            "p90", "unans.", "conf. wrong", "≤2σ")
    lines = ["%s mode; position errors in mm; conf. wrong = error > max(100 mm, 3σ_v), "
             "σ_v = √(σ_l² + (l·σ_α)²)" % mode,
             "%-18s %5s %7s %7s %6s %11s %6s %11s %7s %7s %6s %11s %6s" % head]
    for name, row in table.items():
        c, u = row["changed"], row["unchanged"]

        def cells(f):
            w2 = f["within_2sigma_pos"]
            return ("%7s" % _mm(f["pos_err_median_mm"]), "%7s" % _mm(f["pos_err_p90_mm"]),
                    "%6d" % (f["unanswered"] or 0), "%11d" % (f["confident_wrong"] or 0),
                    "%6s" % ("—" if w2 is None else "%.0f%%" % (100 * w2)))
        lines.append("%-18s %5d %s %s %s %s %s %11s %s %s %s %s %s" % (
            (name, c["pairs"]) + cells(c) + ("|",) + cells(u)))
    for side in ("changed", "unchanged"):
        for name, row in table.items():
            if name == "all changed sets":
                continue
            for a in row[side]["confident_wrong_answers"] or ():
                lines.append("  confident wrong in %s%s: %.0f mm off, σ_v %.0f mm" % (
                    name, "" if side == "changed" else " (unchanged twin)", a["pos_err_mm"],
                    a["pos_sigma_mm"]))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m omnihoming.evaluation.changed",
                                description="the method on changed-world scene pairs beside the "
                                            "same pairs unchanged")
    p.add_argument("--mode", default="robust", choices=MODES, help="solver mode (default robust)")
    p.add_argument("--sets", help="comma-separated set names (default all: %s)" % ", ".join(SET_NAMES))
    p.add_argument("--pairs", type=int, help="at most this many pairs per set (default: each set's own)")
    p.add_argument("--workers", type=int, default=None,
                   help="processes (default: one per core; 1: all in this process)")
    p.add_argument("--base", type=int, metavar="ROOM",
                   help="a held-out check: the same sets on the rooms from ROOM on (each set keeps "
                        "its offset: people ROOM, furniture ROOM+1000, ...), --pairs pairs each "
                        "(default each set's own); choose rooms no other seed of the project uses")
    p.add_argument("--baselines", metavar="LO:HI",
                   help="with --base: the pairs' baselines drawn in [LO, HI] mm (default 300:1500,"
                        " random_scene's): e.g. 1500:2000, the far band")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    args = p.parse_args(argv)
    try:
        sets = [s.strip() for s in args.sets.split(",")] if args.sets else None
        for name in sets or ():
            named_set(name)
        if args.pairs is not None and args.pairs < 1:
            raise BadInput("--pairs must be at least 1")
        n = args.pairs
        if args.baselines is not None and args.base is None:
            raise BadInput("--baselines needs --base (the project's sets keep their pairs; a"
                           " band's pairs go in rooms of their own)")
        if args.base is not None:
            moved = {s.name: s for s in rebased(args.base, args.pairs, args.baselines)}
            sets, n = [moved[name] for name in (sets or SET_NAMES)], None
        workers = args.workers or len(os.sched_getaffinity(0))
        t0 = time.perf_counter()
        if workers > 1:
            with ProcessPoolExecutor(max_workers=workers) as ex:
                table = changed_table(args.mode, sets, n, map=ex.map)
        else:
            table = changed_table(args.mode, sets, n)
    except BadInput as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    print("changed-world table in %.0f s (%d process%s)" % (time.perf_counter() - t0, workers,
                                                           "" if workers == 1 else "es"),
          file=sys.stderr)
    if args.json:
        print(json.dumps(table, indent=1, default=lambda v: None if isinstance(v, float) and math.isinf(v) else v))
    else:
        print(format_table(table, args.mode))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
