"""The virtual truth is compared in the target scan's frame, where the solver answers.

A scan's bearings are measured from the scanner's index mark; a virtual board records the true pose
with the index mark's world bearing (``meta.pose.heading_deg``). The true homing vector is the world
vector from the target's place to the current one turned by −(the target's heading). A target
recorded at heading 0 hides a world-frame truth; these record it at 90°.
"""

import json
import math
import re

import pytest

from conftest import run_homing

from omnihoming.evaluation.scenes import scan_at
from omnihoming.fw import World
from omnihoming.method.solve import solve
from omnihoming.report import scan_true_rotation, scan_truth, truth_errors, world_bearing
from omnihoming.rig.virtual import default_world
from omnihoming.scanfile import Scan, save_scan

TARGET = (2600, 2700)
CURRENT = (2306, 2098)


def _posed(x, y, heading=None):
    pose = {"x_mm": x, "y_mm": y}
    if heading is not None:
        pose["heading_deg"] = heading
    return Scan(features=[], meta={"pose": pose})


def test_scan_truth_turns_the_world_vector_into_the_target_frame():
    # current 1000 mm due north (world bearing 90°) of a target whose index mark faces north:
    # straight ahead of the target's index mark, α = 0 in its frame
    l_mm, a = scan_truth(_posed(0, 0, 90.0), _posed(0, 1000, 45.0))
    assert l_mm == pytest.approx(1000.0) and a == pytest.approx(0.0, abs=1e-9)
    # the target facing west (180°), the current place east of it (world 0°): behind it, α = 180°
    assert scan_truth(_posed(0, 0, 180.0), _posed(500, 0))[1] == pytest.approx(180.0)
    # a pose without a heading is at heading 0: the world bearing as is (atan2(-3, -4) = 216.87°)
    l_mm, a = scan_truth(_posed(0, 0), _posed(-4, -3))
    assert (l_mm, a) == pytest.approx((5.0, math.degrees(math.atan2(-3, -4)) + 360.0))
    assert scan_truth(_posed(0, 0), Scan(features=[])) is None
    # the inverse, for drawing on the world map: α in the target frame + its heading
    assert world_bearing(_posed(0, 0, 90.0), 0.0) == pytest.approx(90.0)
    assert scan_true_rotation(_posed(0, 0, 90.0), _posed(1, 1, 45.0)) == pytest.approx(315.0)


@pytest.fixture(scope="module")
def turned_scans(tmp_path_factory):
    """Target and current of the issue's case, both scanned at heading 90° in the default world."""
    work = tmp_path_factory.mktemp("truth-frame")
    world = World.load(str(default_world()))
    t = scan_at(world, TARGET, noise_seed=11, heading_deg=90.0)
    c = scan_at(world, CURRENT, noise_seed=12, heading_deg=90.0)
    save_scan(work / "t90.json", t)
    save_scan(work / "c90.json", c)
    return work, t, c


@pytest.mark.slow
def test_the_answer_at_heading_90_agrees_with_the_truth(turned_scans):
    _work, t, c = turned_scans
    sol = solve(t, c, mode="robust")
    l_true, a_true = scan_truth(t, c)
    # world vector (−294, −602): 670 mm at 244.0°; in the target frame (heading 90) 154.0°
    assert l_true == pytest.approx(math.hypot(294, 602))
    assert a_true == pytest.approx(math.degrees(math.atan2(-602, -294)) % 360.0 - 90.0)
    pos_err, bearing_err = truth_errors(sol, t, c)
    # the world-frame comparison said ~950 mm and −90° off; the answer itself is within a few cm
    assert pos_err < 50.0 and abs(bearing_err) < 3.0


@pytest.mark.slow
def test_solve_json_and_table_compare_in_the_target_frame(turned_scans):
    work, _t, _c = turned_scans
    r = run_homing("solve", work / "t90.json", work / "c90.json", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert abs((doc["alpha_deg"] - doc["truth"]["alpha_deg"] + 180) % 360 - 180) < 3.0
    assert doc["truth"]["alpha_deg"] == pytest.approx(154.0, abs=0.1)
    r = run_homing("solve", work / "t90.json", work / "c90.json", "--table")
    assert r.returncode == 0, r.stderr
    # every pair's α error is printed as "(+12.3°)": none near the −90° of a world-frame truth
    errs = [float(e) for e in re.findall(r"\(\s*([+-]\d+\.\d)°\)", r.stdout)]
    assert len(errs) > 10
    assert sorted(abs(e) for e in errs)[len(errs) // 2] < 10.0
    assert re.search(r"^truth +67\.0 cm +154\.0°$", r.stdout, re.M)


@pytest.mark.slow
def test_where_and_go_report_the_truth_in_the_target_frame(tmp_path):
    db = str(tmp_path / "places.sqlite")
    env = {"HOMING_DB": db}
    assert run_homing("record", "t90", "--pose", "%d,%d,90" % TARGET, env=env).returncode == 0
    r = run_homing("where", "t90", "--pose", "%d,%d,90" % CURRENT, "--json", env=env)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["true_error"]["distance_mm"] < 50.0 and abs(doc["true_error"]["bearing_deg"]) < 3.0
    r = run_homing("where", "t90", "--pose", "%d,%d,90" % CURRENT, env=env)
    line = next(ln for ln in r.stdout.splitlines() if "virtual truth" in ln)
    assert float(line.split(":")[1].split("mm")[0]) < 50.0
    r = run_homing("go", "t90", "--pose", "%d,%d,90" % CURRENT, "--json", "--motion-noise", "0",
                   env=env)
    doc = json.loads(r.stdout)
    first = doc["steps"][0]
    assert first["true_alpha_deg"] == pytest.approx(154.0, abs=0.1)
    assert abs((first["alpha_deg"] - first["true_alpha_deg"] + 180) % 360 - 180) < 3.0
