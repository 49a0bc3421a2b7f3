"""The host's numpy scan of a virtual world (``evaluation/render.py``) against the board's own code
(``boards/virtual/world.py``'s ``World.render`` and ``sensors.simulate_scan`` of a ``Rig``, run
here under CPython): the same bytes, on every kind of world the evaluation renders."""

from array import array

import pytest

from omnihoming.evaluation import render, scenes
from omnihoming.evaluation.changes import KINDS, changed_world
from omnihoming.evaluation.worlds import random_scene
from omnihoming.fw import FIRMWARE_DIR, sensors, world


def _board_profiles(w, x, y, heading_rad):
    line = array("H", bytes(2 * 3600))
    sonar = array("H", bytes(2 * 720))
    w.render(x, y, line, sonar, heading_rad)
    return line, sonar


def _worlds():
    """(name, World, places): generated rooms of both kinds, each kind of change made to them,
    and the shipped world files (people standing and walking, side lights, lamps)."""
    out = []
    for room, rooms in ((20260, "evaluation"), (20263, "evaluation"), (64000, "sparse")):
        d, places = random_scene(room, n_pairs=2, rooms=rooms)
        pts = [p for pair in places for p in pair]
        out.append(("%s %d" % (rooms, room), world.World.from_dict(d), pts))
        for i, kind in enumerate(KINDS):
            dc, _ = changed_world(d, kind, room * 8 + i, keep_clear=places[0])
            out.append(("%s %d %s" % (rooms, room, kind), world.World.from_dict(dc), pts[:2]))
    for path in sorted((FIRMWARE_DIR / "boards" / "virtual" / "worlds").glob("*.json")):
        w = world.World.load(str(path))
        out.append((path.stem, w, list(w.places.values())))
    # lamps (no shipped or generated world has one), a dimmed room, a side light, a walker, panels
    lamps = {"walls": [{"from": [-2500, -2500], "to": [1500, -2500], "albedo": 0.5,
                        "panels": [[700, 0.9], [300, 0.1], [1000, 0.7]]},
                       {"from": [1500, -2500], "to": [1500, 2500], "albedo": 0.3},
                       {"from": [1500, 2500], "to": [-2500, 2500], "albedo": 0.8},
                       {"from": [-2500, 2500], "to": [-2500, -2500], "albedo": 0.5}],
             "boxes": [{"center": [800, 900], "size": [400, 300], "angle_deg": 30, "albedo": 0.6,
                        "faces": [[[100, 0.2]], [], [[50, 0.9], [50, 0.1]], []]}],
             "people": [{"at": [-1000, 0], "walk_to": [-1000, 1800]}, {"at": [600, -1500]}],
             "light": {"gain": 0.9, "sides": [{"through": [0, 0], "toward_deg": 40, "gain": 1.3}],
                       "lamps": [{"at": [-2000, 2000], "gain": 0.8, "reach_mm": 1200},
                                 {"at": [1000, -2000], "gain": 0.4}]}}
    out.append(("lamps", world.World.from_dict(lamps), [(0.0, 0.0), (-300.5, 1200.25)]))
    return out


WORLDS = _worlds()


def test_the_worlds_cover_people_walking_and_every_light():
    # (else the equality below would not have checked those branches)
    assert any(len(w.p_x) and any(w.p_dx) for _n, w, _p in WORLDS)
    assert any(len(w.s_gain) for _n, w, _p in WORLDS) and any(len(w.m_gain) for _n, w, _p in WORLDS)
    assert any(w.light_gain != 1.0 for _n, w, _p in WORLDS)
    assert any(len(w.pan_end) for _n, w, _p in WORLDS)


@pytest.mark.parametrize("name,w,places", WORLDS, ids=[n for n, _w, _p in WORLDS])
def test_the_profiles_are_the_boards_byte_for_byte(name, w, places):
    # headings: 0, a generic one, just under a full turn, and two the render folds into [0, 2π)
    for k, (x, y) in enumerate(places[:2]):
        for h in ((0.0, 6.283185307179586 - 1e-12, 7.5) if k else (1.2345, -0.75)):
            want = _board_profiles(w, float(x), float(y), h)
            got = render.profiles(w, float(x), float(y), 3600, 720, h)
            assert got == want, (name, x, y, h)


@pytest.mark.parametrize("name,w,places", WORLDS[:6] + WORLDS[-2:],
                         ids=[n for n, _w, _p in WORLDS[:6] + WORLDS[-2:]])
def test_a_scan_is_the_boards_byte_for_byte(name, w, places):
    # the sensors' noise, drift, E11 codes and sonar noise on one stream, as simulate_scan reads
    for k, pose in enumerate(places[:2]):
        seed, heading_cdeg = 17 + 64 * k, (4321 * (k + 1)) % 36000
        rig = sensors.Rig(w, pose, seed=seed, heading_cdeg=heading_cdeg)
        assert render.scan(w, pose, seed=seed, heading_cdeg=heading_cdeg) == \
            sensors.simulate_scan(rig), (name, pose)


def test_rays_in_blocks_give_the_same_profiles(monkeypatch):
    # a world with many segments is cast in blocks of rays; force small blocks here
    name, w, places = WORLDS[0]
    x, y = places[0]
    want = render.profiles(w, float(x), float(y), 3600, 720, 0.4)
    monkeypatch.setattr(render, "_RAYS_PER_BLOCK_ELEMS", 1000)
    assert render.profiles(w, float(x), float(y), 3600, 720, 0.4) == want


def test_the_noise_stream_is_the_boards():
    for seed in (1, 2, 977, 0x7FFFFFFF):
        noise = sensors.Noise(seed)
        state = noise.state
        want = [noise.next() for _ in range(3 * render._LANE + 5)]
        for n in (1, render._LANE, len(want)):
            assert render.stream(state, n).tolist() == want[:n]


def test_scan_at_renders_what_the_rig_scans():
    # the scenes every evaluation and the bench use come from here
    name, w, places = WORLDS[1]
    scan = scenes.scan_at(w, places[0], noise_seed=5, name=name, heading_deg=123.45)
    inten, ranges = sensors.simulate_scan(sensors.Rig(w, places[0], seed=5, heading_cdeg=12345))
    assert scan.intensity == list(inten) and scan.ranges_mm == list(ranges)
    assert scan.meta["pose"]["heading_deg"] == 123.45
