"""The product end to end, as a user drives it: `homing board` in one process, the CLI in others.

Everything real: the firmware on the MicroPython unix port behind a pty, pyserial, mpy-cross and
mpremote for flashing, SQLite for the place library.
"""

import json
import math
import os

import pytest

from omnihoming.fw import FIRMWARE_DIR

from conftest import run_homing

#: every test here takes seconds: left out of `make test-fast` (README, under "Layout")
pytestmark = pytest.mark.slow

WORLD = json.loads((FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json").read_text())
TARGET = WORLD["places"]["target"]
# The paper's experiment (§IV): the current place is 67 cm from the target at α = 244°.
CURRENT = (TARGET[0] + 670.0 * math.cos(math.radians(244.0)),
           TARGET[1] + 670.0 * math.sin(math.radians(244.0)))


def homing(*args, db=None, check=True, timeout=120):
    proc = run_homing(*args, env=None if db is None else {"HOMING_DB": str(db)}, timeout=timeout)
    assert "Traceback" not in proc.stderr, proc.stderr
    if check:
        assert proc.returncode == 0, "homing %s -> %d\n%s" % (" ".join(map(str, args)),
                                                             proc.returncode, proc.stderr)
    return proc


@pytest.fixture
def board(start_board):
    return start_board()


def test_flash_info_scan_record_where_go(board, tmp_path, busy_cores):
    # every core busy meanwhile (busy_cores): the flow holds on a machine with other work
    proc, dev = board
    db = tmp_path / "places.sqlite"

    first = json.loads(homing("flash", "--port", dev, "--json").stdout)
    assert first["verified"] and first["info"]["board"] == "virtual"
    second = json.loads(homing("flash", "--port", dev, "--json").stdout)
    assert second["updated"] == [] and len(second["up_to_date"]) == len(first["updated"]) + len(first["up_to_date"])
    assert "0 updated" in homing("flash", "--port", dev).stdout

    info = json.loads(homing("info", "--port", dev, "--json").stdout)
    assert info["board"] == "virtual" and info["samples_per_rev"] == 3600

    scan_file = tmp_path / "here.json"
    homing("scan", "--port", dev, "-o", scan_file)
    doc = json.loads(scan_file.read_text())
    assert doc["format"] == "omniscan/1" and len(doc["features"]) >= 10

    homing("pose", "--port", dev, "--set", "%d,%d" % tuple(TARGET))
    homing("record", "target", "--port", dev, db=db)
    listed = json.loads(homing("places", "--json", db=db).stdout)
    assert [p["name"] for p in listed["places"]] == ["target"]

    homing("pose", "--port", dev, "--set", "%d,%d" % tuple(round(v) for v in CURRENT))
    where = json.loads(homing("where", "target", "--port", dev, "--json", db=db).stdout)
    # Issue 5's bar: within 50 mm and 3 degrees of the true vector (67 cm at 244 degrees).
    assert where["true_error"]["distance_mm"] <= 50.0
    assert abs(where["true_error"]["bearing_deg"]) <= 3.0
    assert abs(where["alpha_deg"] - 244.0) <= 3.0

    go = homing("go", "target", "--port", dev, "--json", db=db, check=False)
    assert go.returncode == 0, go.stderr
    result = json.loads(go.stdout)
    assert result["arrived"] and result["final_true_distance_mm"] <= 50.0
    pose = json.loads(homing("pose", "--port", dev, "--json").stdout)
    assert math.dist((pose["x_mm"], pose["y_mm"]), TARGET) <= 50.0


def test_a_scan_at_once_after_each_pose_change_on_a_busy_machine(start_board, busy_cores,
                                                                 tmp_path):
    # every core busy: pose --set and at once scan, three places; then go from a start that
    # failed before on a loaded host (step 2's SCAN after the move met a board still rendering
    # each retried POSE_REQ): its second step is scanned, whatever the method makes of it
    proc, dev = start_board("--pose", "3748,2343,98.1")
    for x, y, h in ((3000, 2200, 45), (2306, 2098, 180), tuple(TARGET) + (90,)):
        homing("pose", "--port", dev, "--set=%d,%d,%g" % (x, y, h))
        scan = homing("scan", "--port", dev, "-o", tmp_path / "s.json", "--json")
        assert json.loads(scan.stdout)["features"] >= 10
    db = tmp_path / "places.sqlite"
    homing("pose", "--port", dev, "--set=2600,2700,0")
    homing("record", "home", "--port", dev, db=db)
    homing("pose", "--port", dev, "--set=3748,2343,98.1")
    go = homing("go", "home", "--port", dev, "--json", db=db, check=False)
    assert go.returncode in (0, 3), go.stderr
    assert len(json.loads(go.stdout)["steps"]) >= 2


def test_vanished_board_is_exit_1_within_seconds(board, tmp_path):
    proc, dev = board
    homing("info", "--port", dev)
    # a pty's number is free for the next terminal once nobody holds it open, and another test's
    # board may be given it at once (then `info` would find that board and exit 0): holding the
    # device open keeps the number ours, so what is asked is the vanished board's own device
    hold = os.open(dev, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        proc.kill()
        proc.wait()
        out = homing("info", "--port", dev, check=False, timeout=30)
    finally:
        os.close(hold)
    assert out.returncode == 1 and out.stderr.startswith("homing: ")


def test_unknown_place_and_missing_library_are_exit_2(tmp_path):
    db = tmp_path / "none.sqlite"
    out = homing("where", "nowhere", "--db", db, check=False)
    assert out.returncode == 2 and "no place library" in out.stderr
    assert not db.exists()  # asking did not create an empty library
    homing("places", "--db", db, check=False)
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"\x00garbage" * 64)
    out = homing("places", "--db", bad, check=False)
    assert out.returncode == 2 and "corrupt" in out.stderr
    assert bad.read_bytes() == b"\x00garbage" * 64
