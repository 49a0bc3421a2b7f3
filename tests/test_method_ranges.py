"""The range profiles' registration (``method.ranges``) and the poses it proposes to the rotation.

A scan against itself rolled by k whole degrees is the same ring of echoes turned by exactly k°
(sample j of the roll is sample j + k of the scan: bearing j here is bearing j + k there), so the
pose (φ = k, C − T = 0) lays every echo onto itself. The registration's score of a translation is
⟨G∗F, F_s⟩ (F the target's echo image, F_s the current's shifted by s, G a Gaussian), and since a
Gaussian's spectrum is positive, Cauchy–Schwarz in the inner product ⟨·, G∗·⟩ puts the best
translation of the true φ at s = 0.
"""

import math

import numpy as np

import pytest

from omnihoming.evaluation import changed, scenes
from omnihoming.method import ranges, rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import as_arrays, solve
from omnihoming.scanfile import Scan

#: Sparse rooms (plain walls, a few plain boxes) of the development rooms (tools/rotation_choice.py:
#: 84000 onwards, never the evaluation's), all of the changes at once: (room, pair). In the first
#: the vote over the features' pairs finds poses 33° and 104° off the truth and fixes none (its best
#: keeps 3.8 pairs but moves 5 % of the echoes into place); in the second no feature pair of the
#: vote's peaks survives a fit at all.
SPARSE_PAIRS = ((84001, 1), (84006, 0))


@pytest.fixture(scope="module")
def sparse_pairs():
    return [changed.room_changed_pairs(room, [k], "all", "sparse")[0] for room, k in SPARSE_PAIRS]


@pytest.mark.parametrize("k", [0, 38, 358])
def test_a_scan_against_itself_rolled_is_registered_at_the_roll(sparse_pairs, k):
    scan = sparse_pairs[0].target
    phis, score, ds = ranges.register(scan, scenes.rolled_scan(scan, k))
    step = 360.0 / len(phis)
    at = int(round(k / step)) % len(phis)
    # the true φ's best translation is no translation (the module docstring), exactly on the grid
    assert np.all(ds[at] == 0.0)
    # and no other φ lays the echoes onto themselves as well
    assert int(np.argmax(score)) == at


def test_no_range_profile_gives_no_registration(sparse_pairs):
    scan = sparse_pairs[0].target
    bare = Scan(features=scan.features)
    assert ranges.register(bare, scan) is None and ranges.register(scan, bare) is None
    no_echo = Scan(intensity=scan.intensity, ranges_mm=[0] * len(scan.ranges_mm),
                   features=scan.features)
    assert ranges.register(scan, no_echo) is None


@pytest.mark.parametrize("which", [0, 1])
def test_the_range_profiles_pose_fixes_what_the_features_alone_cannot(sparse_pairs, which):
    sp = sparse_pairs[which]
    tgt, cur = as_arrays(sp.target), as_arrays(sp.current)
    alone = rotation.estimate(tgt, cur, DEFAULT.replace(rot_range_poses=0), sp.target, sp.current)
    assert not alone.fixed and alone.phi_deg is None
    rot = rotation.estimate(tgt, cur, DEFAULT, sp.target, sp.current)
    assert rot.fixed
    # the true turn, within 2σ of the answer and within a degree (the development scenes' fixed
    # sparse answers: 0.04–0.5° off)
    err = abs(wrap180(rot.phi_deg - sp.truth_rotation_deg))
    assert err < 1.0 and err < 2.0 * rot.sigma_deg
    # and the solve answers with a position whose σ covers its error
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable
    a = math.radians(sol.alpha_deg)
    off = math.hypot(sol.l_mm * math.cos(a) - sp.truth_l_mm * math.cos(math.radians(sp.truth_alpha_deg)),
                     sol.l_mm * math.sin(a) - sp.truth_l_mm * math.sin(math.radians(sp.truth_alpha_deg)))
    sigma = math.hypot(sol.uncertainty["l_sigma_mm"], sol.l_mm * math.radians(sol.uncertainty["alpha_sigma_deg"]))
    assert off < 3.0 * sigma


def test_a_fixed_pose_is_checked_against_the_range_profiles_nearby(sparse_pairs):
    # The check of a fixed pose looks only at φ within rot_distinct_deg of it: the grid's φ there
    # (2° apart: 5 or 6 of them), none farther.
    sp = sparse_pairs[0]
    phi0 = sp.truth_rotation_deg
    phis, score, ds = ranges.register(sp.target, sp.current, near_deg=(phi0, DEFAULT.rot_distinct_deg))
    assert 5 <= len(phis) <= 6
    assert np.all(np.abs(wrap180(phis - phi0)) <= DEFAULT.rot_distinct_deg)
    full = ranges.register(sp.target, sp.current)
    k = [int(round(p / DEFAULT.rot_range_step_deg)) for p in phis]
    # the same scores and translations as the full search at those φ
    assert np.allclose(score, full[1][k]) and np.allclose(ds, full[2][k])


def test_a_nearby_pose_about_as_well_supported_widens_the_rotations_sigma():
    # A development room (82003, one side's light changed; tools/rotation_choice.py's rooms): the
    # features fix φ 4.8° off the truth on 7.5 consistent pairs, with the fit's own σ of 0.27° —
    # 18σ off. The pose the range profiles find 3.4° from it is fitted too and its evidence comes
    # within rot_margin: φ is known no better than the two agree, so σ_φ = √(0.27² + 3.4²) and
    # the truth lies within 2σ.
    # (the features' pose as fixed: the echoes' refinement of it, echo_refine_all, off — it moves
    # φ to 0.1° of the truth here)
    sp = changed.room_changed_pairs(82003, [1], "light", "evaluation")[0]
    tgt, cur = as_arrays(sp.target), as_arrays(sp.current)
    cfg = DEFAULT.replace(echo_refine_all=False)
    alone = rotation.estimate(tgt, cur, cfg.replace(rot_range_poses=0), sp.target, sp.current)
    rot = rotation.estimate(tgt, cur, cfg, sp.target, sp.current)
    assert alone.fixed and rot.fixed and rot.phi_deg == alone.phi_deg
    err = abs(wrap180(rot.phi_deg - sp.truth_rotation_deg))
    assert err > 3.0 * alone.sigma_deg  # without the check: confidently wrong
    near = rot.evidence["near_spread_deg"]
    assert 1.5 < near <= DEFAULT.rot_distinct_deg
    assert rot.sigma_deg == pytest.approx(math.hypot(alone.sigma_deg, near), rel=1e-9)
    assert err < 2.0 * rot.sigma_deg


def test_a_turn_fixed_on_few_pairs_takes_the_registrations_disagreement_into_its_sigma():
    # A development room (84009; tools/rotation_choice.py's rooms): φ fixed on 2.9 consistent pairs
    # (fewer than rot_few_pairs: 2·2.9 − 3 ≈ 3 degrees of freedom), 0.88° off the truth, four times
    # the fit's own σ. The registration's φ nearby (between grid steps by its parabola) is a second
    # reading, independent of the pairs; their distance joins σ_φ in quadrature, and the truth
    # lies within 2σ. With rot_few_pairs 0 no φ is "few", and the fit's σ stands alone. (The
    # echoes' registration, which would take this pose over, is off: tests/test_method_echofit.py.)
    sp = changed.room_changed_pairs(84009, [1], "all", "sparse")[0]
    tgt, cur = as_arrays(sp.target), as_arrays(sp.current)
    cfg = DEFAULT.replace(echo_min_inliers=0.0)
    rot = rotation.estimate(tgt, cur, cfg, sp.target, sp.current)
    assert rot.fixed and rot.support < DEFAULT.rot_few_pairs
    spread = rot.evidence["range_spread_deg"]
    reg = ranges.register(sp.target, sp.current)
    assert spread == pytest.approx(rotation._range_spread(reg, rot.phi_deg, DEFAULT), abs=1e-12)
    assert 0.0 < spread <= DEFAULT.rot_distinct_deg
    bare = rotation.estimate(tgt, cur, cfg.replace(rot_few_pairs=0.0), sp.target, sp.current)
    assert bare.fixed and bare.phi_deg == pytest.approx(rot.phi_deg, abs=1e-9)
    assert "range_spread_deg" not in bare.evidence
    assert rot.sigma_deg == pytest.approx(math.hypot(bare.sigma_deg, spread), rel=1e-9)
    err = abs(wrap180(rot.phi_deg - sp.truth_rotation_deg))
    assert err > 3.0 * bare.sigma_deg and err < 2.0 * rot.sigma_deg


def test_the_registrations_phi_lies_between_grid_steps_by_its_parabola():
    # scores 1, 3, 2 at φ = 8°, 10°, 12°: the parabola's vertex is 10 + ½·(1 − 2)/(1 − 6 + 2)·2
    # = 10.333°, so a fit at 10° is 1/3° from it; one at 13° (beyond the vertex) 2.667°
    phis = np.arange(180) * 2.0
    score = np.zeros(180)
    score[4:7] = (1.0, 3.0, 2.0)
    reg = (phis, score, np.zeros((180, 2)))
    assert rotation._range_spread(reg, 10.0, DEFAULT) == pytest.approx(1.0 / 3.0, abs=1e-12)
    assert rotation._range_spread(reg, 13.0, DEFAULT) == pytest.approx(13.0 - 10.0 - 1.0 / 3.0, abs=1e-12)
    # nothing of the registration within rot_distinct_deg of a φ: no second reading
    assert rotation._range_spread((phis[:10], score[:10], np.zeros((10, 2))), 90.0, DEFAULT) is None


@pytest.mark.parametrize("k", [0, 38])
def test_a_phis_best_translations_start_with_the_registrations_and_lie_apart(sparse_pairs, k):
    # The scan against itself rolled by k: at φ = k the best translation is none (the module
    # docstring), the registration's own; the next ones are the score's other local maxima, each
    # farther than the separation asked from every better one, at most as many as asked.
    scan = sparse_pairs[0].target
    cur = scenes.rolled_scan(scan, k)
    phis, _score, ds = ranges.register(scan, cur)
    at = int(round(k / (360.0 / len(phis)))) % len(phis)
    got = ranges.translations(scan, cur, [phis[at]], 4, 300.0)
    assert len(got) == 1
    first, *rest = got[0]
    assert np.all(first == ds[at]) and np.all(first == 0.0)
    assert 1 <= len(rest) <= 3
    kept = [first]
    for d in rest:
        assert all(math.hypot(*(d - e)) > 300.0 for e in kept)
        # within the registration's reach, on its grid
        assert math.hypot(*d) <= DEFAULT.match_vote_reach_mm
        assert np.all(np.mod(d, DEFAULT.rot_range_cell_mm) == 0.0)
        kept.append(d)


def test_no_range_profile_gives_no_translations(sparse_pairs):
    scan = sparse_pairs[0].target
    assert ranges.translations(Scan(features=scan.features), scan, [0.0], 3, 300.0) is None
