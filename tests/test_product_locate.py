"""Locating: the bag-of-edges first stage, the rotation vote, and `homing locate` on generated rooms."""

import json
import math

import numpy as np
import pytest

from omnihoming import locate as L
from omnihoming.method import signature as sg
from omnihoming.cli import main
from omnihoming.method.match import FIELDS
from omnihoming.places import PlaceLibrary
from omnihoming.scanfile import save_scan


def _brute_bag(q_codes, lib_codes):
    """The bag score by its definition: for each place, the query features with a place feature
    in a neighbouring cell (per coordinate ±1 cell, same sign, echo present), each weighted by
    idf = log(1 + N / places it finds), over n_query; the place's features found, each weighted
    by the largest idf of the query features finding it, over n_place; the smaller of the two."""
    def cell3(c):
        return ((c[1] + 128) // sg.CELL_I, (c[2] + 128) // sg.CELL_I, (c[3] + 128) // sg.CELL_R)

    def finds(a, b):
        if a[0] == 0 or b[0] == 0 or a[3] == -128 or b[3] == -128 or (a[0] > 0) != (b[0] > 0):
            return False
        return all(abs(x - y) <= 1 for x, y in zip(cell3(a), cell3(b)))

    n = len(lib_codes)
    hit = np.array([[any(finds(qf, pf) for pf in place) for place in lib_codes] for qf in q_codes])
    idf = np.log(1.0 + n / np.maximum(hit.sum(axis=1), 1))
    sizes = np.array([max(len(p), 1) for p in lib_codes], float)
    query_side = (hit * idf[:, None]).sum(axis=0) / len(q_codes)
    place_side = np.array([sum(max([w for qf, w in zip(q_codes, idf) if finds(qf, pf)], default=0.0)
                               for pf in place) for place in lib_codes]) / sizes
    return np.minimum(query_side, place_side)


def _random_codes(rng, n):
    c = np.empty((n, 4), np.int16)
    c[:, 0] = rng.choice([-1, 1, 0], n, p=[0.48, 0.48, 0.04])
    c[:, 1:3] = rng.integers(-40, 40, (n, 2))
    c[:, 3] = rng.integers(-128, 60, n)
    return c


def test_bag_scores_equal_their_definition_with_many_query_features_and_empty_places():
    rng = np.random.default_rng(3)
    lib = [_random_codes(rng, int(k)) for k in rng.integers(0, 12, 40)]
    lib[5] = lib[5][:0]  # an empty place in the middle ...
    lib[-1] = lib[-1][:0]  # ... and at the end
    q = _random_codes(rng, 70)  # more than one 64-bit word of query features
    cells, starts, ends = sg.cells_concat([sg.cells(c).astype("<i4").tobytes() for c in lib])
    got = L.bag_scores(q, cells, starts, ends)
    want = _brute_bag(q, lib)
    assert want.max() > 0  # the draw has hits, so the comparison means something
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def _table(points_xy, origin, heading_deg, rng):
    """Feature table of landmarks seen from ``origin`` at ``heading_deg`` (θ = world bearing − h)."""
    d = points_xy - np.asarray(origin)
    t = np.zeros((len(points_xy), len(FIELDS)))
    t[:, FIELDS.index("theta_deg")] = (np.degrees(np.arctan2(d[:, 1], d[:, 0])) - heading_deg) % 360
    t[:, FIELDS.index("r_mm")] = np.hypot(d[:, 0], d[:, 1])
    t[:, FIELDS.index("g")] = np.where(np.arange(len(points_xy)) % 2, 2.0, -2.0)
    return t


def test_rotation_vote_recovers_the_rotation_and_counts_the_pairs():
    rng = np.random.default_rng(11)
    pts = rng.uniform(-3000, 3000, (16, 2))
    appearance = rng.uniform(-1.5, 1.5, (16, 2))
    place = _table(pts, (0.0, 0.0), 30.0, rng)
    here = _table(pts, (400.0, -250.0), 137.0, rng)
    for t in (place, here):
        t[:, FIELDS.index("i_l")], t[:, FIELDS.index("i_r")] = appearance.T
    cur, tgt = sg.arrays_from_table(here), sg.arrays_from_table(place)
    (count, centres, pairs), = L.rotation_histograms(cur, [tgt])
    np.testing.assert_array_equal(np.stack(pairs), np.stack(L.appearance_pairs(cur, tgt)))
    # parallax of 470 mm turns the nearest landmarks' differences beyond the window: most stay in it
    assert count >= 12 and abs(centres[0] - 107.0) <= L.TURN_WINDOW_DEG + 1
    votes, phi = L.rotation_vote(cur, tgt, pairs, centres)
    # φ = h_here − h_place = 107°, exactly, as every pair is exact (the fit refines the 2° grid)
    assert abs((phi - 107.0 + 180.0) % 360.0 - 180.0) < 0.01
    assert votes == 16
    # three copies of a place feature make more pairs in the window; the count is of features
    # joined, each once: the fewer of the query's and the place's among the window's pairs
    copies = sg.arrays_from_table(np.vstack([place, np.repeat(place[:1], 3, axis=0)]))
    (count_c, centres_c, (ci, fj)), = L.rotation_histograms(cur, [copies])
    d = np.floor((copies["theta_deg"][fj] - cur["theta_deg"][ci]) % 360.0)
    inside = np.abs((d + 0.5 - centres_c[0] + 180.0) % 360.0 - 180.0) <= L.TURN_WINDOW_DEG
    assert count_c == min(len(set(ci[inside])), len(set(fj[inside]))) < inside.sum()


@pytest.fixture(scope="module")
def rooms(tmp_path_factory):
    """Two recorded rooms (2 places each), a query near one place, one in an unrecorded room."""
    from omnihoming.bench.locate import generate_set

    places, queries = generate_set(2, 1, seed=70260, empty_seed=70960)
    d = tmp_path_factory.mktemp("rooms")
    for name, scan in places:
        save_scan(d / ("%s.json" % name), scan)
    near_q = next((s, exp) for s, exp in queries if exp is not None)
    empty_q = next(s for s, exp in queries if exp is None)
    save_scan(d / "here.json", near_q[0])
    save_scan(d / "elsewhere.json", empty_q)
    db = d / "places.sqlite"
    assert main(["record", "--scan"] + [str(d / ("%s.json" % n)) for n, _ in places]
                + ["--db", str(db)]) == 0
    return d, db, dict(places), near_q


@pytest.mark.slow
def test_locate_names_the_place_near_and_says_how_to_turn(rooms, capsys):
    d, db, places, (scan, expected) = rooms
    capsys.readouterr()
    assert main(["locate", "--scan", str(d / "here.json"), "--db", str(db), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["near"] == expected and out["searched"] == 4
    best = next(c for c in out["candidates"] if c["name"] == expected)
    place = places[expected]
    # truth from the simulator's poses: φ = h_here − h_place; home = bearing to the place − h_here
    pt, pc = place.meta["pose"], scan.meta["pose"]
    phi = (pc["heading_deg"] - pt["heading_deg"]) % 360.0
    home = (math.degrees(math.atan2(pt["y_mm"] - pc["y_mm"], pt["x_mm"] - pc["x_mm"]))
            - pc["heading_deg"]) % 360.0
    dist = math.hypot(pt["x_mm"] - pc["x_mm"], pt["y_mm"] - pc["y_mm"])
    assert abs((best["rotation_deg"] - phi + 180.0) % 360.0 - 180.0) < 2.0
    assert abs((best["home_heading_deg"] - home + 180.0) % 360.0 - 180.0) < 5.0
    assert abs(best["l_mm"] - dist) < 100.0
    assert main(["locate", "--scan", str(d / "here.json"), "--db", str(db)]) == 0
    text = capsys.readouterr().out
    assert ("near %r: %.2f m" % (expected, best["l_mm"] / 1000.0)) in text


@pytest.mark.slow
def test_locate_in_a_room_with_no_place_says_none_is_near(rooms, capsys):
    d, db, _places, _q = rooms
    capsys.readouterr()
    assert main(["locate", "--scan", str(d / "elsewhere.json"), "--db", str(db), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["near"] is None and "consistent pairs (%d needed)" % L.NEAR_MIN_PAIRS in out["reason"]
    assert main(["locate", "--scan", str(d / "elsewhere.json"), "--db", str(db)]) == 0
    assert "no place near: the best candidate" in capsys.readouterr().out


@pytest.mark.slow
def test_a_query_that_holds_nothing_looks_again_at_the_rest_with_a_higher_bar(rooms, monkeypatch):
    from omnihoming.scanfile import load_scan

    d, db, places, _q = rooms
    # a pool and a shortlist of one place: the first look verifies the bag's best only; in a room
    # with no place nothing is held, so the second look takes the other three, less the one voted
    monkeypatch.setattr(L, "POOL", 1)
    monkeypatch.setattr(L, "SHORTLIST", 1)
    with PlaceLibrary(db, create=False) as lib:
        out = L.locate(lib, load_scan(d / "elsewhere.json"), top=1)
    assert out["near"] is None and len(places) == 4
    assert sorted(c["needed"] for c in out["candidates"]) == [L.NEAR_MIN_PAIRS,
                                                             L.NEAR_MIN_PAIRS + 1]
    assert len({c["name"] for c in out["candidates"]}) == 2


@pytest.mark.slow
def test_go_and_route_refuse_a_place_that_is_not_near_naming_the_one_that_is(rooms):
    from omnihoming.errors import BadInput, EXIT_NOT_ARRIVED

    _d, db, places, (scan, expected) = rooms
    other = next(n for n in sorted(places) if n.split("-")[0] != expected.split("-")[0])
    with PlaceLibrary(db, create=False) as lib:
        assert L.require_near(lib, scan, expected)["near"] == expected
        with pytest.raises(L.NotNear, match=r"'%s' is not near here: the robot is near '%s'"
                           % (other, expected)) as exc:
            L.require_near(lib, scan, other)
        assert exc.value.status == EXIT_NOT_ARRIVED
        with pytest.raises(BadInput, match="unknown place"):
            L.require_near(lib, scan, "nowhere")


@pytest.mark.slow
def test_go_accepts_any_place_within_reach_even_when_another_is_nearer(rooms, tmp_path):
    # require_near refuses only a place that is not among the verified candidates within reach:
    # the expected place recorded a second time as "twin" is exactly as near, whichever of the two
    # locate names, so go may home to either; a place of the other room is still refused
    import shutil

    _d, db, places, (scan, expected) = rooms
    lib_path = tmp_path / "twins.sqlite"
    shutil.copy(db, lib_path)
    with PlaceLibrary(lib_path) as lib:
        lib.put("twin", json.loads((_d / ("%s.json" % expected)).read_text()))
        answer = L.locate(lib, scan)
        assert answer["near"] in (expected, "twin")
        for name in (expected, "twin"):
            assert L.require_near(lib, scan, name)["near"] == answer["near"]
        other = next(n for n in sorted(places) if n.split("-")[0] != expected.split("-")[0])
        with pytest.raises(L.NotNear):
            L.require_near(lib, scan, other)
