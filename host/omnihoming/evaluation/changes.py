"""A world changed between two scans: people, moved furniture, other light (a changed copy of a world).

``changed_world(world_dict, kind, seed, keep_clear)`` returns a copy of an ``omniworld/1`` world
(``boards/virtual/world.py``) with the changes of ``kind`` made, drawn from ``seed``, and the list
of what changed (the truth of the change):

* ``people``: 1–3 people (``people`` entries: body-sized cylinders of radius 170–260 mm, their own
  albedo 0.08–0.9 and sonar echo angle 15–45°) standing 0.6–2.5 m from the last place of
  ``keep_clear`` (the robot's), a third of them walking 0.4–1.5 m during the scan;
* ``furniture``: one or two of: a box moved 0.3–0.8 m, a box turned by 15–90°, a box added
  (0.3–0.8 m a side, textured like the room's), a box taken away (never the last one);
* ``light``: one of: one side of the room 15–35 % brighter or dimmer (a ramp 1–3 m wide across the
  room's middle), the whole room 15–30 % brighter or dimmer, a lamp switched on (gain 0.3–0.8 at its
  place, reach 0.8–2 m) near a wall;
* ``all``: people, furniture and light at once.

Nothing that changes covers or touches a place of ``keep_clear`` (the robot fits there with
``CLEAR_MM`` to spare) and nothing leaves the room, so the places' truth holds in the changed world
and the robot can still reach them. Deterministic in the seed (the board's xorshift32 stream, as
``worlds``). ``write_changed_world`` writes a changed copy of a world file, for
``homing board --world FILE``.
"""

import copy
import os
import json
import math

from omnihoming.errors import BadInput
from omnihoming.evaluation.worlds import inside, panels, randint, uniform
from omnihoming.fw import ROBOT_RADIUS_MM, Noise, World, WorldError

#: The kinds of change, in the order the evaluation reports them.
KINDS = ("people", "furniture", "light", "all")
#: Room a change leaves around each kept place, beyond the robot's own radius (mm).
CLEAR_MM = 250.0
#: Tries before a change that does not fit is given up (the change list then says so).
TRIES = 200


def _polygon(d):
    return [tuple(w["from"]) for w in d.get("walls", [])]


def _room_box(d):
    xs = [p[0] for p in _polygon(d)] or [0.0]
    ys = [p[1] for p in _polygon(d)] or [0.0]
    return min(xs), max(xs), min(ys), max(ys)


def _corners(box):
    cx, cy = box["center"]
    hw, hd = box["size"][0] / 2.0, box["size"][1] / 2.0
    t = math.radians(box.get("angle_deg", 0.0))
    c, s = math.cos(t), math.sin(t)
    return [(cx + c * dx - s * dy, cy + s * dx + c * dy)
            for dx, dy in ((-hw, -hd), (hw, -hd), (hw, hd), (-hw, hd))]


def _box_distance(box, x, y):
    """Distance from (x, y) to the (rotated) box, 0 inside."""
    cx, cy = box["center"]
    t = math.radians(box.get("angle_deg", 0.0))
    c, s = math.cos(t), math.sin(t)
    lx = c * (x - cx) + s * (y - cy)
    ly = -s * (x - cx) + c * (y - cy)
    dx = max(abs(lx) - box["size"][0] / 2.0, 0.0)
    dy = max(abs(ly) - box["size"][1] / 2.0, 0.0)
    return math.hypot(dx, dy)


def _segment_distance(ax, ay, bx, by, x, y):
    ex, ey = bx - ax, by - ay
    l2 = ex * ex + ey * ey
    t = 0.0 if l2 <= 0 else max(0.0, min(1.0, ((x - ax) * ex + (y - ay) * ey) / l2))
    return math.hypot(ax + t * ex - x, ay + t * ey - y)


def _box_fits(d, box, others, keep_clear):
    """A box fits when its corners lie inside the room 150 mm clear of the walls, it keeps 300 mm
    from every other box and from every person, and no kept place comes within the robot's
    radius + CLEAR_MM of it."""
    poly = _polygon(d)
    corners = _corners(box)
    if poly and not all(inside(poly, x, y) for x, y in corners):
        return False
    walls = World.from_dict({"walls": d["walls"]}) if d.get("walls") else None
    if walls is not None and any(walls.clearance_mm(x, y) < 150.0 for x, y in corners):
        return False
    # the box's own circumscribed circle against the other boxes' (cheap and conservative)
    r = 0.5 * math.hypot(*box["size"])
    for o in others:
        ro = 0.5 * math.hypot(*o["size"])
        if math.dist(box["center"], o["center"]) < r + ro + 300.0:
            return False
    for p in d.get("people", []):
        if _box_distance(box, *p["at"]) < p["radius"] + 300.0:
            return False
    return all(_box_distance(box, x, y) >= ROBOT_RADIUS_MM + CLEAR_MM for x, y in keep_clear)


def _add_people(d, rng, keep_clear, changes):
    anchor = keep_clear[-1] if keep_clear else (0.5 * sum(_room_box(d)[:2]), 0.5 * sum(_room_box(d)[2:]))
    poly = _polygon(d)
    want = randint(rng, 1, 3)
    people = d.setdefault("people", [])
    for _ in range(want):
        for _try in range(TRIES):
            radius = round(uniform(rng, 170.0, 260.0), 1)
            dist = uniform(rng, 600.0, 2500.0)
            bearing = uniform(rng, 0.0, 2.0 * math.pi)
            at = (round(anchor[0] + dist * math.cos(bearing), 1), round(anchor[1] + dist * math.sin(bearing), 1))
            walk = None
            if randint(rng, 0, 2) == 0:
                w_len = uniform(rng, 400.0, 1500.0)
                w_dir = uniform(rng, 0.0, 2.0 * math.pi)
                walk = (round(at[0] + w_len * math.cos(w_dir), 1), round(at[1] + w_len * math.sin(w_dir), 1))
            end = walk or at
            room = World.from_dict(d)
            ok = (not poly or (inside(poly, *at) and inside(poly, *end)))
            # the body clear of walls, boxes and the other people along its whole path (5 probes)
            ok = ok and all(room.clearance_mm(at[0] + f * (end[0] - at[0]), at[1] + f * (end[1] - at[1]))
                            >= radius + 50.0 for f in (0.0, 0.25, 0.5, 0.75, 1.0))
            ok = ok and all(_segment_distance(at[0], at[1], end[0], end[1], x, y)
                            >= radius + ROBOT_RADIUS_MM + CLEAR_MM for x, y in keep_clear)
            if not ok:
                continue
            person = {"at": list(at), "radius": radius, "albedo": round(uniform(rng, 0.08, 0.9), 3),
                      "echo_deg": round(uniform(rng, 15.0, 45.0), 1)}
            if walk:
                person["walk_to"] = list(walk)
            people.append(person)
            changes.append(dict(person, change="walking person" if walk else "person"))
            break
        else:
            changes.append({"change": "person", "skipped": "no free place for a person"})


def _new_box(d, rng):
    x0, x1, y0, y1 = _room_box(d)
    bw, bd = uniform(rng, 300.0, 800.0), uniform(rng, 300.0, 800.0)
    return {"center": [round(uniform(rng, x0, x1), 1), round(uniform(rng, y0, y1), 1)],
            "size": [round(bw, 1), round(bd, 1)], "angle_deg": round(uniform(rng, 0.0, 90.0), 2),
            "albedo": round(uniform(rng, 0.2, 0.9), 3),
            "faces": [panels(rng, bw), panels(rng, bd), panels(rng, bw), panels(rng, bd)]}


def _change_furniture(d, rng, keep_clear, changes):
    boxes = d.setdefault("boxes", [])
    for _ in range(randint(rng, 1, 2)):
        op = ("move", "turn", "add", "remove")[randint(rng, 0, 3)]
        if op == "remove" and len(boxes) < 2:
            op = "add"
        if op in ("move", "turn") and not boxes:
            op = "add"
        if op == "remove":
            k = randint(rng, 0, len(boxes) - 1)
            gone = boxes.pop(k)
            changes.append({"change": "box removed", "box": k, "center": gone["center"]})
            continue
        for _try in range(TRIES):
            if op == "add":
                box, k, others = _new_box(d, rng), len(boxes), boxes
            else:
                k = randint(rng, 0, len(boxes) - 1)
                box = dict(boxes[k])
                others = boxes[:k] + boxes[k + 1:]
                if op == "move":
                    by = uniform(rng, 300.0, 800.0)
                    a = uniform(rng, 0.0, 2.0 * math.pi)
                    box["center"] = [round(box["center"][0] + by * math.cos(a), 1),
                                     round(box["center"][1] + by * math.sin(a), 1)]
                else:
                    turn = uniform(rng, 15.0, 90.0) * (1 if randint(rng, 0, 1) else -1)
                    box["angle_deg"] = round(box.get("angle_deg", 0.0) + turn, 2)
            if not _box_fits(d, box, others, keep_clear):
                continue
            if op == "add":
                boxes.append(box)
                changes.append({"change": "box added", "box": k, "center": box["center"],
                                "size": box["size"]})
            else:
                old = boxes[k]
                boxes[k] = box
                changes.append({"change": "box moved" if op == "move" else "box turned", "box": k,
                                "moved_mm": round(math.dist(old["center"], box["center"]), 1),
                                "turned_deg": round(box.get("angle_deg", 0.0) - old.get("angle_deg", 0.0), 2)})
            break
        else:
            changes.append({"change": "box " + op, "skipped": "no place it fits"})


def _change_light(d, rng, changes):
    x0, x1, y0, y1 = _room_box(d)
    light = d.setdefault("light", {})
    which = randint(rng, 0, 2)
    sign = 1.0 if randint(rng, 0, 1) else -1.0
    if which == 0:
        gain = round(1.0 + sign * uniform(rng, 0.15, 0.35), 3)
        side = {"through": [round(0.5 * (x0 + x1), 1), round(0.5 * (y0 + y1), 1)],
                "toward_deg": round(uniform(rng, 0.0, 360.0), 1), "gain": gain,
                "soft_mm": round(uniform(rng, 1000.0, 3000.0), 1)}
        light.setdefault("sides", []).append(side)
        changes.append(dict(side, change="light on one side"))
    elif which == 1:
        gain = round(light.get("gain", 1.0) * (1.0 + sign * uniform(rng, 0.15, 0.3)), 3)
        light["gain"] = gain
        changes.append({"change": "light in the whole room", "gain": gain})
    else:
        # a lamp near a wall: a point 300 mm inside the room from a random point of a random wall
        walls = d.get("walls") or []
        if walls:
            w = walls[randint(rng, 0, len(walls) - 1)]
            f = uniform(rng, 0.1, 0.9)
            ax, ay = w["from"]
            bx, by = w["to"]
            px, py = ax + f * (bx - ax), ay + f * (by - ay)
            cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            n = math.hypot(cx - px, cy - py) or 1.0
            at = [round(px + 300.0 * (cx - px) / n, 1), round(py + 300.0 * (cy - py) / n, 1)]
        else:
            at = [round(uniform(rng, x0, x1), 1), round(uniform(rng, y0, y1), 1)]
        lamp = {"at": at, "gain": round(uniform(rng, 0.3, 0.8), 3),
                "reach_mm": round(uniform(rng, 800.0, 2000.0), 1)}
        light.setdefault("lamps", []).append(lamp)
        changes.append(dict(lamp, change="lamp switched on"))


def changed_world(world_dict, kind, seed, keep_clear=()):
    """A changed copy of ``world_dict`` and the list of its changes (dicts with a ``change`` name).

    ``kind``: one of KINDS; ``keep_clear``: places ((x, y) mm) the change leaves free (the robot's
    places, the current one last: people stand around it). The input is not modified."""
    if kind not in KINDS:
        raise BadInput("unknown kind of change %r (choose from %s)" % (kind, ", ".join(KINDS)))
    d = copy.deepcopy(world_dict)
    rng = Noise(seed)
    keep = [tuple(map(float, p)) for p in keep_clear]
    changes = []
    if kind in ("furniture", "all"):
        _change_furniture(d, rng, keep, changes)
    if kind in ("people", "all"):
        _add_people(d, rng, keep, changes)
    if kind in ("light", "all"):
        _change_light(d, rng, changes)
    if not d.get("people"):
        d.pop("people", None)
    d["name"] = "%s, changed (%s, seed %d)" % (d.get("name", "world"), kind, seed)
    return d, changes


def write_changed_world(src, dst, kind, seed, keep=("target", "current")):
    """Read the world file ``src``, write a changed copy of it to ``dst`` (JSON); → the changes.

    ``keep``: names of the world's places the change leaves free (those it has; default its target
    and current place). The copy records its ``changes`` and its source beside the world."""
    try:
        with open(src) as f:
            d = json.load(f)
    except OSError as exc:
        raise BadInput("%s: cannot read the world file (%s)" % (src, exc.strerror or exc)) from None
    except ValueError as exc:
        raise BadInput("%s: not valid JSON (%s)" % (src, exc)) from None
    try:
        w = World.from_dict(d)
    except WorldError as exc:
        raise BadInput("%s: %s" % (src, exc)) from None
    places = [w.places[name] for name in keep if name in w.places]
    out, changes = changed_world(d, kind, seed, places)
    out["changes"] = changes
    out["changed_from"] = os.path.basename(str(src))
    World.from_dict(out)  # the copy is a world the board can load
    try:
        with open(dst, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
    except OSError as exc:
        raise BadInput("%s: cannot write the world file (%s)" % (dst, exc.strerror or exc)) from None
    return changes
