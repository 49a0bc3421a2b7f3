"""Bench section ``locate``: which place am I near, over a generated multi-room library.

The set (``generate_set``): rooms from ``evaluation/worlds.random_scene`` (seeds of their own,
never calibration's or the core bench's); in each recorded room ``PLACES_PER_ROOM`` places are
recorded, each at a random heading, and for each place one query is scanned 0.1–0.8 m from it at
another random heading; queries are also scanned in rooms where no place is recorded. The answer
expected for a query in a recorded room is its nearest recorded place; in an unrecorded room,
``near: null``. The default run scans 20 rooms (40 places, 48 queries); the set is kept between
runs (``bench.cached``, with the time its generation took; the distractors too), rendered afresh
when the renderer's code changes or with ``homing bench --fresh``.

Figures: ``accuracy`` — ``near_correct`` (queries near a place whose ``near`` names it), ``top1`` /
``top5`` (it is the first / among the first five verified candidates), ``no_place_near_correct``
(queries in unrecorded rooms answered null), the median ``locate_ms``; ``by_library_size`` — the
same library padded to 10², 10³, 10⁴ places with distractors (``_padding``), the median
``locate_ms`` (and CPU ms) of 10 queries and the import time per place. docs/LOCATE.md has the 10⁴-place run on
real generated rooms. ``prepare`` scans the set and draws the distractors (untimed, beside the
other sections' untimed work); ``run`` times the imports and the locating, alone.
"""

import math
import os
import time
from dataclasses import astuple

import numpy as np

from omnihoming.bench import cached
from omnihoming.evaluation.scenes import scan_at
from omnihoming.evaluation.worlds import random_scene
from omnihoming.fw import world as world_mod
from omnihoming.locate import DEFAULT_TOP, locate
from omnihoming.places import PlaceLibrary
from omnihoming.scanfile import Feature, Scan, scan_to_doc

SECTION = "locate"

#: First room seed of the set (calibration: 10260…, core bench: 20260…, 30260…).
ROOM_SEED = 40260
#: ... and of the rooms with no recorded place.
EMPTY_SEED = 90260
PLACES_PER_ROOM = 2


def generate_set(n_rooms, n_empty, seed=ROOM_SEED, empty_seed=EMPTY_SEED, places_per_room=PLACES_PER_ROOM):
    """(places, queries): places [(name, Scan)], queries [(Scan, expected name or None)]."""
    rng = np.random.default_rng(seed)
    places, queries = [], []
    for room in range(seed, seed + n_rooms):
        try:
            d, pairs = random_scene(room, n_pairs=places_per_room, min_baseline_mm=100.0,
                                              max_baseline_mm=800.0)
        except world_mod.WorldError:  # a generated room the world loader refuses: skipped
            continue
        w = world_mod.World.from_dict(d)
        here = []
        for k, (t, _c) in enumerate(pairs):
            name = "r%d-p%d" % (room, k)
            scan = scan_at(w, t, noise_seed=(room * 64 + 2 * k + 1) & 0x7FFFFFFF, name=name,
                           heading_deg=float(rng.uniform(0.0, 360.0)))
            places.append((name, scan))
            here.append((name, t))
        for k, (_t, c) in enumerate(pairs):
            scan = scan_at(w, c, noise_seed=(room * 64 + 2 * k + 2) & 0x7FFFFFFF,
                           name="query r%d-%d" % (room, k), heading_deg=float(rng.uniform(0.0, 360.0)))
            nearest = min(here, key=lambda nt: math.hypot(nt[1][0] - c[0], nt[1][1] - c[1]))
            queries.append((scan, nearest[0]))
    for room in range(empty_seed, empty_seed + n_empty):
        try:
            d, pairs = random_scene(room, n_pairs=1)
        except world_mod.WorldError:
            continue
        w = world_mod.World.from_dict(d)
        if pairs:
            scan = scan_at(w, pairs[0][1], noise_seed=(room * 64 + 7) & 0x7FFFFFFF,
                           name="query empty r%d" % room, heading_deg=float(rng.uniform(0.0, 360.0)))
            queries.append((scan, None))
    return places, queries


#: Seed of the distractor places.
PAD_SEED = 40961


def _padding(places, start, stop, seed=PAD_SEED):
    """Distractor places ``start`` to ``stop`` − 1: each as many features as a generated place,
    every feature drawn from a random generated place's (its appearance and range kept, its bearing
    random) — the features' statistics without any room's arrangement (they time the search; what
    they say about accuracy is no more than that random clutter does not crowd the right place
    out). Place k is the same whatever the range asked for, so a library grows by adding more."""
    pool = [astuple(f)[1:] for _name, scan in places for f in scan.features]
    sizes = [len(scan.features) for _name, scan in places]
    out = []
    for k in range(start, stop):
        rng = np.random.default_rng((seed, k))
        picks = rng.integers(0, len(pool), sizes[k % len(sizes)])
        thetas = np.sort(rng.uniform(0.0, 359.99, len(picks)))
        feats = [Feature(float(t), *pool[i]) for t, i in zip(thetas, picks)]
        out.append(("pad-%05d" % k, Scan(features=feats, meta={})))
    return out


def _library(path, places):
    lib = PlaceLibrary(path)
    lib.put_many([(name, scan_to_doc(scan), scan) for name, scan in places])
    return lib


def _accuracy(lib, queries, top):
    hits = {"near_ok": 0, "top1": 0, "top5": 0, "null_ok": 0, "near_wrong": 0}
    n_pos = sum(1 for _s, exp in queries if exp is not None)
    times, cpu = [], []
    for scan, expected in queries:
        c0 = time.process_time()
        ans = locate(lib, scan, top=top)
        cpu.append(1e3 * (time.process_time() - c0))
        times.append(ans["locate_ms"])
        names = [c["name"] for c in ans["candidates"]]
        if expected is None:
            hits["null_ok"] += ans["near"] is None
            continue
        hits["near_ok"] += ans["near"] == expected
        hits["near_wrong"] += ans["near"] not in (None, expected)
        hits["top1"] += bool(names) and names[0] == expected
        hits["top5"] += expected in names[:5]
    n_neg = len(queries) - n_pos
    return {
        "queries_near_a_place": n_pos, "queries_in_unrecorded_rooms": n_neg,
        "near_correct": _frac(hits["near_ok"], n_pos),
        "near_wrong_place": _frac(hits["near_wrong"], n_pos),
        "top1": _frac(hits["top1"], n_pos), "top5": _frac(hits["top5"], n_pos),
        "no_place_near_correct": _frac(hits["null_ok"], n_neg),
        "locate_ms_median": round(float(np.median(times)), 2),
        # CPU time: what other work on a shared machine does not inflate
        "locate_cpu_ms_median": round(float(np.median(cpu)), 2),
    }


def _frac(k, n):
    return round(k / n, 4) if n else None


def _sizes(quick):
    """(recorded rooms, unrecorded rooms, library sizes) of a run."""
    return (4, 2, (100,)) if quick else (20, 8, (100, 1000, 10000))


def prepare(quick, full=False):
    """The section's untimed work: the generated set (``generate_set``, its time per scan) and the
    distractors of the largest library (``_padding``; place k is the same whatever the size, so
    each size takes the first of them)."""
    n_rooms, n_empty, sizes = _sizes(quick)

    def generate():
        t0 = time.perf_counter()
        places, queries = generate_set(n_rooms, n_empty)
        return places, queries, time.perf_counter() - t0

    # kept between runs with the time it took (bench.cached: keyed by the renderer's code and
    # this module's, where the set is drawn)
    places, queries, gen_s = cached("locate_set", (n_rooms, n_empty, ROOM_SEED, EMPTY_SEED,
                                                   PLACES_PER_ROOM), generate, sources=(__file__,))
    n_pad = max(max(sizes) - len(places), 0)
    padding = cached("locate_padding", (n_rooms, n_empty, ROOM_SEED, EMPTY_SEED, PLACES_PER_ROOM,
                                        PAD_SEED, n_pad), lambda: _padding(places, 0, n_pad),
                     sources=(__file__,))
    return {"places": places, "queries": queries, "generation_s": gen_s, "padding": padding}


def run(quick, prepared=None):
    """The section's figures: ``prepared`` (else ``prepare`` here), then the locate times, the
    library's import times included (``import_s_per_place``: storing the padding places, not
    drawing them)."""
    import tempfile

    n_rooms, _n_empty, sizes = _sizes(quick)
    if prepared is None:
        prepared = prepare(quick)
    places, queries, padding = prepared["places"], prepared["queries"], prepared["padding"]
    report = {"rooms": n_rooms, "places": len(places), "generation_s_per_scan":
              round(prepared["generation_s"] / (len(places) + len(queries)), 4)}
    with tempfile.TemporaryDirectory(prefix="homing-bench-locate-") as tmp:
        with _library(os.path.join(tmp, "gen.sqlite"), places) as lib:
            report["accuracy"] = _accuracy(lib, queries, DEFAULT_TOP)
        # locate time against library size: the generated places padded with distractors, one
        # library grown from one size to the next
        near = [(s, e) for s, e in queries if e is not None][:10]
        by_size = {}
        with _library(os.path.join(tmp, "padded.sqlite"), places) as lib:
            have = len(places)
            for size in sizes:
                t1 = time.perf_counter()
                added = padding[have - len(places):max(size - len(places), 0)]
                lib.put_many([(name, scan_to_doc(scan), scan) for name, scan in added])
                build_s = time.perf_counter() - t1
                have += len(added)
                acc = _accuracy(lib, near, DEFAULT_TOP)
                by_size[str(size)] = {"locate_ms_median": acc["locate_ms_median"],
                                      "locate_cpu_ms_median": acc["locate_cpu_ms_median"],
                                      "near_correct": acc["near_correct"],
                                      "import_s_per_place": round(build_s / max(len(added), 1), 5)}
        report["by_library_size"] = by_size
    return report
