"""The fuzzy path end to end: zero spreads give the crisp answer, metamorphic properties hold
through the cuts, cuts agree with the extension principle, and ``homing solve`` prints the contract.
"""

import json

import numpy as np
import pytest

from omnihoming.evaluation import oracle
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve
from omnihoming.scanfile import Feature, Scan, save_scan

from conftest import C0, T0, dang, noisy, run_homing, truth, view


def test_singleton_equals_measured_pair_by_pair():
    # Zero spreads: every cut is the crisp value, so COA is eq. 3.1 exactly (docs/METHOD.md, "Modes").
    tgt, cur = noisy(view(T0), 1), noisy(view(C0), 2)
    m = solve(tgt, cur, "measured")
    s = solve(tgt, cur, "singleton")
    assert len(m.pairs) == len(s.pairs) > 3
    for a, b in zip(m.pairs, s.pairs):
        assert b.l_mm == pytest.approx(a.l_mm, abs=1e-6)
        assert abs(dang(b.alpha_deg, a.alpha_deg)) < 1e-6
    assert s.l_mm == pytest.approx(m.l_mm, abs=1e-6)


def test_fuzzy_cuts_are_nested_and_hold_the_centre():
    sol = solve(noisy(view(T0), 3), noisy(view(C0), 4), "fuzzy")
    for p in sol.pairs:
        cuts = np.array(p.l_cuts)
        assert len(cuts) == DEFAULT.levels
        assert np.all(np.diff(cuts[:, 1]) >= -1e-9) and np.all(np.diff(cuts[:, 2]) <= 1e-9)  # nested
        assert cuts[0, 1] <= p.l_mm <= cuts[0, 2]
        a = np.array(p.alpha_cuts)  # unwrapped around the core: shift α by whole turns into it
        shifted = p.alpha_deg + 360.0 * np.arange(-2, 3)
        assert np.any((a[0, 1] - 1e-9 <= shifted) & (shifted <= a[0, 2] + 1e-9))


@pytest.mark.slow
def test_pipeline_cuts_match_the_sup_min_oracle():
    # The extension principle by brute force (oracle.sup_min_oracle) on two of the pipeline's pairs.
    sol = solve(noisy(view(T0), 5), noisy(view(C0), 6), "fuzzy")
    for p in sol.pairs[:2]:
        tri = [np.array([p.inputs[k]]) for k in ("r_t", "r_c", "theta_t", "theta_c")]
        levels = [0.0, 0.5]
        o = oracle.sup_min_oracle(*tri, levels, n=7, zoom_n=5, zooms=6)
        for q, level in enumerate(levels):
            row = [c for c in p.l_cuts if abs(c[0] - level) < 1e-9][0]
            width = row[2] - row[1]
            assert abs(row[1] - o["l_lo"][0, q]) <= 0.005 * width + 1e-3
            assert abs(row[2] - o["l_hi"][0, q]) <= 0.005 * width + 1e-3


@pytest.mark.parametrize("phi_deg", [90.0, 359.5])
def test_fuzzy_rotation_rotates_alpha_keeps_l(phi_deg):
    tgt, cur = noisy(view(T0), 7), noisy(view(C0), 8)
    rot = lambda fs: [Feature(**dict(f.__dict__, theta_deg=(f.theta_deg + phi_deg) % 360.0)) for f in fs]
    base = solve(tgt, cur, "fuzzy")
    turned = solve(rot(tgt), rot(cur), "fuzzy")
    assert turned.l_mm == pytest.approx(base.l_mm, abs=1e-6)
    assert abs(dang(turned.alpha_deg, base.alpha_deg + phi_deg)) < 1e-6


def test_fuzzy_swap_turns_alpha_by_180():
    # scans known to be aligned (an estimated φ and its σ, added to θ_c only, would make the two
    # directions differ by the estimate's own noise)
    from omnihoming.method.rotation import given

    tgt, cur = noisy(view(T0), 9), noisy(view(C0), 10)
    fwd = solve(tgt, cur, "fuzzy", rotation=given(0.0))
    back = solve(cur, tgt, "fuzzy", pairs=None, rotation=given(0.0))
    assert len(back.pairs) == len(fwd.pairs)
    assert back.l_mm == pytest.approx(fwd.l_mm, rel=1e-9)
    assert abs(dang(back.alpha_deg, fwd.alpha_deg + 180.0)) < 1e-6


def test_fuzzy_scaling_ranges_scales_l_when_spreads_are_relative():
    # With purely relative range spreads (no mm floor or border term) the fuzzy numbers scale with
    # the world, so l̃ and its COA scale exactly.
    cfg = DEFAULT.replace(fz_r_base_mm=0.0, fz_r_border_mm=0.0, fz_r_rel=0.01)
    t, c = (0.0, 0.0), (300.0, -250.0)
    # (the rotation is given: its estimate's σ has a range floor, which does not scale)
    from omnihoming.method.rotation import given

    base = solve(noisy(view(t), 11), noisy(view(c), 12), "fuzzy", cfg=cfg, rotation=given(0.0))
    k = 1.5
    scale = lambda fs: [Feature(**dict(f.__dict__, r_mm=f.r_mm * k)) for f in fs]
    big = solve(scale(noisy(view(t), 11)), scale(noisy(view(c), 12)), "fuzzy", cfg=cfg,
                pairs=([p.current for p in base.pairs], [p.target for p in base.pairs]),
                rotation=given(0.0))
    assert big.l_mm == pytest.approx(k * base.l_mm, rel=1e-9)
    assert abs(dang(big.alpha_deg, base.alpha_deg)) < 1e-9


def test_same_place_is_here_with_no_bearing():
    # Identical scans: every pair's l-cut holds 0 at every level, so no pair says anything about α:
    # the answer is "here" (distance 0: the fused core of l̃, which is 0 for every pair), no bearing.
    f = view(T0)
    for mode in ("fuzzy", "measured", "robust"):
        sol = solve(f, f, mode)
        assert sol.answerable and sol.here
        assert sol.alpha_deg is None and sol.home_heading_deg is None
        assert sol.l_mm == pytest.approx(0.0, abs=1e-6)


def _write_pair(tmp_path):
    t = Scan(features=noisy(view(T0), 13), meta={"pose": {"x_mm": T0[0], "y_mm": T0[1]}})
    c = Scan(features=noisy(view(C0), 14), meta={"pose": {"x_mm": C0[0], "y_mm": C0[1]}})
    save_scan(tmp_path / "t.json", t)
    save_scan(tmp_path / "c.json", c)
    return str(tmp_path / "t.json"), str(tmp_path / "c.json")


@pytest.mark.slow
def test_cli_json_contract(tmp_path):
    t, c = _write_pair(tmp_path)
    proc = run_homing("solve", t, c, "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["mode"] == "fuzzy"
    # the home heading is in the current scan's frame: α + 180° − φ
    assert doc["home_heading_deg"] == pytest.approx(
        (doc["alpha_deg"] + 180.0 - doc["rotation_deg"]) % 360.0, abs=2e-3)
    l_true, a_true = truth(T0, C0)
    assert abs(doc["l_mm"] - l_true) < 30.0 and abs(dang(doc["alpha_deg"], a_true)) < 3.0
    assert doc["uncertainty"]["l_sigma_mm"] > 0
    p = doc["pairs"][0]
    for key in ("current", "target", "l_mm", "alpha_deg", "weight", "inputs", "l_cuts", "alpha_cuts"):
        assert key in p
    for key in ("r_t", "r_c", "theta_t", "theta_c"):
        m, a, b = p["inputs"][key]
        assert a >= 0 and b >= 0
    assert [c[0] for c in p["l_cuts"]] == pytest.approx(list(np.linspace(0, 1, DEFAULT.levels)))
    assert all(lo <= hi for _, lo, hi in p["l_cuts"])


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["measured", "singleton", "robust"])
def test_cli_modes(tmp_path, mode):
    t, c = _write_pair(tmp_path)
    doc = json.loads(run_homing("solve", t, c, "--json", "--mode", mode).stdout)
    assert doc["mode"] == mode and doc["answerable"]


@pytest.mark.slow
def test_cli_table_has_pairs_final_and_errors(tmp_path):
    t, c = _write_pair(tmp_path)
    proc = run_homing("solve", t, c, "--table")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert any(line.startswith("final") for line in lines)
    assert any(line.startswith("truth") and "66.6 cm" in line for line in lines)  # |(−290,−600)| = 666.4 mm
    n_pairs = sum(1 for line in lines if line.startswith("("))
    assert n_pairs >= 4


@pytest.mark.slow
def test_cli_bad_mode_exits_2(tmp_path):
    t, c = _write_pair(tmp_path)
    proc = run_homing("solve", t, c, "--mode", "magic")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
