"""`go` as a user runs it against a `homing board`: headings, refused poses, bumps, "lost", drive
templates. Every command is a separate process (the CLI), the board is the real firmware."""

import json
import math
import random

import pytest
import test_product_e2e as e2e

from omnihoming import homing as homing_module
from omnihoming.evaluation.worlds import random_world_dict
from omnihoming.fw import FIRMWARE_DIR, World
from omnihoming.method.solve import Solution
from omnihoming.rig.virtual import VirtualBoard

WORLD = json.loads((FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json").read_text())
TARGET = WORLD["places"]["target"]


def homing(*args, db=None, timeout=120):
    """The CLI as a separate process (test_product_e2e's helper), any exit status accepted."""
    return e2e.homing(*args, db=db, check=False, timeout=timeout)


def pose(dev):
    return json.loads(homing("pose", "--port", dev, "--json").stdout)


@pytest.fixture(scope="module")
def board_dev(tmp_path_factory):
    """One virtual board for the module's tests (each places the robot where it needs it)."""
    board = VirtualBoard(board_dir=tmp_path_factory.mktemp("board"))
    yield board.start()
    board.stop()


@pytest.fixture(scope="module")
def recorded(board_dev, tmp_path_factory):
    """The board and a library holding 'target', recorded at the default target facing 0 deg."""
    db = tmp_path_factory.mktemp("library") / "places.sqlite"
    assert homing("pose", "--port", board_dev, "--set", "%d,%d,0" % tuple(TARGET)).returncode == 0
    assert homing("record", "target", "--port", board_dev, db=db).returncode == 0
    return board_dev, db


@pytest.mark.slow
def test_go_from_random_headings_gets_home(recorded):
    dev, db = recorded
    rng = random.Random(11)
    for _ in range(2):
        d, b, h = rng.uniform(400, 1500), rng.uniform(0, 2 * math.pi), rng.uniform(0, 360)
        start = (TARGET[0] + d * math.cos(b), TARGET[1] + d * math.sin(b))
        if homing("pose", "--port", dev, "--set", "%d,%d,%.2f" % (*start, h)).returncode != 0:
            continue  # in an obstacle: refused (tested below)
        go = homing("go", "target", "--port", dev, "--json", db=db)
        assert go.returncode == 0, go.stderr
        result = json.loads(go.stdout)
        assert result["scans"] <= 3
        # the truth from the board, not the loop's own estimate
        assert math.dist((pose(dev)["x_mm"], pose(dev)["y_mm"]), TARGET) <= 50.0


@pytest.mark.slow
def test_poses_in_obstacles_or_outside_the_room_are_refused(board_dev, tmp_path):
    # the box centred at (3300, 4200) holds (3474, 4434) (tests/test_firmware_virtual_collisions.py works it
    # out); (6571, 6553) is beyond the 6 x 5 m room
    dev = board_dev
    before = pose(dev)
    for bad in ("3474,4434", "6571,6553,90"):
        r = homing("pose", "--port", dev, "--set", bad)
        assert r.returncode == 2 and "obstacle or outside the room" in r.stderr
    assert pose(dev) == before
    ok = homing("pose", "--port", dev, "--set", "1200,2300,45", "--json")
    assert json.loads(ok.stdout) == {"x_mm": 1200, "y_mm": 2300, "heading_deg": 45.0}
    # a board is not started at all from a refused pose: nothing on stdout, the reason on stderr
    r = homing("board", "--dir", str(tmp_path / "b"), "--pose", "6571,6553", timeout=30)
    assert r.returncode == 2 and r.stdout == "" and "outside the room" in r.stderr


@pytest.mark.slow
def test_go_does_not_drive_into_a_box_in_its_way(tmp_path):
    # the box centred at (3600, 1300) is a 400 x 400 square turned 45 deg (corners 283 mm from its
    # centre); the straight way from the start (3500, 800) to the place (3450, 1800) crosses it
    # (at y = 1300 the way is at x = 3475, inside the box's 3317..3883). The scan's sonar shows it
    # in the robot's corridor some 200 mm ahead: with one step allowed, go neither drives into it
    # nor around it: it stops (exit 3) saying the way is blocked, the robot where it was. A fresh
    # board: its noise, and so the first answer, is the same each run.
    board = VirtualBoard(board_dir=tmp_path / "board")
    dev = board.start()
    try:
        db = tmp_path / "places.sqlite"
        homing("pose", "--port", dev, "--set", "3450,1800,0")
        assert homing("record", "here", "--port", dev, db=db).returncode == 0
        homing("pose", "--port", dev, "--set", "3500,800,0")
        go = homing("go", "here", "--port", dev, "--json", "--motion-noise", "0", "--max-steps",
                    "1", db=db)
        assert go.returncode == 3, go.stderr
        result = json.loads(go.stdout)
        assert result["bumps"] == 0 and not result["arrived"] and result["steps"][0]["moved_mm"] == 0
        assert result["reason"].startswith("blocked: the way home is blocked")
        assert "blocked" in go.stderr
        final = pose(dev)
    finally:
        board.stop()
    assert (final["x_mm"], final["y_mm"]) == (3500, 800)


def _solution(l_mm, used, agreement, sigma):
    unc = {"pairs_used": used, "agreement": agreement, "l_sigma_mm": sigma}
    return Solution(mode="robust", l_mm=l_mm, alpha_deg=10.0, home_heading_deg=190.0,
                    answerable=True, reason=None, uncertainty=unc)


def test_a_weak_match_is_lost_never_arrived():
    supports = homing_module.supports
    # near the place a good scan of the default world has 25-28 pairs, agreement >= 0.89, 2.7 mm
    assert supports(_solution(5.0, 25, 0.9, 2.7), arriving=True) == (True, None)
    # the false arrival: a few pairs claiming "within 20 mm"
    for weak in (_solution(12.0, 3, 0.95, 4.0), _solution(12.0, 20, 0.3, 4.0),
                 _solution(12.0, 20, 0.9, 25.0)):
        ok, why = supports(weak, arriving=True)
        assert not ok and why
    # moving: 4 pairs are enough, but not a residual larger than half the distance
    assert supports(_solution(900.0, 4, 0.3, 80.0))[0]
    assert not supports(_solution(900.0, 3, 0.9, 30.0))[0]
    assert not supports(_solution(900.0, 12, 0.9, 460.0))[0]


@pytest.mark.slow
def test_go_in_another_world_is_lost_or_unanswered_never_arrived(tmp_path):
    # a place recorded in the default world, searched for in a generated room that has nothing of
    # it: whatever the scans match is chance; the loop must not claim arrival (it may explore a
    # little, then stops lost, unanswered or blocked)
    db = tmp_path / "places.sqlite"
    assert homing("record", "home", "--pose", "%d,%d" % tuple(TARGET), db=db).returncode == 0
    other = random_world_dict(5)
    w = World.from_dict(other)
    start = next((x, y) for x in range(-1500, 1501, 250) for y in range(-1500, 1501, 250)
                 if w.free(x, y) and w.clearance_mm(x, y) > 400)
    path = tmp_path / "other.json"
    path.write_text(json.dumps(other))
    go = homing("go", "home", "--world", path, "--pose=%d,%d" % start, "--json", db=db)
    assert go.returncode == 3, go.stderr
    if go.stdout.strip():  # the loop ran: it stopped lost or unanswered
        result = json.loads(go.stdout)
        assert not result["arrived"]
        assert any(w in result["reason"] for w in ("lost", "no answer", "blocked"))
    else:  # refused before the loop: the place is not near
        assert "is not near here" in go.stderr


@pytest.mark.parametrize("template, why", [
    ("drive {turn_deg} {distance_mm} {x}", "unknown field"),
    ("drive { {turn_deg} {distance_mm}", "brace"),
    ("drive '{turn_deg} {distance_mm}", "quotation"),
    ("drive {heading_deg:q} {distance_mm}", "format"),
    ("no-such-robot-drive {turn_deg} {distance_mm}", "not found"),
    ("{distance_mm}", "turn_deg"),
])
def test_bad_drive_templates_are_refused_before_the_scan(template, why):
    with pytest.raises(homing_module.BadInput) as exc:
        homing_module.check_drive_template(template)
    assert why in str(exc.value)


@pytest.mark.slow
def test_drive_commands_from_the_cli(recorded, tmp_path):
    dev, db = recorded
    info = lambda: json.loads(homing("info", "--port", dev, "--json").stdout)  # noqa: E731
    scans = info()["last_scan_id"]
    bad = homing("go", "target", "--port", dev, "--drive", "drive { {turn_deg} {distance_mm}", db=db)
    assert bad.returncode == 2 and "--drive" in bad.stderr
    assert info()["last_scan_id"] == scans  # refused before any scan
    homing("pose", "--port", dev, "--set", "2306,2098,0")  # 67 cm at 244 deg from the place
    # the command gets the relative turn and the distance of the step the loop reports
    log = tmp_path / "moves.txt"
    script = "sh -c 'echo \"$0 $1 $2\" >> %s' {turn_deg} {heading_deg} {distance_mm}" % log
    go = homing("go", "target", "--port", dev, "--drive", script, "--max-steps", "1", "--json", db=db)
    assert go.returncode == 3, go.stderr
    step = json.loads(go.stdout)["steps"][0]
    turn, heading, distance = (float(v) for v in log.read_text().split())
    assert turn == pytest.approx(step["turn_deg"], abs=0.06)
    assert turn == pytest.approx((heading + 180.0) % 360.0 - 180.0, abs=0.06)
    assert distance == pytest.approx(step["l_mm"], abs=0.5)
    failing = homing("go", "target", "--port", dev, "--drive", "false {turn_deg} {distance_mm}", db=db)
    assert failing.returncode == 5 and "drive command failed" in failing.stderr
    hung = homing("go", "target", "--port", dev, "--drive", "sleep 30 {turn_deg} {distance_mm}",
                  "--drive-timeout", "0.5", db=db, timeout=20)
    assert hung.returncode == 5 and "did not finish within 0.5 s" in hung.stderr
