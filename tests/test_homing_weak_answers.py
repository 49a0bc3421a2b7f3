"""What the homing loop does with an answer too weak to drive the whole way on, near the place, and
with no answer at all: a short step on a weak answer of a place with few features
(``homing.weak_step``), arrival on fewer pairs when dead reckoning confirms it
(``homing.supports``' ``confirmed``), and where an exploratory move goes when nothing is answered
(``homing.middle_heading``); an answer the sonar's echoes fixed is carried by them
(``homing.echo_fixed``)."""

import dataclasses
import math

import numpy as np
import pytest

from omnihoming import homing
from omnihoming.method import echofit, rotation
from omnihoming.method.solve import Solution
from omnihoming.scanfile import Scan


def _answer(l_mm, used, sigma_l, sigma_alpha=None, n_target=7, heading=190.0, agreement=0.9,
            sigma_phi=2.0):
    unc = {"pairs_used": used, "agreement": agreement, "l_sigma_mm": sigma_l,
           "alpha_sigma_deg": sigma_alpha}
    return Solution(mode="robust", l_mm=l_mm, alpha_deg=None if heading is None else 10.0,
                    home_heading_deg=heading, answerable=True, reason=None, uncertainty=unc,
                    n_target=n_target, rotation=rotation.given(180.0, sigma_phi))


def test_a_weak_answer_needs_a_fifth_of_a_place_with_few_features():
    # max(WEAK_MIN_PAIRS = 3, ⌈0.2 n⌉): a sparse room's places of 6-15 features need 3 pairs;
    # from 16 features on ⌈0.2 n⌉ = 4 = MIN_PAIRS_USED, so a place with many features has no weak
    # answers (a move needs MIN_PAIRS_USED as ever); a place of unknown size none either
    assert [homing.weak_pairs(n) for n in (6, 7, 10, 11, 15, 16, 30, 0)] == [3, 3, 3, 3, 3, 4, 6, 4]


def test_a_weak_answer_is_driven_on_for_a_step_capped_by_its_sigma():
    # l = 500 mm, σ_l = 100 mm, σ_α = 10°: σ_v = √(100² + (500 · 0.17453)²) = 132.7 mm, so the
    # step is l − σ_v = 367.3 mm (more than l / 2 = 250 and NEAR_MM = 300)
    across = 500.0 * math.radians(10.0)
    assert homing.weak_step(_answer(500.0, 3, 100.0, 10.0)) == pytest.approx(500.0 - math.hypot(100.0, across))
    # far: l = 1500, σ_l = 150, σ_α = 5° (σ_v = 203.3 mm): l − σ_v = 1297 capped at WEAK_STEP_MAX_MM
    assert homing.weak_step(_answer(1500.0, 3, 150.0, 5.0)) == homing.WEAK_STEP_MAX_MM
    # a wide σ: l = 800, σ_l = 390, σ_α = 30° (σ_v = 563 mm): l − σ_v = 237 < l / 2: l / 2 = 400
    assert homing.weak_step(_answer(800.0, 3, 390.0, 30.0)) == pytest.approx(400.0)
    # near the place (l = 200 ≤ NEAR_MM): the whole way, whatever σ (l − σ_v = 110, l / 2 = 100)
    assert homing.weak_step(_answer(200.0, 3, 90.0)) == pytest.approx(200.0)


def test_what_is_not_a_weak_answer():
    assert homing.weak_step(_answer(500.0, 4, 50.0, 5.0)) is None      # supported: the whole way
    assert homing.weak_step(_answer(500.0, 2, 50.0, 5.0)) is None      # two pairs say little
    assert homing.weak_step(_answer(500.0, 3, 260.0, 5.0)) is None     # σ_l > l / 2
    assert homing.weak_step(_answer(500.0, 3, 50.0, 5.0, n_target=20)) is None  # 3 < ⌈0.2·20⌉
    assert homing.weak_step(_answer(60.0, 3, 50.0, heading=None)) is None       # no direction
    # a rotation fixed no better than 15° (WEAK_MAX_PHI_SIGMA_DEG is 10°); 10° itself is enough
    assert homing.weak_step(_answer(500.0, 3, 50.0, 5.0, sigma_phi=15.3)) is None
    assert homing.weak_step(_answer(500.0, 3, 50.0, 5.0, sigma_phi=10.0)) is not None
    assert homing.weak_step(Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                                     answerable=False, reason="no rotation",
                                     uncertainty={})) is None


def test_arrival_on_fewer_pairs_only_where_dead_reckoning_confirms_it():
    # a place of 30 features: arrival asks 8 pairs (ARRIVE_MIN_PAIRS); 5 pairs at 3 mm with a
    # 2 mm σ and agreement 0.9 do not arrive alone, but do when the answer agrees with where the
    # last move must have taken the robot (MIN_PAIRS_USED = 4 then)
    near = _answer(3.0, 5, 2.0, n_target=30)
    assert not homing.supports(near, arriving=True)[0]
    assert homing.supports(near, arriving=True, confirmed=True) == (True, None)
    assert not homing.supports(_answer(3.0, 3, 2.0, n_target=30), arriving=True, confirmed=True)[0]
    # σ_l: alone at most ARRIVE_MAX_L_SIGMA_MM (10), confirmed ARRIVE_CONFIRMED_MAX_L_SIGMA_MM (20)
    # — the sparse world's 18 mm answer with σ_l 15 mm and 4 pairs of 7, 13 mm from the place
    sparse = _answer(18.0, 4, 15.0, n_target=7)
    assert not homing.supports(sparse, arriving=True)[0]
    assert homing.supports(sparse, arriving=True, confirmed=True) == (True, None)
    assert not homing.supports(_answer(3.0, 5, 25.0, n_target=30), arriving=True, confirmed=True)[0]
    assert not homing.supports(_answer(3.0, 5, 2.0, n_target=30, agreement=0.4), arriving=True,
                               confirmed=True)[0]


def _scan(ranges):
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=360.0 / len(ranges),
                ranges_mm=list(ranges), max_mm=10000)


def test_with_no_answer_the_robot_explores_towards_the_middle_of_the_room():
    # 1 m all round but 3 m over 60°-120° (symmetric about 90°): the echoes' mean lies along 90°,
    # (61 × 2000 mm × mean cos over ±30° ≈ 0.955) / 360 = 324 mm away — more than the robot's radius
    ranges = [1000] * 360
    for k in range(60, 121):
        ranges[k] = 3000
    assert homing.middle_heading(_scan(ranges)) == pytest.approx(90.0, abs=1e-9)
    # the same opening towards 300°: the mean turns with it
    assert homing.middle_heading(_scan(ranges[-210:] + ranges[:-210])) == pytest.approx(300.0, abs=1e-9)
    # the same range all round: the robot is in the middle already; no echo at all: nothing said
    assert homing.middle_heading(_scan([1500] * 360)) is None
    assert homing.middle_heading(_scan([0] * 360)) is None


def _echo_answer(l_mm, sigma_l, used=3, agreement=0.0):
    ans = _answer(l_mm, used, sigma_l, 2.0, n_target=7, agreement=agreement)
    fit = echofit.EchoFit(phi_deg=180.0, d_mm=np.array([l_mm, 0.0]), cov=np.eye(3), inliers=0.8)
    ans.rotation = dataclasses.replace(rotation.given(180.0, 0.5), echo=fit)
    return ans


def test_an_answer_the_echoes_fixed_is_carried_by_them_not_by_its_pairs():
    # three feature pairs and no pairs' agreement: a move needs 4 pairs and arrival 4 and an agreement
    # of 0.6 — but where the sonar's echoes fixed the pose (method.echofit) at a place of few
    # features they carry the answer; the σ limits hold as for any answer: a move's σ_l ≤ l / 2,
    # arrival's ≤ 10 mm
    assert homing.echo_fixed(_echo_answer(600.0, 20.0))
    assert not homing.echo_fixed(_answer(600.0, 1, 20.0))
    assert homing.echo_carried(_echo_answer(600.0, 20.0))
    # not with fewer than ECHO_MIN_PAIRS = 3 feature pairs (a plain room's walls fit more than one
    # pose, and two pairs can agree with a wrong one), nor at a place of 16 features or more (the
    # view changed too much for the echoes)
    assert not homing.echo_carried(_echo_answer(600.0, 20.0, used=2))
    assert not homing.echo_carried(_echo_answer(600.0, 20.0, used=1))
    assert not homing.supports(_echo_answer(600.0, 20.0, used=0))[0]
    many = _echo_answer(600.0, 20.0, used=3)
    many.n_target = 16
    assert homing.echo_fixed(many) and not homing.echo_carried(many)
    assert not homing.supports(many)[0]
    assert homing.supports(_echo_answer(600.0, 20.0)) == (True, None)
    assert not homing.supports(_answer(600.0, 1, 20.0))[0]
    ok, why = homing.supports(_echo_answer(600.0, 320.0))
    assert not ok and why.startswith("the echoes leave a large residual")
    assert homing.supports(_echo_answer(8.0, 5.0), arriving=True) == (True, None)
    assert not homing.supports(_echo_answer(8.0, 15.0), arriving=True)[0]
    # not weak: supported or not on its σ, never a short step on its pair count
    assert homing.weak_step(_echo_answer(600.0, 20.0, used=3)) is None


def _features_answer(l_mm, used, laid, sigma_l=20.0):
    ans = _answer(l_mm, used, sigma_l, 1.0, n_target=7)
    if laid is not None:
        ans.rotation.evidence["echo_laid_at_answer"] = laid
    return ans


def test_a_far_features_answer_of_few_pairs_the_echoes_do_not_lay_is_not_driven_on():
    # FAR_FEW_PAIRS 8, FAR_MM 1000, FAR_MIN_LAID 0.2. The trials' case: 6 pairs, 1217 mm, the
    # echoes laid from its pose 15 % -> doubtful (a move needs only 4 pairs and σ_l ≤ l / 2)
    assert (homing.FAR_FEW_PAIRS, homing.FAR_MM, homing.FAR_MIN_LAID) == (8, 1000.0, 0.2)
    ok, why = homing.supports(_features_answer(1217.0, 6, 0.15))
    assert not ok and "15 %" in why and "6 matched pair(s)" in why and "1217 mm" in why
    # each bound on its own side: 20 % laid, 9 pairs, 999 mm, or no share measured -> supported
    assert homing.supports(_features_answer(1217.0, 6, 0.2)) == (True, None)
    assert homing.supports(_features_answer(1217.0, 9, 0.15)) == (True, None)
    assert homing.supports(_features_answer(999.0, 6, 0.15)) == (True, None)
    assert homing.supports(_features_answer(1217.0, 6, None)) == (True, None)
    # an answer the echoes fixed is laid by them by definition: the floor is not its
    echoes = _echo_answer(1217.0, 20.0)
    echoes.rotation.evidence["echo_laid_at_answer"] = 0.1
    assert homing.far_unlaid(echoes) is None and homing.supports(echoes) == (True, None)
    # nor a weak step: 3 pairs 1245 mm out laying 17 % (the trials' other wrong one, 324 mm off);
    # laying 30 % it is one: σ_v = √(20² + (1245 · 0.01745)²) = 29.5 mm, l − σ_v = 1215 mm,
    # capped at WEAK_STEP_MAX_MM
    assert homing.weak_step(_features_answer(1245.0, 3, 0.17)) is None
    assert homing.weak_step(_features_answer(1245.0, 3, 0.3)) == homing.WEAK_STEP_MAX_MM
