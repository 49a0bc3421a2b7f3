"""Generated scene pairs with known truth, from the virtual board's own world and edge code.

Each scene is a random room from ``boards/virtual/world.random_scene`` (3–8 m rooms, textured walls,
3–7 textured boxes) with place pairs 0.3–1.5 m apart. Every place is scanned with the virtual board's
sensor physics (``boards/virtual/sensors``: blur, illumination drift, ADC noise, wide-beam
nearest-echo sonar with dropouts and range noise) and its features are extracted by the firmware's
``edges`` module, exactly what the board would send. Nothing is cached; everything is deterministic
in the seed. Truth (the places' positions) is in each scan's ``meta.pose``.

``python -m omnihoming.scenes --calibrate`` reruns the calibration of docs/CALIBRATION.md.
"""

import math
from dataclasses import dataclass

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


def _fw():
    from omnihoming import fw  # noqa: F401  (registers omnihoming_fw)
    from omnihoming_fw.boards.virtual import sensors, world
    import omnihoming_fw.edges as edges

    return world, sensors, edges


def scan_at(world_obj, pose_mm, noise_seed, name=""):
    """One simulated 360° scan at ``pose_mm``: raw profiles and the firmware's features."""
    from omnihoming.scanfile import Feature, Scan

    _world, sensors, edges = _fw()
    rig = sensors.Rig(world_obj, pose_mm, seed=noise_seed)
    intensity, ranges = sensors.simulate_scan(rig)
    records = edges.extract(intensity, ranges)
    return Scan(intensity=list(intensity), intensity_step_deg=0.1, ranges_mm=list(ranges),
                range_step_deg=360.0 / len(ranges), max_mm=_world.SONAR_MAX_MM,
                features=[Feature.from_record(r) for r in records],
                meta={"board": "virtual", "scene": name, "noise_seed": noise_seed,
                      "pose": {"x_mm": pose_mm[0], "y_mm": pose_mm[1]}})


def _inside(polygon, x, y):
    """Even-odd point-in-polygon test ((x, y) vertices in order)."""
    inside = False
    n = len(polygon)
    for k in range(n):
        (x1, y1), (x2, y2) = polygon[k], polygon[(k + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def room_places(world_mod, room_seed, n_pairs):
    """(world dict, place pairs) of a generated room, both places of every pair inside the room.

    ``world.random_scene`` checks clearance from every segment but not that a place is inside the
    walls (a place beyond a wall sees the room's outside: no echoes, few edges); such pairs are
    dropped here and more are drawn.
    """
    d, places = world_mod.random_scene(room_seed, n_pairs=4 * n_pairs)
    polygon = [tuple(w["from"]) for w in d["walls"]]
    good = [(t, c) for t, c in places if _inside(polygon, *t) and _inside(polygon, *c)]
    return d, good[:n_pairs]


def generate_pairs(n, seed, keep_world=False):
    """``n`` ScenePairs from rooms ``seed``, ``seed + 1``, … (PAIRS_PER_ROOM place pairs each)."""
    world_mod, _sensors, _edges = _fw()
    out = []
    room = seed
    while len(out) < n:
        d, places = room_places(world_mod, room, PAIRS_PER_ROOM)
        w = world_mod.World.from_dict(d)
        for k, (t, c) in enumerate(places):
            if len(out) >= n:
                break
            name = "room %d pair %d" % (room, k)
            # Distinct noise streams per scan (a real sensor draws fresh noise every scan).
            ts = scan_at(w, t, noise_seed=(room * 64 + 2 * k + 1) & 0x7FFFFFFF, name=name)
            cs = scan_at(w, c, noise_seed=(room * 64 + 2 * k + 2) & 0x7FFFFFFF, name=name)
            dx, dy = c[0] - t[0], c[1] - t[1]
            out.append(ScenePair(ts, cs, math.hypot(dx, dy), math.degrees(math.atan2(dy, dx)) % 360.0,
                                 room, w if keep_world else None))
        room += 1
    return out


def default_world_pair(noise_seed=1):
    """The default world's target and current scans (the paper-like experiment, l = 67 cm, α = 244°)."""
    from omnihoming.fw import FIRMWARE_DIR

    world_mod, _s, _e = _fw()
    w = world_mod.World.load(str(FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json"))
    t, c = w.places["target"], w.places["current"]
    ts = scan_at(w, t, 2 * noise_seed + 1, "default")
    cs = scan_at(w, c, 2 * noise_seed + 2, "default")
    dx, dy = c[0] - t[0], c[1] - t[1]
    return ScenePair(ts, cs, math.hypot(dx, dy), math.degrees(math.atan2(dy, dx)) % 360.0, -1, w)


def true_range_mm(world_obj, pose_mm, theta_deg):
    """The true distance from ``pose_mm`` to the first surface along ``theta_deg`` (ray cast)."""
    hit = world_obj.cast(float(pose_mm[0]), float(pose_mm[1]), math.radians(theta_deg))
    return None if hit is None else hit[0]
