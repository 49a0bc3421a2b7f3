"""Every bearing the commands report is in [0°, 360°), printed and in JSON: a rotation of 359.98°
prints as 0.0, never 360.0; a pair's α-cuts lie around a core in [0°, 360°) like its α; a solve of a
scan against itself says "here" without an empty uncertainty."""

import json
import re

import pytest

from conftest import run_homing

from omnihoming.evaluation.scenes import scan_at
from omnihoming.fw import World
from omnihoming.method.solve import solve
from omnihoming.report import shown_deg
from omnihoming.rig.virtual import default_world
from omnihoming.scanfile import save_scan


def test_shown_deg_rounds_then_folds():
    assert shown_deg(359.97) == 0.0 and "%.1f" % shown_deg(359.97) == "0.0"
    assert shown_deg(359.94) == pytest.approx(359.9)
    assert shown_deg(359.996, 2) == 0.0 and shown_deg(-0.01) == 0.0
    assert shown_deg(-90.0) == 270.0 and shown_deg(720.04) == 0.0


@pytest.fixture(scope="module")
def scans(tmp_path_factory):
    """The default world's target at heading 0 and the same place at heading 359.97 (so the
    rotation between them rounds to 360.0 at one decimal), and a place 67 cm away."""
    work = tmp_path_factory.mktemp("angles")
    w = World.load(str(default_world()))
    t = scan_at(w, (2600, 2700), noise_seed=1)
    c = scan_at(w, (2306, 2098), noise_seed=2, heading_deg=359.97)
    for name, s in (("t", t), ("c", c)):
        save_scan(work / ("%s.json" % name), s)
    return work, t, c


def test_alpha_cuts_lie_around_a_core_in_0_360_like_alpha(scans):
    _work, t, c = scans
    sol = solve(t, c, mode="fuzzy")
    seen = 0
    for p in sol.pairs:
        if not p.alpha_cuts:
            continue
        seen += 1
        top = max(p.alpha_cuts)
        core = (top[1] + top[2]) / 2.0
        assert 0.0 <= core < 360.0
        assert all(lo <= hi and hi - lo <= 360.0 for _, lo, hi in p.alpha_cuts)
        # the pair's centre of area lies inside its support (the widest cut), in the same turn
        lo0, hi0 = min(p.alpha_cuts)[1:]
        a = p.alpha_deg
        assert any(lo0 - 1e-6 <= a + k <= hi0 + 1e-6 for k in (-360.0, 0.0, 360.0))
        assert 0.0 <= a < 360.0
    assert seen > 10
    # the target's bearings are in [0, 360), and a pair at α ≈ 244° (the world's layout) is not
    # reported as −116°
    assert all(-1.0 < min(p.alpha_cuts)[1] and max(p.alpha_cuts)[2] < 361.0 + 90.0
               for p in sol.pairs if p.alpha_cuts)


@pytest.mark.slow
def test_solve_prints_no_360_and_no_empty_uncertainty(scans):
    work, _t, _c = scans
    r = run_homing("solve", work / "t.json", work / "c.json", "--mode", "robust")
    assert r.returncode == 0, r.stderr
    assert "360.00" not in r.stdout and re.search(r"rotation (0\.0\d|359\.9\d)°", r.stdout)
    r = run_homing("solve", work / "t.json", work / "t.json")
    assert r.returncode == 0, r.stderr
    assert "here" in r.stdout and "± -" not in r.stdout and "within 0 mm" not in r.stdout
    doc = json.loads(run_homing("solve", work / "t.json", work / "t.json", "--json").stdout)
    # one place: the truth has a distance of 0 and no bearing
    assert doc["truth"]["l_mm"] == 0.0 and doc["truth"]["alpha_deg"] is None


@pytest.mark.slow
def test_where_and_locate_print_no_360(tmp_path):
    env = {"HOMING_DB": str(tmp_path / "p.sqlite")}
    assert run_homing("record", "dock", "--pose", "2600,2700,0", env=env).returncode == 0
    # the robot at the place, turned 359.96° (0.04° clockwise)
    r = run_homing("where", "dock", "--pose", "2620,2700,359.96", "--mode", "robust", env=env)
    assert r.returncode == 0, r.stderr
    assert "360.0" not in r.stdout
    r = run_homing("locate", "--pose", "2620,2700,359.96", env=env)
    assert r.returncode == 0, r.stderr
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith("dock"))
    assert "360.0" not in row
