"""Bench section ``locate``: which place am I near, over a generated multi-room library.

The set (``generate_set``): rooms from ``boards/virtual/world.random_scene`` (seeds of their own,
never calibration's or the core bench's); in each recorded room ``PLACES_PER_ROOM`` places are
recorded, each at a random heading, and for each place one query is scanned 0.1–0.8 m from it at
another random heading; queries are also scanned in rooms where no place is recorded. The answer
expected for a query in a recorded room is its nearest recorded place; in an unrecorded room,
``near: null``.
"""

import math
import time

import numpy as np

from omnihoming import fw  # noqa: F401  (registers omnihoming_fw)
from omnihoming.evaluation.scenes import scan_at
from omnihoming_fw.boards.virtual import world as world_mod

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
        d, pairs = world_mod.random_scene(room, n_pairs=places_per_room, min_baseline_mm=100.0,
                                          max_baseline_mm=800.0)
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
        d, pairs = world_mod.random_scene(room, n_pairs=1)
        w = world_mod.World.from_dict(d)
        if pairs:
            scan = scan_at(w, pairs[0][1], noise_seed=(room * 64 + 7) & 0x7FFFFFFF,
                           name="query empty r%d" % room, heading_deg=float(rng.uniform(0.0, 360.0)))
            queries.append((scan, None))
    return places, queries
