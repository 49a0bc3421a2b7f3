"""Two rules of the homing loop that save scans: the last move arrived on by dead reckoning
(``homing.final_move``: a strong answer a few cm from the place is driven the whole way, and the
loop arrives without another scan when the position after the move is known within the
tolerance), and an answer the echoes fixed on a single feature pair, remembered across an
exploratory move and taken when a later scan's own answer names the same pose
(``homing.tentative``, ``homing.confirms``); and where the loop explores with no answer (the
moved answer's home, ``Guess.home``, rounded where not free; the echoes' best pose's home)."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import RecordingMover
from omnihoming import homing
from omnihoming.method import echofit, rotation
from omnihoming.method.config import DEFAULT as DEFAULT_CONFIG
from omnihoming.method.solve import Solution


def _answer(l_mm, used, sigma_l, sigma_alpha, n_target=7, alpha=10.0, heading=10.0,
            agreement=0.9, phi=180.0, sigma_phi=1.0):
    unc = {"pairs_used": used, "agreement": agreement, "l_sigma_mm": sigma_l,
           "alpha_sigma_deg": sigma_alpha}
    return Solution(mode="robust", l_mm=l_mm, alpha_deg=alpha, home_heading_deg=heading,
                    answerable=True, reason=None, uncertainty=unc, n_target=n_target,
                    rotation=rotation.given(phi, sigma_phi))


def _after_sigma(l_mm, sigma_l, sigma_alpha, sigma_phi):
    """√trace of the position's covariance after driving l (``Guess.moved``), by hand: the answer's
    σ_l along and l·σ_α across (the direction home is along the answer's α, so the move runs
    along the same line); the move's DR_DISTANCE_SIGMA_FRAC·l along and l·(turn ⊕ drift ⊕ σ_φ)
    across."""
    across_answer = l_mm * math.radians(sigma_alpha)
    s_turn = math.hypot(homing.DR_TURN_SIGMA_DEG, homing.DR_DRIFT_SIGMA_DEG_PER_M * l_mm / 1000.0)
    across_move = l_mm * math.radians(math.hypot(s_turn, sigma_phi))
    along_move = homing.DR_DISTANCE_SIGMA_FRAC * l_mm
    return math.sqrt(sigma_l ** 2 + across_answer ** 2 + across_move ** 2 + along_move ** 2)


def test_a_strong_answer_near_the_place_is_driven_the_whole_way_and_arrived_on():
    # 45 mm away, σ_l 4.3 mm, σ_α 5.9° (the sparse room's answer one scan before arriving, in the
    # trials), 4 pairs of a 7-feature place, agreeing with dead reckoning (home α + 180° − φ =
    # 10° in its frame): √trace after the move = √(4.3² + 4.63² + 4.01² + 2.7²) = 7.96 mm (the
    # move's across: 45 mm × (5.003° ⊕ 1°) = 45 × 5.10°), and 2 × 7.96 ≤ 20 mm: the last move
    sol = _answer(45.0, 4, 4.3, 5.9)
    s = _after_sigma(45.0, 4.3, 5.9, 1.0)
    assert s == pytest.approx(7.96, abs=0.005)
    assert homing.FINAL_SIGMAS * s <= 20.0
    assert homing.final_move(sol, "agrees", 20.0) == pytest.approx(45.0)
    # with a tolerance of 15 mm 2 × 7.9 is too much: a scan first, as before
    assert homing.final_move(sol, "agrees", 15.0) is None


def test_what_is_not_a_last_move():
    # without dead reckoning's word a 7-feature place's arrival asks ⌈0.5·7⌉ = 4 pairs and σ_l
    # ≤ 10 mm: 4 pairs at σ_l 4.3 pass; 15 mm σ_l needs dead reckoning's agreement (≤ 20 mm)
    assert homing.final_move(_answer(45.0, 4, 4.3, 5.9), None, 20.0) is not None
    assert homing.final_move(_answer(45.0, 4, 15.0, 1.0), None, 20.0) is None
    # a place of 30 features: arrival alone asks 8 pairs, 5 are enough only with agreement
    assert homing.final_move(_answer(45.0, 5, 2.0, 2.0, n_target=30), None, 20.0) is None
    assert homing.final_move(_answer(45.0, 5, 2.0, 2.0, n_target=30), "agrees", 20.0) is not None
    # too few pairs for a move; farther than FINAL_MAX_MM (100 mm); within the tolerance already
    # (that arrives without a move); no direction
    assert homing.final_move(_answer(45.0, 3, 4.0, 2.0), "agrees", 20.0) is None
    assert homing.final_move(_answer(120.0, 10, 2.0, 0.5, n_target=30), "agrees", 20.0) is None
    assert homing.final_move(_answer(15.0, 10, 2.0, 0.5, n_target=30), "agrees", 20.0) is None
    assert homing.final_move(_answer(45.0, 10, 2.0, None, heading=None, alpha=None,
                                     n_target=30), "agrees", 20.0) is None
    # 95 mm at σ_α 6°: across 9.95 mm, the move's 8.48 across and 5.7 along, σ_l 4: √trace 14.8
    assert homing.FINAL_SIGMAS * _after_sigma(95.0, 4.0, 6.0, 1.0) > 20.0
    assert homing.final_move(_answer(95.0, 10, 4.0, 6.0, n_target=30), "agrees", 20.0) is None
    # the same at σ_α 1°: √trace = √(4² + 1.66² + 8.5² + 5.7²) = 11.1 mm: 2 × 11.1 > 20 still
    assert homing.final_move(_answer(95.0, 10, 4.0, 1.0, n_target=30), "agrees", 20.0) is None
    # 60 mm at σ_α 1°: √trace = √(4² + 1.05² + 5.35² + 3.6²) = 7.65 mm: the last move
    assert homing.FINAL_SIGMAS * _after_sigma(60.0, 4.0, 1.0, 1.0) <= 20.0
    assert homing.final_move(_answer(60.0, 10, 4.0, 1.0, n_target=30), "agrees", 20.0) == 60.0


def _echo_answer(l_mm, alpha, phi, used=1, sigma_l=5.0, sigma_alpha=0.5, n_target=7):
    ans = _answer(l_mm, used, sigma_l, sigma_alpha, n_target=n_target, alpha=alpha,
                  heading=(alpha + 180.0 - phi) % 360.0, agreement=0.0, phi=phi, sigma_phi=0.5)
    x, y = l_mm * math.cos(math.radians(alpha)), l_mm * math.sin(math.radians(alpha))
    fit = echofit.EchoFit(phi_deg=phi, d_mm=np.array([x, y]), cov=np.eye(3), inliers=0.7)
    ans.rotation = dataclasses.replace(rotation.given(phi, 0.5), echo=fit)
    return ans


def test_an_echoes_answer_on_one_pair_is_remembered_not_driven_on():
    one = _echo_answer(1500.0, 110.0, 300.0)
    assert not homing.supports(one)[0]       # ECHO_MIN_PAIRS = 3: not carried
    g = homing.tentative(one)
    assert g is not None and (g.x_mm, g.y_mm) == pytest.approx(
        (1500.0 * math.cos(math.radians(110.0)), 1500.0 * math.sin(math.radians(110.0))))
    # remembered with no feature pair too (TENTATIVE_MIN_PAIRS = 0), the pairs kept with it; not
    # with three (carried: driven on), nor a features' answer, nor at a place of 16 features or
    # more, nor with σ_l over half the distance
    assert g.pairs == 1.0 and homing.tentative(_echo_answer(1500.0, 110.0, 300.0, used=0)).pairs == 0.0
    # two pairs are below ECHO_MIN_PAIRS = 3 too: remembered, not driven on; three are carried
    assert not homing.supports(_echo_answer(1500.0, 110.0, 300.0, used=2))[0]
    assert homing.tentative(_echo_answer(1500.0, 110.0, 300.0, used=2)).pairs == 2.0
    assert homing.tentative(_echo_answer(1500.0, 110.0, 300.0, used=3)) is None
    assert homing.tentative(_answer(1500.0, 1, 5.0, 0.5)) is None
    assert homing.tentative(_echo_answer(1500.0, 110.0, 300.0, n_target=16)) is None
    assert homing.tentative(_echo_answer(1500.0, 110.0, 300.0, sigma_l=800.0)) is None


def test_a_later_scan_that_names_the_same_pose_confirms_it():
    # remembered: the robot 1500 mm from the place at α = 110°, turned φ = 300°; it explored
    # 500 mm towards its home direction (α + 180° − φ = 350° in its frame, i.e. 290° in the
    # target's: straight at the place) and turned by turn_for(350°) = −10°: now 1000 mm out at
    # 110°, φ = 290°
    first = _echo_answer(1500.0, 110.0, 300.0)
    moved = homing.tentative(first).moved(first.home_heading_deg, 500.0)
    assert math.hypot(moved.x_mm, moved.y_mm) == pytest.approx(1000.0)
    assert moved.phi_deg == pytest.approx(290.0)
    # the next scan's own answer: 1010 mm at 111°, φ 291°, one pair — the same pose
    same = _echo_answer(1010.0, 111.0, 291.0)
    assert homing.confirms([moved], same)
    sol, arriving, ok, why, check = homing.choose_answer(None, None, same, None, "robust", 20.0,
                                                         [moved])
    assert (sol, ok, why, check) == (same, True, None, "confirms") and not arriving
    # a quarter turn away (φ 20°) or 400 mm away: another pose, not confirmed — the loop explores
    assert not homing.confirms([moved], _echo_answer(1010.0, 111.0, 21.0))
    assert not homing.confirms([moved], _echo_answer(1400.0, 110.0, 290.0))
    assert homing.choose_answer(None, None, _echo_answer(1400.0, 110.0, 290.0), None, "robust",
                                20.0, [moved])[2:] == (False, homing.supports(same)[1], None)
    # nothing remembered: as before
    assert not homing.confirms([], same)
    # a scan from (nearly) where the remembered answer was made is no second reading: an
    # exploratory move stopped by a bump after 60 mm (< CONFIRM_MIN_TRAVEL_MM = 100) confirms
    # nothing, whatever it says
    bumped = homing.tentative(first).moved(first.home_heading_deg, 60.0)
    assert bumped.travelled_mm == 60.0 and moved.travelled_mm == 500.0
    assert not homing.confirms([bumped], _echo_answer(1440.0, 110.0, 290.0))
    assert homing.confirms([bumped.moved(0.0, 100.0)], _echo_answer(1340.0, 110.0, 290.0))


def test_an_answer_with_no_feature_pair_confirms_or_is_confirmed_by_one_with_a_pair_only():
    # the same poses as above (1500 mm at 110°, φ 300°; 500 mm towards home; then 1010 mm at
    # 111°, φ 291°): one of the two on CONFIRM_MIN_PAIRS = 1 feature pair or more confirms; two
    # with none — a plain room's walls fit more than one pose, and a wrong pose moves as the truth
    # does — do not
    def remembered(used):
        first = _echo_answer(1500.0, 110.0, 300.0, used=used)
        return [homing.tentative(first).moved(first.home_heading_deg, 500.0)]
    assert homing.confirms(remembered(0), _echo_answer(1010.0, 111.0, 291.0, used=1))
    assert homing.confirms(remembered(1), _echo_answer(1010.0, 111.0, 291.0, used=0))
    assert not homing.confirms(remembered(0), _echo_answer(1010.0, 111.0, 291.0, used=0))
    # the pairs ride along with the moves (a Guess moved keeps the answer's)
    assert remembered(1)[0].pairs == 1.0 and remembered(1)[0].moved(0.0, 200.0).pairs == 1.0


def test_where_an_answer_driven_on_predicts_an_echoes_answer_on_one_pair_carries_it():
    # ECHO_MIN_PAIRS = 3 alone; ECHO_CONFIRMED_MIN_PAIRS = 1 where dead reckoning confirms it
    # (two readings: the answer driven on, moved, and the echoes'); none without a feature pair
    one = _echo_answer(600.0, 110.0, 300.0, used=1, sigma_l=20.0)
    assert not homing.echo_carried(one) and homing.echo_carried(one, confirmed=True)
    assert not homing.supports(one)[0]
    assert homing.supports(one, confirmed=True) == (True, None)
    assert not homing.supports(_echo_answer(600.0, 110.0, 300.0, used=0), confirmed=True)[0]
    # but no arrival on it: that asks ECHO_CONFIRMED_ARRIVE_MIN_PAIRS = ECHO_MIN_PAIRS = 3 pairs
    # (σ_l ≤ ARRIVE_CONFIRMED_MAX_L_SIGMA_MM = 20 mm), as an echoes' answer alone.
    # go's final check of 2026-12-25 (seed 811, world seed 297010) had two arrivals on such answers
    # of 1 pair, 4 and 9 mm said, 1958 mm from the place (a plain room's wrong pose, confirmed
    # across a move and agreeing with dead reckoning); asked 2 pairs, they arrived a scan later on
    # 2-pair answers, as far off
    assert homing.ECHO_CONFIRMED_ARRIVE_MIN_PAIRS == homing.ECHO_MIN_PAIRS == 3
    near = _echo_answer(7.0, 110.0, 300.0, used=1, sigma_l=4.0)
    assert not homing.supports(near, arriving=True)[0]
    assert not homing.supports(near, arriving=True, confirmed=True)[0]
    assert homing.echo_carried(near, confirmed=True) and not homing.echo_carried(near, True, True)
    assert not homing.supports(_echo_answer(7.0, 110.0, 300.0, used=2, sigma_l=4.0), True, True)[0]
    three = _echo_answer(7.0, 110.0, 300.0, used=3, sigma_l=4.0)
    assert homing.supports(three, arriving=True, confirmed=True) == (True, None)


def test_an_echoes_answer_read_alike_by_the_light_arrives_on_one_pair_where_dead_reckoning_agrees():
    # the method let it stand near the place on few pairs for its light (``rotation._near_pairs``
    # kept ``echo_near_light``, 0.75 asked): with dead reckoning agreeing it arrives on the
    # ECHO_CONFIRMED_MIN_PAIRS (1) it moves on. The right answers of 1-2 pairs at the place in go's
    # trials (sparse-297027-all, seed 821, world seed 297020) read 0.90-1.00; the half turn from
    # the place's reflection in sparse-297015-light (seed 811) 0.45-0.64, refused by the method
    bar = DEFAULT_CONFIG.echo_near_light
    assert bar == 0.75

    def near(used, light):
        ans = _echo_answer(7.0, 110.0, 300.0, used=used, sigma_l=4.0)
        if light is not None:
            ans.rotation.evidence["echo_near_light"] = light
        return ans
    assert homing.read_alike(near(1, 0.95)) and homing.read_alike(near(1, bar))
    assert not homing.read_alike(near(1, 0.74)) and not homing.read_alike(near(1, None))
    assert homing.supports(near(1, 0.95), arriving=True, confirmed=True) == (True, None)
    assert homing.supports(near(2, 0.95), arriving=True, confirmed=True) == (True, None)
    # not alone (dead reckoning must agree), nor on no pair, nor where the light was not read
    # (the solve with dead reckoning's φ as a prior: the method does not check it) or read apart
    assert not homing.supports(near(1, 0.95), arriving=True)[0]
    assert not homing.supports(near(0, 0.95), arriving=True, confirmed=True)[0]
    assert not homing.supports(near(2, None), arriving=True, confirmed=True)[0]
    assert not homing.supports(near(2, 0.6), arriving=True, confirmed=True)[0]


def test_at_a_sparse_places_changed_room_the_method_reads_the_answer_alike_and_it_may_arrive():
    # sparse room 297027 with everything changed (a world of go's changed trials,
    # ``tools/go_trials.py --world-seed 297020``; seed 821's four runs there stopped at the place
    # on 1-2 pairs before ``read_alike``): 11 mm from the place the echoes' own pose stands on
    # 2.0 feature pairs because the line sensors read it alike (0.97 here); it arrives only
    # where dead reckoning agrees
    from omnihoming.evaluation.changes import changed_world
    from omnihoming.evaluation.scenes import scan_at
    from omnihoming.evaluation.worlds import random_scene
    from omnihoming.fw import world as world_mod
    from omnihoming.method.solve import solve

    d, pairs = random_scene(297027, n_pairs=1, rooms="sparse")
    place = pairs[0][0]
    d["places"] = {"target": list(place)}
    changed, _ = changed_world(d, "all", 297027, keep_clear=[place])
    t = scan_at(world_mod.World.from_dict(d), place, noise_seed=1)
    c = scan_at(world_mod.World.from_dict(changed), (place[0], place[1] + 12), noise_seed=5,
                heading_deg=120.0)
    sol = solve(t, c, "robust", details=False)
    assert sol.answerable and homing.echo_fixed(sol) and abs(sol.l_mm - 12.0) < 5.0
    assert sol.uncertainty["pairs_used"] == 2 and len(t.features) < 16
    assert sol.rotation.evidence["echo_near_light"] >= DEFAULT_CONFIG.echo_near_light
    assert homing.read_alike(sol)
    assert homing.supports(sol, arriving=True, confirmed=True) == (True, None)
    assert not homing.supports(sol, arriving=True)[0]


def _sparse_scans(room, kind, at, heading_deg, home=None):
    """The place's scan of generated sparse ``room`` and one ``at`` (x, y) in the room changed by
    ``kind`` (None: as it is; ``home``: the room's dict, to change it first)."""
    from omnihoming.evaluation.changes import changed_world
    from omnihoming.evaluation.scenes import scan_at
    from omnihoming.evaluation.worlds import random_scene
    from omnihoming.fw import world as world_mod

    d, pairs = random_scene(room, n_pairs=1, rooms="sparse")
    place = pairs[0][0]
    d["places"] = {"target": list(place)}
    if home is not None:
        d = home(d)
    there = d if kind is None else changed_world(d, kind, room, keep_clear=[place])[0]
    t = scan_at(world_mod.World.from_dict(d), place, noise_seed=1)
    c = scan_at(world_mod.World.from_dict(there), at(place, d), noise_seed=5,
                heading_deg=heading_deg)
    return t, c


def test_where_the_line_sensors_read_the_place_alike_an_answer_on_no_pair_arrives_with_dead_reckoning():
    # sparse room 297143 with its furniture moved (go's trials, ``tools/go_misses.py capture
    # --seed 1421 --world-seed 297140``: its four runs drove to 6-16 mm from the place on answers
    # dead reckoning confirmed, then spent their scans there, the echoes' answers on no pair):
    # 14 mm from the place the echoes' own pose stands on no feature pair (the boxes moved), σ_l
    # 2.7 mm, and the line sensors read it alike to 0.9999 (ARRIVE_ALIKE_LIGHT 0.998 asked)
    from omnihoming.method.solve import solve

    t, c = _sparse_scans(297143, "furniture", lambda p, d: (p[0], p[1] + 14), 120.0)
    sol = solve(t, c, "robust", details=False)
    assert sol.answerable and homing.echo_fixed(sol) and abs(sol.l_mm - 14.0) < 5.0
    assert sol.uncertainty["pairs_used"] == 0 and sol.uncertainty["l_sigma_mm"] < 5.0
    # the rules before: no arrival on no pair, confirmed or not
    assert not homing.supports(sol, arriving=True, confirmed=True)[0]
    assert homing.alike_arrival(t, c, sol)
    here = homing.Guess.of(sol)
    got = homing.choose_answer(t, c, sol, here, "robust", 20.0)
    assert got[1:] == (True, True, None, "agrees")
    # not alone (no dead reckoning), nor where dead reckoning puts the robot elsewhere
    assert homing.choose_answer(t, c, sol, None, "robust", 20.0)[1:3] == (True, False)
    away = dataclasses.replace(here, x_mm=here.x_mm + 300.0)
    assert homing.choose_answer(t, c, sol, away, "robust", 20.0)[2] is False


def test_a_half_turn_read_alike_by_the_light_does_not_arrive_on_no_pair():
    # sparse room 297015 (rectangle, its two boxes at about each other's reflection through the
    # room's middle), its walls' and boxes' albedos made point-symmetric, so that the light does
    # not tell the place from its reflection turned half a turn: the robot stands at the
    # reflection, facing the other way. The echoes' answer is the half turn, a few mm from the
    # place it says (1.9 m off), on 3 feature pairs, and the line sensors read it alike to 0.98
    # — under ARRIVE_ALIKE_LIGHT (the place itself reads 0.9996-1.0000 in go's trials)
    from omnihoming.method.solve import solve

    def symmetric(d):
        for k, w in enumerate(d["walls"]):
            w["albedo"] = (0.47, 0.673)[k % 2]
        for b in d["boxes"]:
            b["albedo"] = 0.8
        return d

    def reflection(place, d):
        middle = np.mean([w["from"] for w in d["walls"]], axis=0)
        return tuple(2.0 * middle - np.asarray(place))

    t, c = _sparse_scans(297015, None, reflection, 180.0, home=symmetric)
    sol = solve(t, c, "robust", details=False)
    assert sol.answerable and homing.echo_fixed(sol) and sol.l_mm < 20.0
    assert abs(sol.rotation_deg - 180.0) > 170.0  # the half turn: the truth is 180 deg
    assert sol.rotation.translation_mm is not None
    light = rotation.light_at(t, c, sol.rotation.phi_deg, sol.rotation.translation_mm,
                              DEFAULT_CONFIG)
    assert 0.95 < light < homing.ARRIVE_ALIKE_LIGHT
    assert not homing.alike_arrival(t, c, sol)


def test_a_pair_counts_for_a_confirmation_only_where_it_is_consistent_with_the_echoes_pose():
    # the same poses again, each answer with one pair used by the solve at its φ. Where the
    # estimate counted the feature pairs consistent with the echoes' pose itself
    # (``echo_feature_pairs``) those are what corroborate it (``corroborating_pairs``): none in
    # either scan — a room's quarter turn, say, whose pose moves as the truth does — does not
    # confirm (go's trials, seed 171: 2.56 m off, driven on before this rule); 1.9 in one does
    def answer(l_mm, alpha, phi, consistent):
        ans = _echo_answer(l_mm, alpha, phi, used=1)
        ans.rotation.evidence["echo_feature_pairs"] = consistent
        return ans

    def remembered(consistent):
        first = answer(1500.0, 110.0, 300.0, consistent)
        return [homing.tentative(first).moved(first.home_heading_deg, 500.0)]
    assert homing.corroborating_pairs(answer(1010.0, 111.0, 291.0, 0.0)) == 0.0
    assert homing.corroborating_pairs(_echo_answer(1010.0, 111.0, 291.0, used=1)) == 1.0  # not counted
    assert not homing.confirms(remembered(0.0), answer(1010.0, 111.0, 291.0, 0.0))
    assert homing.confirms(remembered(1.9), answer(1010.0, 111.0, 291.0, 0.0))
    assert homing.confirms(remembered(0.0), answer(1010.0, 111.0, 291.0, 1.9))
    assert not homing.confirms(remembered(0.0), answer(1010.0, 111.0, 291.0, 0.9))  # under 1
    # an answer the echoes followed from a features' pose (``echo_followed_from_deg``): the pairs
    # counted at the echoes' own best pose are another pose's; its own pairs used count
    followed = answer(1010.0, 111.0, 291.0, 0.0)
    followed.rotation.evidence["echo_followed_from_deg"] = 290.0
    assert homing.corroborating_pairs(followed) == 1.0


def test_near_the_place_a_confirmed_move_may_have_a_confirmed_arrivals_sigma():
    # 21.7 mm away (just over a 20 mm tolerance) with 7 pairs and σ_l 16.4 mm (the trials' sparse
    # room): a move asks σ_l ≤ l / 2 = 10.8 mm; agreeing with dead reckoning, at most
    # max(l / 2, ARRIVE_CONFIRMED_MAX_L_SIGMA_MM = 20 mm)
    sol = _answer(21.7, 7, 16.4, 30.0)
    assert not homing.supports(sol)[0]
    assert homing.supports(sol, confirmed=True) == (True, None)
    assert not homing.supports(_answer(21.7, 7, 21.0, 30.0), confirmed=True)[0]
    # far from the place half the distance is the larger: 600 mm, σ_l 290 passes, 310 does not
    assert homing.supports(_answer(600.0, 7, 290.0, 5.0), confirmed=True)[0]
    assert not homing.supports(_answer(600.0, 7, 310.0, 5.0), confirmed=True)[0]


def test_with_no_answer_the_loop_explores_towards_home_under_the_echoes_best_pose(monkeypatch):
    # the echoes' best pose: the robot at C − T = (1000, 500) mm from the place in the target's
    # frame, turned φ = 90°: home lies along −(C − T), at atan2(−500, −1000) = 206.57° in the
    # target's frame, 206.57° − 90° = 116.57° in the scan's
    fit = echofit.EchoFit(phi_deg=90.0, d_mm=np.array([1000.0, 500.0]), cov=np.eye(3), inliers=0.3)
    other = echofit.EchoFit(phi_deg=270.0, d_mm=np.array([-1000.0, 0.0]), cov=np.eye(3), inliers=0.2)
    monkeypatch.setattr(rotation, "echo_poses", lambda target, current: [fit, other])
    want = math.degrees(math.atan2(-500.0, -1000.0)) % 360.0 - 90.0
    assert want == pytest.approx(116.565, abs=1e-3)
    assert homing.echo_heading(None, None) == pytest.approx(want)
    monkeypatch.setattr(rotation, "echo_poses", lambda target, current: [])
    assert homing.echo_heading(None, None) is None


def test_an_exploratory_move_goes_half_the_way_a_doubtful_answer_says_at_least_300_mm():
    none = Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                    answerable=False, reason="no rotation", uncertainty={})
    assert homing.explore_distance(none) == homing.EXPLORE_MM == 700.0
    assert homing.explore_distance(none, 300.0) == 300.0
    # 2000 mm: half is 1000, the move's 700; 900 mm: 450; 500 mm: EXPLORE_MIN_MM (300), not 250;
    # within NEAR_MM of the place NEAR_EXPLORE_MM (120: past the 100 mm a confirmation asks)
    assert homing.explore_distance(_answer(2000.0, 1, 5.0, 0.5)) == 700.0
    assert homing.explore_distance(_answer(900.0, 1, 5.0, 0.5)) == 450.0
    assert homing.explore_distance(_answer(500.0, 1, 5.0, 0.5)) == homing.EXPLORE_MIN_MM == 300.0
    # a shorter --explore-mm caps it: 200 mm on a 900 mm answer
    assert homing.explore_distance(_answer(900.0, 1, 5.0, 0.5), 200.0) == 200.0
    assert homing.explore_distance(_answer(250.0, 1, 5.0, 0.5)) == homing.NEAR_EXPLORE_MM == 120.0
    # 20 mm past CONFIRM_MIN_TRAVEL_MM: 5.6 σ of the virtual robot's 3 % distance error (3.6 mm)
    assert (homing.NEAR_EXPLORE_MM - homing.CONFIRM_MIN_TRAVEL_MM) / (0.03 * homing.NEAR_EXPLORE_MM) \
        == pytest.approx(5.56, abs=0.01)
    assert homing.explore_distance(_answer(250.0, 1, 5.0, 0.5), 80.0) == 80.0


def test_the_echoes_poses_of_a_real_pair_and_the_way_home_under_the_best():
    # a development sparse room (rooms 84000 onwards, never the evaluation's; tests/
    # test_method_echofit.py's first pair): no feature pair fixes a rotation, the echoes do. Their
    # poses (rotation.echo_poses) come most points laid first, each distinct from the others; the
    # best is the truth's (φ within 1°, C − T within 30 mm), so echo_heading points home
    from omnihoming.evaluation import changed
    from omnihoming.method.geometry import polar_to_xy, wrap180
    from omnihoming.report import scan_truth

    sp = changed.room_changed_pairs(84000, [3], "all", "sparse")[0]
    poses = rotation.echo_poses(sp.target, sp.current)
    assert poses
    assert [p.inliers for p in poses] == sorted((p.inliers for p in poses), reverse=True)
    assert all(echofit.distinct(a, b) for i, a in enumerate(poses) for b in poses[i + 1:])
    l_true, a_true = scan_truth(sp.target, sp.current)  # C − T in the target's frame
    assert abs(wrap180(poses[0].phi_deg - sp.truth_rotation_deg)) < 1.0
    assert math.dist(poses[0].d_mm, polar_to_xy(l_true, a_true)) < 30.0
    # the true way home in the current scan's frame: the world bearing to the place less the
    # current scanner's heading
    (tx, ty, _), (cx, cy, ch) = sp.target.true_pose(), sp.current.true_pose()
    true_home = math.degrees(math.atan2(ty - cy, tx - cx)) - ch
    assert abs(wrap180(homing.echo_heading(sp.target, sp.current) - true_home)) < 2.0
    # no range profile: no pose
    bare = dataclasses.replace(sp.current, ranges_mm=None)
    assert rotation.echo_poses(sp.target, bare) == []


def test_with_no_answer_after_a_move_driven_on_the_loop_explores_where_that_answer_says_home_is():
    # the answer driven on last, moved since (``Guess``): the robot at (1000, 0) mm from the place
    # in the target's frame, turned φ = 90°: home along −(x, y), 180° in the target's frame, 90° in
    # the scan's; half the 1000 mm it says (explore_distance's rule for a doubtful answer)
    g = homing.Guess(90.0, 1.0, 1000.0, 0.0, (100.0, 0.0, 100.0))
    assert g.home() == pytest.approx((90.0, 500.0))
    assert g.home(400.0) == pytest.approx((90.0, 400.0))          # never more than --explore-mm
    # (−150, −150): 212 mm out, within NEAR_MM: NEAR_EXPLORE_MM; home at 45° − 90° = 315°
    assert homing.Guess(90.0, 1.0, -150.0, -150.0, (100.0, 0.0, 100.0)).home() == pytest.approx(
        (315.0, homing.NEAR_EXPLORE_MM))


def test_the_way_home_under_the_echoes_best_pose_reuses_the_estimates_fits():
    # a development sparse room's pair (rooms 84000 onwards) whose features fix no pose: the
    # estimate laid the registration's poses by the echoes already (Rotation.range_poses); they
    # are the very fits rotation.echo_poses makes again — the same floats, in the same order —, so
    # echo_heading gives the same way from either
    from omnihoming.evaluation import changed
    from omnihoming.method.solve import solve

    sp = changed.room_changed_pairs(84000, [3], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, mode="robust", details=False)
    kept = sol.rotation.range_poses
    again = rotation.echo_poses(sp.target, sp.current)
    assert kept and [(p.phi_deg, list(p.d_mm), p.inliers) for p in kept] == [
        (p.phi_deg, list(p.d_mm), p.inliers) for p in again]
    assert homing.echo_heading(sp.target, sp.current, sol) == homing.echo_heading(sp.target, sp.current)


def _room(ranges):
    from omnihoming.scanfile import Scan
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=list(ranges),
                max_mm=10000)


def _run_after_a_cut_drive(monkeypatch, second_scan, first_share=0.4):
    """The loop's first scan answers 1000 mm at α = 0° turned φ = 0° (8 pairs, σ_l 5 mm): home at
    α + 180° − φ = 180° in its frame; the drive there stops after 400 mm. The second scan
    (``second_scan``) gives no answer. → the mover's moves and the run. The solves, the scans and
    the move are stand-ins (no real pair gives an answer and then none on demand, nor a drive cut
    short): what is tested is the loop's branch, with expectations derived by hand."""
    first = _answer(1000.0, 8, 5.0, 0.5, n_target=30, alpha=0.0, heading=180.0, phi=0.0)
    none = Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                    answerable=False, reason="no rotation", uncertainty={})
    monkeypatch.setattr(homing, "take_scan", lambda dev, raw=True: [second_scan])
    monkeypatch.setattr(homing, "solve", lambda *a, **k: first if a[1] is not second_scan else none)
    monkeypatch.setattr(homing, "estimate_rotation", lambda *a, **k: None)
    dev = type("Dev", (), {"info": {"board": "none"}})()
    mover = RecordingMover(first_share=first_share)
    run = homing.home_to(dev, "home", _room([3000] * 360), mover, max_steps=3,
                         first_scan=_room([3000] * 360))
    return mover.moves, run


def test_with_no_answer_the_loop_explores_where_dead_reckoning_says_home_is(monkeypatch):
    # after the cut drive the answer, moved by it (Guess.moved), puts the robot 1000 − 400 =
    # 600 mm out, turned by turn_for(180°) = 180°: home straight ahead (0°), and the exploratory
    # move half of the 600 mm (300 mm, EXPLORE_MIN_MM)
    moves, run = _run_after_a_cut_drive(monkeypatch, _room([3000] * 360))
    assert moves[0] == (180.0, 1000.0)
    assert moves[1] == pytest.approx((0.0, 300.0), abs=1e-6)
    assert run.steps[1].explore and run.steps[1].explore_towards == "dead reckoning"


def test_with_no_answer_near_the_place_dead_reckoning_is_explored_to_not_past(monkeypatch):
    # the drive there stops after 940 mm of the 1000: the answer, moved by it, puts the robot
    # 60 mm out, home straight ahead. Dead reckoning carries that answer across the next move too
    # (the next scan is checked against it), so the move goes the 60 mm it says, not the
    # NEAR_EXPLORE_MM (120 mm) a move on an answer not driven on takes: go's trials (seed 921, world
    # seed 296330: sparse-296337-all, trial 49; main at 9a1a15f) explored 121 mm where dead
    # reckoning said 57 mm, and later 119 mm from 5 mm out, ending 114 mm from the place
    moves, run = _run_after_a_cut_drive(monkeypatch, _room([3000] * 360), first_share=0.94)
    assert moves[0] == (180.0, 1000.0)
    assert moves[1] == pytest.approx((0.0, 60.0), abs=1e-6)
    assert run.steps[1].explore_towards == "dead reckoning"
    # Guess.home itself: guided, as far as it says within NEAR_EXPLORE_MM; beyond it, or not
    # guided (an earlier doubtful answer's way), as before
    g = homing.Guess(90.0, 1.0, -30.0, -40.0, (100.0, 0.0, 100.0))
    assert g.home(guided=True)[1] == pytest.approx(50.0)
    assert g.home()[1] == homing.NEAR_EXPLORE_MM
    far = homing.Guess(90.0, 1.0, 1000.0, 0.0, (100.0, 0.0, 100.0))
    assert far.home(guided=True) == pytest.approx((90.0, 500.0)) and far.home() == pytest.approx((90.0, 500.0))


def test_where_dead_reckonings_way_is_not_free_the_loop_rounds_it(monkeypatch):
    # the same, but readings of 400 mm over ±10° ahead (test_homing_dead_reckoning's obstacle:
    # the cones show ±3.25° of it not free): the way ahead is not free for 300 mm + 250, so
    # around it by the nearest free corridor, 30° (15° blocked: its edge 81 mm aside), rather
    # than the most room
    ranges = [3000] * 360
    for k in range(-10, 11):
        ranges[k % 360] = 400
    moves, run = _run_after_a_cut_drive(monkeypatch, _room(ranges))
    assert moves[1] == pytest.approx((30.0, 300.0), abs=1e-6)
    assert run.steps[1].explore_towards == "around an obstacle"


def test_with_dead_reckoning_a_doubtful_answer_nearer_than_the_move_is_explored_to():
    # with a guess carried across the move (guided), the next answer is checked against it: an
    # answer saying 31 mm is explored to, 31 mm, not the 120 mm a confirmation would need
    assert homing.explore_distance(_answer(31.0, 0, 3.6, 6.3)) == 120.0
    assert homing.explore_distance(_answer(31.0, 0, 3.6, 6.3), guided=True) == 31.0
    # the same at 250 mm (farther than the 120 mm move) and far out: nothing changes
    assert homing.explore_distance(_answer(250.0, 1, 5.0, 0.5), guided=True) == 120.0
    assert homing.explore_distance(_answer(900.0, 1, 5.0, 0.5), guided=True) == 450.0


def _ahead_at(mm):
    """1° sonar readings of 3000 mm all round but ``mm`` over ±10° ahead (an obstacle there)."""
    return [mm if k <= 10 or k >= 350 else 3000 for k in range(360)]


def _run_on_a_doubtful_answer(monkeypatch, ranges, max_steps=2):
    """The loop's first scan (its sonar ``ranges``) answers 1500 mm with home straight ahead (0°)
    on 2 pairs of a 30-feature place — a doubtful answer (a move needs 4) —, the second none;
    two scans at most. → the mover's moves and the run (stand-ins for the solves and scans, as
    ``_run_after_a_cut_drive``: the loop's branch, with expectations derived by hand)."""
    first_scan, second_scan = _room(ranges), _room([3000] * 360)
    doubtful = _answer(1500.0, 2, 20.0, 1.0, n_target=30, alpha=0.0, heading=0.0, phi=180.0)
    none = Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                    answerable=False, reason="no rotation", uncertainty={})
    monkeypatch.setattr(homing, "take_scan", lambda dev, raw=True: [second_scan])
    monkeypatch.setattr(homing, "solve", lambda *a, **k: doubtful if a[1] is first_scan else none)
    monkeypatch.setattr(homing, "estimate_rotation", lambda *a, **k: None)
    monkeypatch.setattr(homing, "joint_answer", lambda *a, **k: (None, "no pose"))
    dev = type("Dev", (), {"info": {"board": "none"}})()
    mover = RecordingMover()
    run = homing.home_to(dev, "home", _room([3000] * 360), mover, max_steps=max_steps,
                         first_scan=first_scan)
    return mover.moves, run


def test_a_doubtful_answers_way_not_free_for_the_move_is_taken_as_far_as_it_is_free(monkeypatch):
    # half the 1500 mm the doubtful answer says is 750, the move's 700 mm: the way ahead is free
    # for it when every echo within 15° lies beyond 700 + 250 mm. Readings of 600 mm over ±10°
    # ahead: not free. The loop used to take the most room instead — the middle of the longest
    # run of 3000 mm readings, 180°: straight away from home, as in go's trials (seed 731 with
    # world seed 296280, four runs whose right doubtful answers of 2-3 pairs were explored 54-152°
    # off the way home, and missed). Now along it as far as the sonar shows it free: 600 - 250 =
    # 350 mm (at least EXPLORE_MIN_MM)
    moves, run = _run_on_a_doubtful_answer(monkeypatch, _ahead_at(600))
    assert moves[0] == pytest.approx((0.0, 350.0), abs=1e-6)
    assert run.steps[0].explore and run.steps[0].explore_towards == "the doubtful answer"
    # the way free for the whole move: the whole move, as before
    moves, run = _run_on_a_doubtful_answer(monkeypatch, [3000] * 360)
    assert moves[0] == pytest.approx((0.0, 700.0), abs=1e-6)


def test_a_doubtful_answers_way_blocked_near_is_rounded(monkeypatch):
    # readings of 400 mm over ±10° ahead: along it leaves 400 - 250 = 150 mm, under
    # EXPLORE_MIN_MM; so round it by the nearest free corridor (``detour_heading``, as dead
    # reckoning's way is: 30°; at 15° the obstacle's edge, where the cones show ±3.25° of it not
    # free, lies 400·sin 11.75° = 81 mm aside, inside the robot's corridor), not the most room
    moves, run = _run_on_a_doubtful_answer(monkeypatch, _ahead_at(400))
    assert moves[0] == pytest.approx((30.0, 700.0), abs=1e-6)
    assert run.steps[0].explore_towards == "around an obstacle"


def test_with_no_answer_after_a_doubtful_one_the_loop_explores_where_that_answer_says(monkeypatch):
    # the doubtful answer (1500 mm, home straight ahead) explored 700 mm towards; the second scan
    # has no answer, and the likeliest rotation would point 90° off: the loop explores where the
    # doubtful answer, moved by the move (``Guess.moved``: straight ahead still, 800 mm left),
    # says home is — half of it, 400 mm — before any guess (TOWARDS_EARLIER). In go's trials a
    # run whose first scan's doubtful answer was right and whose second had none went 158° off
    # home under the likeliest rotation (seed 731 with world seed 296280)
    monkeypatch.setattr(homing, "likely_heading", lambda *a, **k: 90.0)
    moves, run = _run_on_a_doubtful_answer(monkeypatch, [3000] * 360, max_steps=3)
    assert moves[0] == pytest.approx((0.0, 700.0), abs=1e-6)
    assert moves[1] == pytest.approx((0.0, 400.0), abs=1e-6)
    assert run.steps[1].explore_towards == homing.TOWARDS_EARLIER == "an earlier doubtful answer"
