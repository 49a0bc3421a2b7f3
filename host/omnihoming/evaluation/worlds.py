"""Generated rooms for the evaluation: varied worlds and place pairs inside their free space.

Host-only (the board never generates a world), so it lives here rather than in the flashed tree. The
random numbers are the virtual board's own xorshift32 stream (``boards/virtual/sensors.Noise``), so a
seed gives the same room on every machine; ``World`` (the ray caster that scans them) is the board's.
"""

import math

from omnihoming.fw import Noise, World


def uniform(rng, lo, hi):
    """A float in [lo, hi) from the top 24 bits of the next draw."""
    return lo + (hi - lo) * ((rng.next() >> 8) / 16777216.0)


def randint(rng, lo, hi):
    """An integer in [lo, hi] (inclusive)."""
    return lo + (rng.next() >> 8) % (hi - lo + 1)


def panels(rng, length_mm):
    """[[length_mm, albedo], ...] covering ``length_mm`` with pieces of 250–1400 mm (the last one
    what is left) of albedo 0.12–0.92. A last piece under 0.05 mm (0 at the file's 0.1 mm) is
    left out: the segment's own albedo holds there; its albedo is drawn all the same, so the
    stream, and every other room, is as it was."""
    out = []
    left = length_mm
    while left > 0:
        piece = uniform(rng, 250.0, 1400.0)
        if piece > left:
            piece = left
        albedo = round(uniform(rng, 0.12, 0.92), 3)
        if round(piece, 1) > 0:
            out.append([round(piece, 1), albedo])
        left -= piece
    return out


def _room(rng, name, wall_albedo, n_boxes, box_albedo, textured):
    """A rectangular-ish room 3-8 m a side (corners jittered by up to 150 mm) with ``n_boxes``
    (lo, hi) boxes 0.3-1 m a side, drawn from ``rng``; walls and box faces with panels when
    ``textured``, plain (one albedo each) otherwise. The JSON-able world dict."""
    w = uniform(rng, 3000.0, 8000.0)
    d = uniform(rng, 3000.0, 8000.0)
    corners = []
    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        corners.append([round(sx * w / 2 + uniform(rng, -150.0, 150.0), 1),
                        round(sy * d / 2 + uniform(rng, -150.0, 150.0), 1)])
    walls = []
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        wall = {"from": a, "to": b, "albedo": round(uniform(rng, *wall_albedo), 3)}
        if textured:
            wall["panels"] = panels(rng, math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2))
        walls.append(wall)
    boxes = []
    want = randint(rng, *n_boxes)
    tries = 0
    while len(boxes) < want and tries < 200:
        tries += 1
        bw = uniform(rng, 300.0, 1000.0)
        bd = uniform(rng, 300.0, 1000.0)
        rad = 0.5 * math.sqrt(bw * bw + bd * bd)
        cx = uniform(rng, -w / 2 + rad + 250, w / 2 - rad - 250)
        cy = uniform(rng, -d / 2 + rad + 250, d / 2 - rad - 250)
        if w / 2 - rad - 250 <= -w / 2 + rad + 250 or d / 2 - rad - 250 <= -d / 2 + rad + 250:
            continue
        if any((cx - b["center"][0]) ** 2 + (cy - b["center"][1]) ** 2 < (rad + b["_r"] + 400) ** 2
               for b in boxes):
            continue
        faces = [panels(rng, bw), panels(rng, bd), panels(rng, bw), panels(rng, bd)] if textured else None
        box = {"center": [round(cx, 1), round(cy, 1)], "size": [round(bw, 1), round(bd, 1)],
               "angle_deg": round(uniform(rng, 0.0, 90.0), 2),
               "albedo": round(uniform(rng, *box_albedo), 3)}
        if faces is not None:
            box["faces"] = faces
        box["_r"] = rad
        boxes.append(box)
    for b in boxes:
        del b["_r"]
    return {"format": "omniworld/1", "name": name, "walls": walls, "boxes": boxes, "places": {}}


def random_world_dict(seed):
    """A deterministic varied room from ``seed``: a rectangular-ish room 3-8 m a side (corners
    jittered by up to 150 mm), textured wall panels, 3-7 textured boxes. Returns the JSON-able dict."""
    return _room(Noise(seed), "random-%d" % seed, (0.3, 0.8), (3, 7), (0.2, 0.9), True)


def sparse_world_dict(seed):
    """A deterministic sparse room from ``seed``: a rectangular-ish room 3-8 m a side (corners
    jittered by up to 150 mm), plain walls (one albedo each, no panels), 2-4 plain boxes (one albedo,
    no panels): few features, the evaluation's hard kind of room. Returns the JSON-able dict."""
    return _room(Noise(seed ^ 0x3C3C3C3C), "sparse-%d" % seed, (0.35, 0.75), (2, 4), (0.1, 0.9), False)


#: The generated kinds of room: the evaluation's (textured walls, 3-7 textured boxes) and sparse.
ROOM_MAKERS = {"evaluation": random_world_dict, "sparse": sparse_world_dict}


def inside(polygon, x, y):
    """Even-odd point-in-polygon test ((x, y) vertices in order)."""
    hit = False
    n = len(polygon)
    for k in range(n):
        (x1, y1), (x2, y2) = polygon[k], polygon[(k + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            hit = not hit
    return hit


def random_scene(seed, n_pairs=4, min_baseline_mm=300.0, max_baseline_mm=1500.0, clearance_mm=350.0,
                 rooms="evaluation"):
    """A generated world and ``n_pairs`` (target, current) place pairs inside its free space.

    ``rooms``: the kind of room (``ROOM_MAKERS``: ``evaluation`` by default, or ``sparse``).

    Returns ``(world_dict, pairs)`` with pairs ``[((xt, yt), (xc, yc)), ...]`` in mm; baselines are
    uniform in [min_baseline_mm, max_baseline_mm], both places inside the room's walls and at least
    ``clearance_mm`` from every wall and box. Deterministic in ``seed`` (CPython and MicroPython
    draw the same numbers; MicroPython's ``round`` may differ in the last digit of a coordinate).
    """
    d = ROOM_MAKERS[rooms](seed)
    world = World.from_dict(d)
    rng = Noise(seed ^ 0x5A5A5A5A)
    polygon = [tuple(wall["from"]) for wall in d["walls"]]
    xs = [c[0] for c in polygon]
    ys = [c[1] for c in polygon]
    pairs = []
    tries = 0
    while len(pairs) < n_pairs and tries < 2000:
        tries += 1
        xt = uniform(rng, min(xs), max(xs))
        yt = uniform(rng, min(ys), max(ys))
        if not inside(polygon, xt, yt) or world.clearance_mm(xt, yt) < clearance_mm:
            continue
        b = uniform(rng, min_baseline_mm, max_baseline_mm)
        a = uniform(rng, 0.0, 2.0 * math.pi)
        xc = xt + b * math.cos(a)
        yc = yt + b * math.sin(a)
        if not inside(polygon, xc, yc) or world.clearance_mm(xc, yc) < clearance_mm:
            continue
        pairs.append(((round(xt, 1), round(yt, 1)), (round(xc, 1), round(yc, 1))))
    if pairs:
        d["places"] = {"target": list(pairs[0][0]), "current": list(pairs[0][1])}
    return d, pairs
