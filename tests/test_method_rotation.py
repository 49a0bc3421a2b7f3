"""The robot turned between the scans: φ from the scans alone, every answer in the right frame.

Metamorphic: turning the current scan by ψ (its landmarks then appear at θ − ψ) is the same scene
seen by a robot turned by ψ more, so l and the target-frame α must not change and rotation_deg must
grow by exactly ψ. The fit uses θ_c only through θ_c + φ, so the turned scan's optimum is the
original's shifted by ψ; what is left is the fit's convergence (steps below 1e-7 rad, 6e-6°) and
the arithmetic's rounding: the tolerances below are 10× that (1e-4° in φ and α, 1e-3 mm in l at
l ≈ 670 mm, i.e. l · 1e-4° in radians ≈ 1.2e-3 mm).
"""

import json
import math

import numpy as np

import pytest

from omnihoming.evaluation import scenes
from omnihoming.method import rotation
from omnihoming.method.match import feature_arrays
from omnihoming.method.solve import MODES, solve
from omnihoming.report import turn_words
from omnihoming.scanfile import Feature, Scan, save_scan

from omnihoming.fw import world

from conftest import C0, LANDMARKS, T0, dang, noisy, run_homing, truth, view

PHI_TOL_DEG = 1e-4
L_TOL_MM = 2e-3


def _turned(features, psi_deg):
    """Features of a robot turned by ψ (ccw): every bearing θ − ψ, the gaps unchanged."""
    return [Feature(**dict(f.__dict__, theta_deg=(f.theta_deg - psi_deg) % 360.0)) for f in features]


@pytest.fixture(scope="module")
def feature_pair():
    return noisy(view(T0), 21), noisy(view(C0), 22)


# across 0/360 both ways, far turns, and bearings that are no multiple of any sample step
@pytest.mark.parametrize("psi_deg", [0.0137, -0.0513, 90.0, 179.993, 243.21, 359.977])
def test_turning_the_current_features_shifts_rotation_only(feature_pair, psi_deg):
    tgt, cur = feature_pair
    base = {m: solve(tgt, cur, m) for m in ("robust", "fuzzy")}
    for m in ("robust", "fuzzy"):
        got = solve(tgt, _turned(cur, psi_deg), m)
        assert got.answerable and got.rotation.fixed
        assert abs(dang(got.rotation_deg, base[m].rotation_deg + psi_deg)) < PHI_TOL_DEG
        assert got.l_mm == pytest.approx(base[m].l_mm, abs=L_TOL_MM)
        assert abs(dang(got.alpha_deg, base[m].alpha_deg)) < PHI_TOL_DEG
        # the home heading is in the current frame: it turns by −ψ
        assert abs(dang(got.home_heading_deg, base[m].home_heading_deg - psi_deg)) < PHI_TOL_DEG
    assert 0.0 <= got.rotation_deg < 360.0


def test_every_mode_answers_a_turned_feature_pair_in_the_targets_frame(feature_pair):
    # exact-geometry landmarks with 15 mm / 0.1° noise, the current robot turned by 123.4°: each
    # mode's answer is within the aligned test's bounds of the truth (30 mm, 3°), φ within 0.2°
    tgt, cur = feature_pair
    l_true, a_true = truth(T0, C0)
    for m in MODES:
        sol = solve(tgt, _turned(cur, 123.4), m)
        assert sol.answerable, (m, sol.reason)
        assert abs(dang(sol.rotation_deg, 123.4)) < 0.2
        assert abs(sol.l_mm - l_true) < 30.0 and abs(dang(sol.alpha_deg, a_true)) < 3.0
        assert sol.rotation.sigma_deg > 0


def test_the_vote_gives_each_basin_its_translation(feature_pair):
    # The strongest basin of the (φ, C − T) vote is the true turn (within its 2° grid step) and
    # carries the vote's C − T, which guides the basin's first match: within one vote cell (100 mm)
    # of the truth (φ off by ≤ 1° moves a landmark 3 m away by ≤ 52 mm, plus the 15 mm noise).
    tgt, cur = feature_pair
    l_true, a_true = truth(T0, C0)
    d_true = l_true * np.array([math.cos(math.radians(a_true)), math.sin(math.radians(a_true))])
    got = rotation.basins(feature_arrays(tgt), feature_arrays(_turned(cur, 123.4)))
    phi, d = got[0]
    assert abs(dang(phi, 123.4)) <= 1.0
    assert np.hypot(*(d - d_true)) < 100.0


@pytest.mark.slow
def test_array_rolled_profiles_shift_rotation_by_the_roll():
    # Raw profiles rolled by k whole degrees (10k intensity samples, k range samples): the edge code
    # sees the same circular signal, so its features turn by exactly k and so does φ.
    sp = scenes.default_world_pair(noise_seed=3)
    base = solve(sp.target, sp.current, "robust")
    for k in (1, 200, 359):
        rolled = scenes.rolled_scan(sp.current, k)
        got = solve(sp.target, rolled, "robust")
        assert abs(dang(got.rotation_deg, base.rotation_deg + k)) < PHI_TOL_DEG
        assert got.l_mm == pytest.approx(base.l_mm, abs=L_TOL_MM)
        assert abs(dang(got.alpha_deg, base.alpha_deg)) < PHI_TOL_DEG


@pytest.mark.slow
def test_a_scan_rendered_at_a_heading_is_solved_with_that_rotation():
    # the default world's experiment (67 cm at 244°) with the robot turned by 90° between the scans,
    # rendered by the simulator at that heading: φ within 0.2°, l and α as the aligned bounds
    sp = scenes.default_world_pair(noise_seed=1)
    w = sp.world
    pose = (sp.current.meta["pose"]["x_mm"], sp.current.meta["pose"]["y_mm"])
    cur = scenes.scan_at(w, pose, sp.current.meta["noise_seed"], heading_deg=90.0)
    sol = solve(sp.target, cur, "robust")
    assert abs(dang(sol.rotation_deg, 90.0)) < 0.2
    assert abs(sol.l_mm - 670.0) < 30.0 and abs(dang(sol.alpha_deg, 244.0)) < 2.0
    assert abs(dang(sol.home_heading_deg, 244.0 + 180.0 - 90.0)) < 2.0


@pytest.mark.slow
def test_the_pose_check_moves_each_range_profile_into_the_others_pose():
    # A scan against itself rolled by k whole degrees (its range samples k bins on) at the pose
    # (φ = k, C − T = 0): every echo lands in its own bin with its own range, so all agree (1, exact);
    # across the default experiment (67 cm at 244°, current turned by 90°) the true pose explains the
    # profiles better than the same translation with φ off by 30° or the translation reversed.
    sp = scenes.default_world_pair(noise_seed=1)
    for k in (0, 37, 359):
        same = rotation._pose_evidence(sp.target, scenes.rolled_scan(sp.target, k), rotation.DEFAULT)
        assert same(float(k), np.zeros(2)) == 1.0
    pose = (sp.current.meta["pose"]["x_mm"], sp.current.meta["pose"]["y_mm"])
    cur = scenes.scan_at(sp.world, pose, sp.current.meta["noise_seed"], heading_deg=90.0)
    at = rotation._pose_evidence(sp.target, cur, rotation.DEFAULT)
    d = 670.0 * np.array([math.cos(math.radians(244.0)), math.sin(math.radians(244.0))])
    assert at(90.0, d) > max(at(60.0, d), at(120.0, d), at(90.0, -d))


def _corridor_world():
    """A 6 × 1.6 m corridor, point-symmetric about its middle (3000, 800): each wall's panels
    repeat on the opposite wall run the other way, so the view from the middle turned by 180° is
    the same view."""
    long_panels = [[700, 0.2], [500, 0.8], [900, 0.35], [400, 0.9], [1300, 0.15], [600, 0.7]]
    short_panels = [[500, 0.3], [300, 0.85]]
    return world.World.from_dict({"walls": [
        {"from": [0, 0], "to": [6000, 0], "albedo": 0.5, "panels": long_panels},
        {"from": [6000, 0], "to": [6000, 1600], "albedo": 0.6, "panels": short_panels},
        {"from": [6000, 1600], "to": [0, 1600], "albedo": 0.5, "panels": long_panels},
        {"from": [0, 1600], "to": [0, 0], "albedo": 0.6, "panels": short_panels},
    ]})


def _solve_json(target, current, *options):
    """``homing solve TARGET CURRENT --json`` as a separate process: its JSON (exit 0 asserted)."""
    proc = run_homing("solve", target, current, "--json", *options)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.slow
def test_symmetric_corridor_seen_from_its_middle_cannot_fix_rotation(tmp_path):
    # From the middle the target scan repeats every 180°: "turned by φ, moved by d" and "turned by
    # φ + 180°, moved by −d" explain the current scan equally well, so no φ may be given.
    w = _corridor_world()
    t = scenes.scan_at(w, (3000.0, 800.0), noise_seed=5)
    c = scenes.scan_at(w, (3400.0, 900.0), noise_seed=6, heading_deg=30.0)
    save_scan(tmp_path / "t.json", t)
    save_scan(tmp_path / "c.json", c)
    doc = _solve_json(tmp_path / "t.json", tmp_path / "c.json")
    assert doc["rotation_fixed"] is False and doc["rotation_deg"] is None
    assert doc["answerable"] is False and doc["l_mm"] is None and doc["alpha_deg"] is None
    assert "rotation" in doc["reason"]
    # the same corridor seen from off its middle is not symmetric: φ is fixed there
    t2 = scenes.scan_at(w, (1500.0, 500.0), noise_seed=7)
    c2 = scenes.scan_at(w, (1900.0, 700.0), noise_seed=8, heading_deg=30.0)
    sol = solve(t2, c2, "robust")
    assert sol.rotation.fixed and abs(dang(sol.rotation_deg, 30.0)) < 0.5
    # a turn known from elsewhere (odometry says 30° ± 5°) leaves one of the two explanations:
    # φ is fitted within the prior's reach (3σ + a vote step), so the twin 180° away is not tried
    doc = _solve_json(tmp_path / "t.json", tmp_path / "c.json", "--mode", "robust",
                      "--rotation", "30,5")
    assert doc["rotation_fixed"] is True and abs(dang(doc["rotation_deg"], 30.0)) < 0.5
    assert doc["answerable"] is True
    truth_l = math.hypot(400.0, 100.0)  # (3000, 800) → (3400, 900)
    assert abs(doc["l_mm"] - truth_l) < 30.0
    assert abs(dang(doc["alpha_deg"], math.degrees(math.atan2(100.0, 400.0)))) < 3.0


@pytest.mark.slow
def test_a_known_rotation_is_held_exactly():
    # --rotation 90 (σ 0): φ is not fitted, so it is exactly the given value with σ 0, and the answer
    # is the translation fitted with it — the turned default experiment (67 cm at 244°) within the
    # aligned bounds of the test above
    sp = scenes.default_world_pair(noise_seed=1)
    pose = (sp.current.meta["pose"]["x_mm"], sp.current.meta["pose"]["y_mm"])
    cur = scenes.scan_at(sp.world, pose, sp.current.meta["noise_seed"], heading_deg=90.0)
    rot = rotation.estimate(feature_arrays(sp.target.features), feature_arrays(cur.features),
                            prior=(450.0, 0.0))
    assert rot.fixed and rot.phi_deg == 90.0 and rot.sigma_deg == 0.0
    sol = solve(sp.target, cur, "robust", rotation=rot)
    assert sol.rotation_deg == 90.0
    assert abs(sol.l_mm - 670.0) < 30.0 and abs(dang(sol.alpha_deg, 244.0)) < 2.0
    assert sol.home_heading_deg == pytest.approx((sol.alpha_deg + 180.0 - 90.0) % 360.0, abs=1e-9)


@pytest.fixture(scope="module")
def default_scans(tmp_path_factory):
    d = tmp_path_factory.mktemp("scans")
    sp = scenes.default_world_pair(noise_seed=2)
    save_scan(d / "t.json", sp.target)
    # inside a box of the default world: the scan sees the box's inner faces a few cm away
    save_scan(d / "box.json", scenes.scan_at(sp.world, (3474.0, 4434.0), noise_seed=9))
    return d, sp


@pytest.mark.slow
def test_identical_scans_say_here_with_no_bearing_through_the_cli(default_scans):
    d, sp = default_scans
    doc = _solve_json(d / "t.json", d / "t.json", "--mode", "robust")
    assert doc["answerable"] is True and doc["here"] is True
    assert doc["alpha_deg"] is None and doc["home_heading_deg"] is None
    assert doc["l_mm"] == pytest.approx(0.0, abs=1e-6)  # every pair's vector is exactly 0
    assert doc["in_words"].startswith("here")
    # the paper's modes too (in process): every pair's l̃ reaches 0, its core is exactly 0
    for mode in ("fuzzy", "singleton", "measured"):
        sol = solve(sp.target, sp.target, mode)
        assert sol.answerable and sol.here and sol.alpha_deg is None
        assert sol.l_mm == pytest.approx(0.0, abs=1e-6)


@pytest.mark.slow
def test_one_pair_gives_no_answer_through_the_cli(tmp_path):
    # One landmark in common: two equations for three unknowns (φ, C − T), so no answer.
    one = [(3000, 500, 1.5, -0.8, 0.9)]
    for name, pos in (("t", T0), ("c", C0)):
        save_scan(tmp_path / ("%s.json" % name), Scan(features=view(pos, landmarks=one)))
    doc = _solve_json(tmp_path / "t.json", tmp_path / "c.json")
    assert doc["answerable"] is False and doc["l_mm"] is None
    assert doc["rotation_fixed"] is False and "too few" in doc["reason"]
    for mode in MODES:
        sol = solve(view(T0, landmarks=one), view(C0, landmarks=one), mode)
        assert not sol.answerable and sol.l_mm is None
    # with the turn known (the robot kept its heading) two unknowns remain: one pair answers, with
    # the noise-free views the true vector (eq. 2.1 on exact inputs) up to the file's rounding: θ
    # and r are stored to 1e-4, so each bearing is off by ≤ 5e-5° (≤ 0.003 mm at the landmark's
    # 3 km), each range by ≤ 5e-5 mm: l within 0.01 mm, α within 0.01 mm / 666 mm ≈ 1e-3°
    doc = _solve_json(tmp_path / "t.json", tmp_path / "c.json", "--mode", "measured",
                      "--rotation", "0")
    assert doc["answerable"] is True and doc["rotation_deg"] == 0.0
    l_true, a_true = truth(T0, C0)
    assert doc["l_mm"] == pytest.approx(l_true, abs=0.01)
    assert abs(dang(doc["alpha_deg"], a_true)) < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("value, message", [("abc", "not a number"), ("0,-1", "too small"),
                                             ("0,1,2", "DEG or DEG,SIGMA")])
def test_a_bad_rotation_option_is_refused_by_name(default_scans, value, message):
    d, _sp = default_scans
    proc = run_homing("solve", d / "t.json", d / "t.json", "--rotation", value)
    assert proc.returncode == 2 and "--rotation" in proc.stderr and message in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_a_pose_inside_a_box_gives_no_confident_answer_through_the_cli(default_scans):
    d, _sp = default_scans
    doc = _solve_json(d / "t.json", d / "box.json", "--mode", "robust")
    assert doc["answerable"] is False and doc["l_mm"] is None


def test_turn_words_follow_the_sign_convention():
    assert turn_words(35.2) == "turn 35° left"        # ccw positive = left
    assert turn_words(-35.2) == "turn 35° right"
    assert turn_words(324.8) == "turn 35° right"      # 324.8° ccw is 35.2° cw
    assert turn_words(0.3) == "no turn"
    assert turn_words(180.2) == "turn round (180°)"


@pytest.mark.slow
def test_compass_baseline_finds_a_pure_turn():
    # the same scan with its arrays rolled by 37°: no parallax, the correlation peak is the turn
    sp = scenes.default_world_pair(noise_seed=1)
    assert rotation.compass(sp.target, scenes.rolled_scan(sp.target, 37)) == pytest.approx(37.0, abs=1e-9)


def _moved_radially(features, k, by_mm):
    """The features with feature k's landmark ``by_mm`` farther along its line of sight (a box
    pushed away from the robot): the same bearing and look, the range ``by_mm`` longer."""
    return [Feature(**dict(f.__dict__, r_mm=f.r_mm + by_mm)) if i == k else f
            for i, f in enumerate(features)]


def test_a_moved_landmark_is_set_aside_and_reported():
    # Exact views of the eight landmarks, the robot turned by 57°; one landmark's range 600 mm
    # longer in the current view (it moved straight away from the robot). Its pair's vector
    # r_t·u(θ_t) − r_c·u(θ_c) then lies exactly 600 mm from the other seven's along u(θ_c): it is
    # matched (same bearing, same look) and set aside, and `rejected` names it with its distance
    # from the agreed vector (600 mm up to the fitted vector's error, within the aligned test's
    # 30 mm bound). The answer is the seven others': within the aligned bounds (30 mm, 3°).
    l_true, a_true = truth(T0, C0)
    cur = _turned(view(C0), 57.0)
    k = 2
    moved = _moved_radially(cur, k, 600.0)
    for mode in ("robust", "fuzzy"):
        sol = solve(view(T0), moved, mode)
        assert sol.answerable, sol.reason
        assert abs(sol.l_mm - l_true) < 30.0 and abs(dang(sol.alpha_deg, a_true)) < 3.0
        assert k not in [p.current for p in sol.pairs]
        doc = sol.to_json()
        (rej,) = [r for r in doc["rejected"] if r["current"] == k]
        assert abs(rej["off_mm"] - 600.0) < 30.0 and rej["by"] in ("rotation", "fusion")
    # unmoved, nothing is set aside
    assert solve(view(T0), cur, "robust").to_json()["rejected"] == []


def _two_groups(n_static):
    """A current view in which the first ``n_static`` landmarks are where they were, seen from C0,
    and the others moved together (a set of furniture turned and pushed as one): they are seen
    as from (600, 300) with the robot turned by −40°, so that they alone explain a second pose as
    well as the static ones explain the true one."""
    static, group = LANDMARKS[:n_static], LANDMARKS[n_static:]
    return sorted(view(C0, static) + view((600.0, 300.0), group, rotate_deg=40.0),
                  key=lambda f: f.theta_deg)


def test_two_poses_explained_alike_give_no_answer_and_a_clear_winner_does():
    # 4 landmarks say "turned by 0, moved to C0", the other 4 say "turned by −40°, moved to
    # (600, 300)": each pose keeps 4 consistent pairs and predicts the same share of the edges, so
    # neither is ahead of the other (no margin) and the better of the two would be a guess: no
    # rotation, and the reason names both. With 6 against 2 the static landmarks win clearly: the
    # true pose, within the aligned bounds.
    sol = solve(view(T0), _two_groups(4), "robust")
    assert not sol.answerable and not sol.rotation.fixed
    assert "two rotations" in sol.reason and "equally" in sol.reason
    l_true, a_true = truth(T0, C0)
    sol = solve(view(T0), _two_groups(6), "robust")
    assert sol.answerable and sol.rotation.fixed
    assert abs(dang(sol.rotation_deg, 0.0)) < 0.2
    assert abs(sol.l_mm - l_true) < 30.0 and abs(dang(sol.alpha_deg, a_true)) < 3.0
