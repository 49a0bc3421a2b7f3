"""`go` in a changed world: home recorded before the change, the robot started in a changed copy
(people, moved furniture, other light; the sparse world and the default one). Doubtful answers are
not driven on: a short exploratory move and a new scan, within ``--explore``; a blocked way is
not driven into; arrival is never claimed away from the place."""

import importlib.util
import json
import math

import pytest
import test_product_e2e as e2e

from omnihoming import homing as homing_module
from omnihoming.evaluation.evaluate import confident_wrong, position_sigma_mm
from omnihoming.fw import FIRMWARE_DIR
from omnihoming.method.geometry import polar_to_xy
from omnihoming.scanfile import Scan

WORLDS = FIRMWARE_DIR / "boards" / "virtual" / "worlds"
TOOLS = FIRMWARE_DIR.parent / "tools"


def _go_trials():
    spec = importlib.util.spec_from_file_location("go_trials", TOOLS / "go_trials.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _scan(ranges):
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=360.0 / len(ranges),
                ranges_mm=list(ranges), max_mm=10000)


def test_arrival_asks_fewer_pairs_only_of_a_place_with_few_features():
    # min(8, max(4, ⌈n/2⌉)): the sparse world's 7-feature place needs 4, a 12-feature one 6, the
    # default world's 25-30 the full 8; a place of unknown size the full 8
    assert [homing_module.arrival_pairs(n) for n in (7, 9, 12, 30, 0)] == [4, 5, 6, 8, 8]


def test_an_exploratory_move_goes_where_the_sonar_shows_room():
    # 360 ranges (1° apart): 500 mm all round (a 300 mm move needs 300 + 250), open towards 90°
    # (3 m) and 270° (2 m)
    ranges = [500] * 360
    for k in range(60, 121):
        ranges[k] = 3000
    for k in range(240, 301):
        ranges[k] = 2000
    scan = _scan(ranges)
    assert homing_module.explore_heading(scan, 300.0) == (90.0, 300.0)
    assert homing_module.explore_heading(scan, 300.0, prefer_deg=265.0) == (265.0, 300.0)  # free
    assert homing_module.explore_heading(scan, 300.0, prefer_deg=180.0) == (90.0, 300.0)   # not
    assert homing_module.explore_heading(scan, 300.0, avoid_deg=100.0) == (270.0, 300.0)
    # the default move (EXPLORE_MM, 500 mm) needs 750 mm: towards 90° and 270° too
    assert homing_module.explore_heading(scan) == (90.0, homing_module.EXPLORE_MM)
    assert homing_module.explore_heading(scan, prefer_deg=265.0) == (265.0, homing_module.EXPLORE_MM)
    # 320 mm all round leaves 70 mm, under a third of the move: nowhere to go
    assert homing_module.explore_heading(_scan([320] * 360), 300.0) is None
    # no echo at all says nothing: not taken as room
    assert homing_module.explore_heading(_scan([0] * 360)) is None


def test_the_sonar_shows_free_what_its_cones_hold_nearer_than_their_readings():
    # a reading r at θ: the nearest surface anywhere in θ ± 7.5° (half the 15° cone), so a bearing
    # is free out to the farthest reading whose cone holds it; none with an echo: nothing said (inf)
    ranges = [0] * 360
    ranges[0], ranges[5] = 800, 1200      # cones [-7.5°, 7.5°] and [-2.5°, 12.5°]
    free = homing_module.free_range_mm(_scan(ranges), [353.75, 2.25, 12.25, 20.0])
    assert list(free) == [800.0, 1200.0, 1200.0, math.inf]
    assert homing_module.free_range_mm(Scan(features=[], intensity_step_deg=0.1), [0.0]) is None


def test_a_blocked_way_is_where_the_sonar_does_not_show_the_robots_corridor_free():
    # the corridor: 100 mm radius + 20 mm + a·tan 3° each side, a the distance along the path
    ranges = [0] * 360
    ranges[0] = 800                       # straight ahead, 800 mm: its cone holds [-7.5°, 7.5°]
    # the nearest place not shown free: the cone's last bearing on the 0.5° grid (7.25°), at 800 mm:
    # 800·sin 7.25° = 101 mm aside (< 120 + 794·tan 3° = 162), 800·cos 7.25° along
    assert homing_module.blocked_mm(_scan(ranges), 0.0, 1000.0) == pytest.approx(
        800.0 * math.cos(math.radians(7.25)))
    assert homing_module.blocked_mm(_scan(ranges), 0.0, 600.0) is None    # beyond the move's end
    assert homing_module.blocked_mm(_scan(ranges), 90.0, 1000.0) is None  # not on that way
    # a wall 170 mm beside the robot (readings 80°-100°): its nearest place towards the path is at
    # 82.75°, 170·sin 82.75° = 169 mm aside (> 120 + 21·tan 3°): beside the way, not in it
    side = [0] * 360
    for k in range(80, 101):
        side[k] = 170
    assert homing_module.blocked_mm(_scan(side), 0.0, 1000.0) is None
    # ... and in the way of a move towards it: its cones hold 72.5°-107.5°, and the bearings
    # farthest from 90° on the grid, 72.75° and 107.25°, lie 170·sin 17.25° = 50 mm aside and
    # 170·cos 17.25° along, the nearest
    assert homing_module.blocked_mm(_scan(side), 90.0, 1000.0) == pytest.approx(
        170.0 * math.cos(math.radians(17.25)))


def test_go_explores_on_a_doubtful_answer_and_explore_0_stops_at_it(tmp_path):
    # recorded in the sparse world; started 2.0 m away in its copy with the room's light changed:
    # the first scan's answer is doubtful (too few pairs carry it); go explores (towards its home
    # direction, or round what stands in that way) and gets home. With --explore 0 it stops
    # there: exit 3.
    db = tmp_path / "places.sqlite"
    rec = e2e.homing("record", "home", "--world", WORLDS / "sparse.json", "--pose", "2300,2000,0",
                     db=db, check=False)
    assert rec.returncode == 0, rec.stderr
    start = ("--world", WORLDS / "sparse-light.json", "--pose", "3687,567,104.15")
    go = e2e.homing("go", "home", *start, "--json", db=db, check=False)
    result = json.loads(go.stdout)
    assert go.returncode == 0 and result["arrived"], go.stderr
    first = result["steps"][0]
    # (an answer too few pairs carry: the echoes' net share, echo_net_share, answers this scan;
    # before it there was no answer)
    assert first["explore"] and first["doubt"] and first["answerable"]
    # towards the doubtful answer's home direction: where the sonar does not show that way free,
    # along it as far as it does, else round it by the free corridor nearest it (as here: "around
    # an obstacle"; before, the most room); the message says which
    assert first["explore_towards"] in (homing_module.TOWARDS_DOUBTFUL, homing_module.TOWARDS_AROUND)
    assert "(%s; 1 of at most" % first["explore_towards"] in go.stderr
    assert all(s["explore_towards"] is None for s in result["steps"] if not s["explore"])
    assert 0 < first["moved_mm"] <= homing_module.EXPLORE_MM * 1.1       # short: 3 % distance noise
    assert result["explored"] >= 1 and result["final_true_distance_mm"] <= 50
    assert "exploring" in go.stderr
    stop = e2e.homing("go", "home", *start, "--explore", "0", "--json", db=db, check=False)
    assert stop.returncode == 3
    result = json.loads(stop.stdout)
    assert not result["arrived"] and result["explored"] == 0
    # (before the echoes' net share: "no answer")
    assert result["reason"].startswith("lost: only 2 matched pair(s) carry the answer"), (
        result["reason"])
    assert result["steps"][0]["moved_mm"] == 0


@pytest.mark.slow
def test_go_in_changed_worlds_never_claims_a_false_arrival_nor_drives_on_a_confident_wrong_answer():
    # tools/go_trials.py changed: 2 starts 0.4-2.0 m away at random headings in each shipped
    # changed copy (sparse: people, furniture, light, all; default: all), 10 trials. What must hold
    # whatever the method gives: no arrival claimed farther than 50 mm from the place, no step
    # driven on a confident wrong answer (error > max(100 mm, 3σ)), every run that stops says why.
    # How many arrive within 4 scans is the method's figure (docs/CHANGED-WORLDS.md); at least
    # half of them here (a floor that catches a homing loop that stopped working).
    summary = _go_trials().run("changed", trials=2, seed=3, scans=4, say=lambda m: None)
    assert summary["trials"] == 10
    assert summary["false_arrivals"] == 0
    assert summary["steps_driven_on_confident_wrong"] == 0
    for r in summary["trials_detail"]:
        assert r["arrived"] or r["reason"]
        if r["arrived"]:
            assert r["final_mm"] <= 50
    assert summary["arrived_within_mm_in_scans"] >= 5


def _driven_on_confident_wrong(result):
    """The steps of a ``go --json`` run that drove on an answer (not an exploratory move) whose
    error against the truth exceeds max(100 mm, 3 σ_v), σ_v from its own l and α σ; the last
    chance on a remembered answer (``remembered_from``) drives on that step's answer."""
    bad = []
    by_number = {s["step"]: s for s in result["steps"]}
    for move in result["steps"]:
        s = by_number.get(move.get("remembered_from"), move)
        if not move["moved_mm"] or move["explore"] or not s["answerable"] or s["alpha_deg"] is None:
            continue
        ax, ay = polar_to_xy(s["l_mm"], s["alpha_deg"])
        tx, ty = polar_to_xy(s["true_distance_mm"], s["true_alpha_deg"])
        unc = s["uncertainty"]
        sigma = position_sigma_mm(s["l_mm"], unc["l_sigma_mm"], unc["alpha_sigma_deg"])
        if confident_wrong(math.hypot(ax - tx, ay - ty), sigma):
            bad.append(move["step"])
    return bad


def _go(tmp_path, home_world, home_pose, world, start):
    db = tmp_path / "places.sqlite"
    rec = e2e.homing("record", "home", "--world", WORLDS / home_world, "--pose", home_pose, db=db,
                     check=False, timeout=300)
    assert rec.returncode == 0, rec.stderr
    go = e2e.homing("go", "home", "--world", WORLDS / world, "--pose", start, "--json", db=db,
                    check=False, timeout=600)
    assert go.returncode in (0, 3), go.stderr
    return go, json.loads(go.stdout)


@pytest.mark.slow
@pytest.mark.parametrize("start", ["2653,1497,274.96", "2997,1967,289.58"])
def test_go_gets_home_in_the_sparse_world_with_everything_changed(tmp_path, start):
    # recorded in the sparse world (7 features: plain walls, three boxes); started 0.6-0.7 m away
    # at headings 275° and 290° in its copy with a person standing about, a box moved, one added
    # and one side's light changed (sparse-all.json). Home within 50 mm of the place in at most
    # 4 scans, and no step driven on an answer that was confidently wrong. The first start drives
    # on its first answer and each later answer agrees with where that move must have taken the
    # robot (dead reckoning); the second has too few pairs at first (an exploratory move), then
    # an answer it drives on.
    go, result = _go(tmp_path, "sparse.json", "2300,2000,0", "sparse-all.json", start)
    assert go.returncode == 0 and result["arrived"], go.stderr
    assert result["final_true_distance_mm"] <= 50 and result["scans"] <= 4
    assert _driven_on_confident_wrong(result) == []
    later = [s["dead_reckoning"] for s in result["steps"][1:] if s["answerable"] and not s["explore"]]
    assert later and "agrees" in later and "disagrees" not in later


@pytest.mark.slow
def test_go_drives_round_a_person_in_the_way_in_the_changed_default_world(tmp_path):
    # recorded at the default world's place (2600, 2700); started 1.2 m away at (1576, 2059) in
    # its copy with people, moved boxes and a wall's light changed (default-all.json): a person
    # of radius 202 mm stands at (1934, 2589), 585 mm along the straight way home and 259 mm
    # beside it, where the robot (radius 100 mm) would hit them. go neither drives into them nor
    # stops: its first answer (1209 mm, the truth 1208) is driven round them in one step, two
    # legs (``homing.round_legs``: 200 mm 15° right of the way home, then home as the answer,
    # moved by the first leg, says), and the second scan, 38 mm from the place, arrives by dead
    # reckoning: home within 50 mm in 2 scans, no bump, no step on a confident wrong answer. (With
    # the way round an exploratory move, main at 76107f8, it took 3 scans.)
    go, result = _go(tmp_path, "default.json", "2600,2700,0", "default-all.json", "1576,2059,12.43")
    assert go.returncode == 0 and result["arrived"], go.stderr
    assert result["final_true_distance_mm"] <= 50 and result["scans"] <= 2
    assert result["bumps"] == 0
    first = result["steps"][0]
    assert not first["explore"] and first["doubt"].startswith("the way home is blocked")
    assert first["second_leg"] is not None and first["second_leg"]["moved_mm"] > 0
    assert _driven_on_confident_wrong(result) == []


@pytest.mark.slow
def test_go_explores_far_from_the_place_and_drives_only_on_a_confirmed_answer(tmp_path):
    # recorded in the sparse world; started 1.62 m away at heading 160° in its copy with a box
    # moved and one added (sparse-furniture.json): the first scan fixes no rotation from there, so
    # go explores (at most EXPLORE_MM, 700 mm, 3 % distance noise). The next scan's answer is the
    # echoes' on 2 feature pairs, fewer than ECHO_MIN_PAIRS = 3: not driven on but remembered, and
    # go explores towards it (half the distance it says). The scan after that agrees, so go drives
    # on it, and the last scan, agreeing with dead reckoning, arrives: 4 scans, truly within 50 mm,
    # no step on a confident wrong answer.
    go, result = _go(tmp_path, "sparse.json", "2300,2000,0", "sparse-furniture.json",
                     "3920,2021,160.34")
    assert go.returncode == 0 and result["arrived"], go.stderr
    assert result["scans"] <= 4 and result["final_true_distance_mm"] <= 50
    first, second, last = result["steps"][0], result["steps"][1], result["steps"][-1]
    assert first["explore"] and not first["answerable"]
    assert 0 < first["moved_mm"] <= homing_module.EXPLORE_MM * 1.1
    assert second["explore"] and second["answerable"]
    assert second["explore_towards"] == "the doubtful answer"
    # half the distance the doubtful answer says (3 % distance noise on the move)
    assert 0 < second["moved_mm"] <= 0.5 * second["l_mm"] * 1.1
    assert last["dead_reckoning"] == "agrees"
    assert _driven_on_confident_wrong(result) == []


@pytest.mark.slow
def test_go_gets_home_from_far_where_the_first_scan_fixes_no_rotation():
    # tools/go_trials.py changed --seed 81, the first world (sparse.json recorded, started in
    # sparse-people.json, people standing about): its 3rd start, 1.85 m from the place at heading
    # 128.8°. The first scan fixes no rotation, so go explores; the scan after the move answers
    # alone since the checks that yield to the echoes' net share and the light (docs/ROTATION.md
    # "A wider search where the echoes would refuse"; the same with the wider search itself
    # off), and go drives on it: home within 50 mm in at most 4 scans, no step on a confident
    # wrong answer. (Before them, this scan had no answer either and the two scans laid together
    # by the move, ``homing.joint_pose``, fixed the pose; tests/test_homing_joint.py holds that
    # rule on its own.)
    go_trials = _go_trials()
    summary = go_trials.run("changed", trials=3, seed=81, scans=4, say=lambda m: None,
                            worlds=[(WORLDS / "sparse.json", WORLDS / "sparse-people.json")])
    row = summary["trials_detail"][2]
    assert tuple(row["start"]) == (1855, 3795, 128.84)
    assert summary["false_arrivals"] == 0 and summary["steps_driven_on_confident_wrong"] == 0
    assert row["explored"] >= 1 and row["answered_any"]
    assert row["arrived"] and row["final_mm"] <= 50 and row["scans"] <= 4
