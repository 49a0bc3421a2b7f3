"""``--plot FILE`` on scan, solve, where, go, route and locate: each writes a picture of what it
did, a PNG of the figure's size (``plots.*_SIZE`` inches × ``plots.DPI``: matplotlib writes a figure
of W × H inches at d dots per inch as W·d × H·d pixels when no tight bounding box is asked), not
blank, or an SVG when the name says so; a file that could not be written is refused before the scan.
"""

import json
import xml.etree.ElementTree as ET

import pytest

from conftest import run_homing

from omnihoming import plots
from omnihoming.evaluation.scenes import scan_at
from omnihoming.fw import World
from omnihoming.method.solve import solve
from omnihoming.rig.virtual import default_world
from omnihoming.scanfile import save_scan

DOCK = "2600,2700,90"
AWAY = "2306,2098,200"  # 67 cm at 244° from the dock, turned 110°


def picture(path, size_in):
    """The PNG at ``path`` as an array, checked: the figure's pixel size, and not blank (a white
    figure has every pixel 1.0: at least 2 % of them must differ, and the grey levels vary)."""
    import matplotlib.image

    img = matplotlib.image.imread(str(path))
    w, h = (round(v * plots.DPI) for v in size_in)
    assert img.shape[:2] == (h, w)
    grey = img[..., :3].mean(axis=2)
    assert (grey < 0.98).mean() > 0.02
    assert grey.var() > 1e-3
    return img


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    work = tmp_path_factory.mktemp("plot")
    env = {"HOMING_DB": str(work / "places.sqlite")}
    for name, pose in (("dock", DOCK), ("hall", "1500,2300,0")):
        r = run_homing("record", name, "--pose", pose, env=env)
        assert r.returncode == 0, r.stderr
    return work, env


@pytest.mark.slow
def test_scan_plot_raw_and_features_only(lib):
    work, env = lib
    r = run_homing("scan", "-o", work / "s.json", "--raw", "--pose", AWAY, "--plot",
                   work / "scan.png", env=env)
    assert r.returncode == 0, r.stderr
    assert "picture -> %s" % (work / "scan.png") in r.stderr
    picture(work / "scan.png", plots.SCAN_SIZE)
    r = run_homing("scan", "-o", work / "f.json", "--pose", DOCK, "--plot", work / "scan.svg",
                   env=env)
    assert r.returncode == 0, r.stderr
    root = ET.parse(work / "scan.svg").getroot()
    assert root.tag.endswith("svg")
    assert root.get("width") == "%gpt" % (plots.SCAN_SIZE[0] * 72)  # SVG in points, 72 an inch
    assert len(root) > 0 and (work / "scan.svg").stat().st_size > 20000


@pytest.mark.slow
def test_solve_where_plots(lib):
    work, env = lib
    for f, pose in (("t.json", DOCK), ("c.json", AWAY)):
        assert run_homing("scan", "-o", work / f, "--pose", pose, env=env).returncode == 0
    r = run_homing("solve", work / "t.json", work / "c.json", "--plot", work / "solve.png")
    assert r.returncode == 0, r.stderr
    picture(work / "solve.png", plots.SOLUTION_SIZE)
    r = run_homing("solve", work / "t.json", work / "c.json", "--table", "--plot",
                   work / "table.png")
    assert r.returncode == 0 and "final" in r.stdout
    picture(work / "table.png", plots.SOLUTION_SIZE)
    r = run_homing("where", "dock", "--pose", AWAY, "--json", "--plot", work / "where.png", env=env)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["place"] == "dock"  # stdout stays the JSON alone
    picture(work / "where.png", plots.SOLUTION_SIZE)


@pytest.mark.slow
def test_go_route_locate_plots(lib):
    work, env = lib
    r = run_homing("go", "dock", "--pose", AWAY, "--plot", work / "go.png", env=env)
    assert r.returncode == 0, r.stderr
    picture(work / "go.png", plots.PATH_SIZE)
    r = run_homing("route", "hall", "dock", "--pose", AWAY, "--plot", work / "route.png", env=env)
    assert r.returncode == 0, r.stderr
    picture(work / "route.png", plots.PATH_SIZE)
    r = run_homing("locate", "--pose", AWAY, "--plot", work / "locate.png", env=env)
    assert r.returncode == 0, r.stderr
    picture(work / "locate.png", plots.LOCATE_SIZE)
    r = run_homing("locate", "--scan", work / "c.json", "--plot", work / "locate2.png", env=env)
    assert r.returncode == 0, r.stderr
    picture(work / "locate2.png", plots.LOCATE_SIZE)


@pytest.mark.slow
@pytest.mark.parametrize("argv", [
    ["scan", "-o", "{w}/x.json", "--plot", "{w}/x.jpg"],
    ["where", "dock", "--plot", "{w}/nodir/x.png"],
    ["go", "dock", "--plot", "{w}"],
    ["locate", "--plot", "{w}/x.gif"],
])
def test_a_plot_that_cannot_be_written_is_refused_before_the_scan(lib, argv):
    work, env = lib
    r = run_homing(*[a.format(w=work) for a in argv], env=env)
    assert r.returncode == 2, r.stderr
    assert "--plot" in r.stderr and "Traceback" not in r.stderr
    assert "fresh virtual board" not in r.stderr  # no board was started, no scan spent
    assert not (work / "x.json").exists()


@pytest.mark.slow
def test_the_solve_picture_sets_aside_what_the_fusion_gave_no_weight():
    w = World.load(str(default_world()))
    t = scan_at(w, (2600, 2700), 1, heading_deg=90.0)
    c = scan_at(w, (2306, 2098), 2, heading_deg=200.0)
    robust = solve(t, c, mode="robust")
    aside = plots.set_aside(robust)
    assert aside == [k for k, p in enumerate(robust.pairs) if p.weight == 0.0]
    assert 0 < len(aside) < len(robust.pairs)  # the robust fit rejects some pairs here
    assert plots.set_aside(solve(t, c, mode="fuzzy")) == []  # the paper's weights are all > 0


@pytest.mark.slow
def test_without_matplotlib_everything_runs_and_plot_says_what_is_missing(tmp_path):
    # a matplotlib that cannot be imported (as on a machine without it), first on the path
    (tmp_path / "shadow").mkdir()
    (tmp_path / "shadow" / "matplotlib.py").write_text("raise ImportError('No module named matplotlib')\n")
    w = World.load(str(default_world()))
    for name, xy, seed in (("t.json", (2600, 2700), 1), ("c.json", (2306, 2098), 2)):
        save_scan(tmp_path / name, scan_at(w, xy, seed))
    env = {"PYTHONPATH": str(tmp_path / "shadow")}
    r = run_homing("solve", tmp_path / "t.json", tmp_path / "c.json", env=env)
    assert r.returncode == 0 and "mode fuzzy: l = " in r.stdout, r.stderr
    r = run_homing("solve", tmp_path / "t.json", tmp_path / "c.json", "--plot", tmp_path / "s.png",
                   env=env)
    assert r.returncode == 2 and "--plot needs matplotlib" in r.stderr and r.stdout == ""
    assert not (tmp_path / "s.png").exists()
