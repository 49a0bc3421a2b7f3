"""The paper-like experiment on the default world, and generated scenes, through the whole core.

The default world (firmware/boards/virtual/worlds/default.json) puts the current place 670 mm from
the target at α = 244° (the paper's §IV: l = 67 cm, α = 244°). Scans come from the virtual board's
sensor physics and the firmware's edge detection (omnihoming.evaluation.scenes), so this is the product's
path minus the serial link.
"""

import json
import math

import pytest

from omnihoming.evaluation import scenes
from omnihoming.method import baselines
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve
from omnihoming.scanfile import load_scan, save_scan

from conftest import run_homing


def dang(a, b):
    return wrap180(a - b)


@pytest.fixture(scope="module")
def default_pair():
    return scenes.default_world_pair(noise_seed=1)


def test_default_world_truth_is_the_papers(default_pair):
    assert default_pair.truth_l_mm == pytest.approx(670.0, abs=0.5)  # default.json's note
    assert default_pair.truth_alpha_deg == pytest.approx(244.0, abs=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("noise_seed", [1, 2])
def test_paper_experiment_solved_within_a_few_cm_and_degrees(noise_seed):
    sp = scenes.default_world_pair(noise_seed=noise_seed)
    sol = solve(sp.target, sp.current, "fuzzy")
    assert sol.answerable
    assert len(sol.pairs) >= 4  # the paper had 4 matched pairs; our scans give more
    assert abs(sol.l_mm - 670.0) < 30.0
    assert abs(dang(sol.alpha_deg, 244.0)) < 2.0
    # the home heading is in the current scan's frame (α + 180° − φ); these scans are aligned
    assert abs(dang(sol.rotation_deg, 0.0)) < 0.2
    assert sol.home_heading_deg == pytest.approx((sol.alpha_deg + 180.0 - sol.rotation_deg) % 360.0)
    # The reported uncertainty is a real spread, not zero or a guess of the whole room.
    assert 0.0 < sol.uncertainty["l_sigma_mm"] < 100.0
    assert 0.0 < sol.uncertainty["alpha_sigma_deg"] < 10.0


@pytest.mark.slow
def test_cli_table_on_default_world_files(default_pair, tmp_path):
    t, c = tmp_path / "t.json", tmp_path / "c.json"
    save_scan(t, default_pair.target)
    save_scan(c, default_pair.current)
    proc = run_homing("solve", t, c, "--table")
    assert proc.returncode == 0, proc.stderr
    truth_line = [line for line in proc.stdout.splitlines() if line.startswith("truth")][0]
    assert "67.0 cm" in truth_line and "244.0°" in truth_line
    doc = json.loads(run_homing("solve", t, c, "--json").stdout)
    assert abs(doc["l_mm"] - 670.0) < 30.0
    assert doc["truth"]["l_mm"] == pytest.approx(670.0, abs=0.5)


@pytest.mark.slow
def test_raw_only_files_give_the_same_answer(default_pair, tmp_path):
    # Features absent: load_scan extracts them with the firmware's edges from the raw profiles,
    # which is how the features in memory were made, so the answer is identical.
    import dataclasses

    paths = []
    for name, scan in (("t", default_pair.target), ("c", default_pair.current)):
        p = tmp_path / ("%s.json" % name)
        save_scan(p, dataclasses.replace(scan, features=None))
        paths.append(p)
    t, c = (load_scan(p) for p in paths)
    assert len(t.features) == len(default_pair.target.features)
    a = solve(t, c, "fuzzy")
    b = solve(default_pair.target, default_pair.current, "fuzzy")
    assert a.l_mm == pytest.approx(b.l_mm, abs=0.01)  # file rounding of features only
    assert abs(dang(a.alpha_deg, b.alpha_deg)) < 0.01


@pytest.mark.slow
def test_generated_scenes_are_deterministic_and_carry_truth():
    a = scenes.generate_pairs(2, seed=777)
    b = scenes.generate_pairs(2, seed=777)
    for x, y in zip(a, b):
        assert x.target.features == y.target.features and x.current.features == y.current.features
        assert 300.0 <= x.truth_l_mm <= 1500.0  # worlds.random_scene's baseline range
        t, c = x.target.true_position_mm(), x.current.true_position_mm()
        assert math.hypot(c[0] - t[0], c[1] - t[1]) == pytest.approx(x.truth_l_mm)
        assert len(x.target.features) >= 5
    assert a[0].target.features != a[1].target.features


def test_baselines_point_the_right_way_on_the_default_world(default_pair):
    # ALV gives a direction only; ICP on the range profiles gives a vector. Loose bounds: they are
    # the baselines, expected to be worse than the method (bench reports how much).
    l_alv, a_alv = baselines.alv(default_pair.target.features, default_pair.current.features)
    assert l_alv is None and abs(dang(a_alv, 244.0)) < 45.0
    l_icp, a_icp = baselines.icp(default_pair.target, default_pair.current)
    assert abs(l_icp - 670.0) < 200.0 and abs(dang(a_icp, 244.0)) < 20.0


@pytest.mark.slow
def test_short_baseline_scenes_and_robust_mode_on_them():
    # The end of a homing run: 30–300 mm. The robust mode's vectors come from the inputs'
    # centroids, so they carry no |v| ≥ 0 bias; the paper's fuzzy l̃ does (bench: short_baselines).
    pairs = scenes.generate_pairs(2, seed=31337, min_baseline_mm=30.0, max_baseline_mm=300.0)
    for sp in pairs:
        assert 30.0 <= sp.truth_l_mm <= 300.0
        sol = solve(sp.target, sp.current, "robust")
        assert abs(sol.l_mm - sp.truth_l_mm) < 30.0
