"""The echoes registered point by point (``method.echofit``) and the answers they give where the
features are too few.

Closed forms first. A straight wall at distance D (the line x = D) seen by a sonar whose reading at
θ is the nearest surface within θ ± h (h = half the cone): the surface at bearing β lies at
D / cos β, so the reading is D / cos(max(|θ| − h, 0)) — the cone's edge nearest the wall's foot,
or the foot itself within h of it. Drawn at θ, the echo lies inside the wall by
D·(1 − cos θ / cos(|θ| − h)): 6 % of D at 30°. Placed (``echofit.placed``) it lies on the wall,
up to the half sample step the placing cannot resolve: the bearing is known to within the
interval [θ − h, θ − h + step] where the profile rises, so the place errs along the wall, and off
it by at most r·sin β·step/2.
"""

import math

import numpy as np

import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method import echofit, rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import as_arrays, solve

HALF = DEFAULT.fz_r_cone_deg / 2.0
#: Noise-free profiles: a neighbour 0.01 ‰ farther is farther (with the sonar's noise, a wall within
#: a few degrees of its foot is flat to the placing: it places those readings along the wall)
NOISELESS = DEFAULT.replace(echo_noise_mm=0.0, echo_noise_rel=1e-8)

# The wider search where the echoes would refuse and the two checks that yield to the net share and
# the light, off: they answer some pairs these tests refuse for another rule's sake (right answers:
# docs/ROTATION.md "A wider search where the echoes would refuse").
_LIFTED_OFF = DEFAULT.replace(echo_wide_phis=0, echo_joint_bare_net=0.0, echo_joint_support=False)



def _wall_profile(d_mm, step_deg=1.0, visible_deg=60.0):
    """The cone's reading of the wall x = d_mm every ``step_deg`` (the module docstring): the
    nearest of the wall's points within ±HALF, the wall seen out to ±``visible_deg``; 0 (no echo)
    elsewhere."""
    theta = np.arange(0.0, 360.0, step_deg)
    t = (theta + 180.0) % 360.0 - 180.0
    reach = np.abs(t) - HALF
    seen = reach <= visible_deg
    return np.where(seen, d_mm / np.cos(np.radians(np.clip(reach, 0.0, None))), 0.0), theta


def test_echoes_placed_lie_on_the_wall_they_came_from():
    d = 2000.0
    r, theta = _wall_profile(d)
    ok = r > 0
    raw_off = d - r[ok] * np.cos(np.radians(theta[ok]))  # drawn at θ: inside the wall
    bearing, rng = echofit.placed(r, 1.0, 10000.0, NOISELESS)
    off = d - rng * np.cos(np.radians(bearing))
    # every reading but none is placed (a wall's profile is all rise, fall and one flat foot)
    assert len(rng) == int(ok.sum())
    # placed: within r·sin β·(step/2) of the wall (the bearing's half-step resolution) ...
    bound = rng * np.abs(np.sin(np.radians(bearing))) * math.radians(0.5) + 1e-6
    assert np.all(np.abs(off) <= bound)
    # ... where drawn at θ they lie up to D·(1 − cos 67° / cos 59.5°) inside it (the last whole
    # degree whose cone reaches the wall's visible end at 60°)
    assert raw_off.max() == pytest.approx(d * (1 - math.cos(math.radians(67.0)) / math.cos(math.radians(59.5))))
    assert np.abs(off).mean() < 0.2 * raw_off.mean()


def test_the_foot_of_a_wall_is_placed_at_the_middle_of_its_flat_stretch():
    r, _theta = _wall_profile(1500.0)
    bearing, rng = echofit.placed(r, 1.0, 10000.0, NOISELESS)
    flat = np.abs(rng - 1500.0) < 1e-6  # the readings within ±HALF of the foot: all 1500 mm
    assert flat.sum() == 2 * int(HALF) + 1
    assert np.allclose(wrap180(bearing[flat]), 0.0)


def _corridor_cloud(width_mm=2000.0, step_deg=1.0, phase=0):
    """Two parallel walls y = ±width/2 (a corridor along x) as the cone reads them, placed."""
    theta = np.arange(0.0, 360.0, step_deg)
    # bearing β of the wall above: range (w/2)/sin β; the cone's nearest is towards 90° (or 270°)
    off90 = np.abs(wrap180(theta - 90.0))
    off270 = np.abs(wrap180(theta - 270.0))
    near = np.minimum(off90, off270)
    reach = np.clip(near - HALF, 0.0, None)
    r = np.where(near <= 60.0 + HALF, 0.5 * width_mm / np.cos(np.radians(reach)), 0.0)
    # the sonar's noise, deterministic: ±5 mm alternating (the residuals then have a scatter)
    return r + np.where(r > 0, 5.0 * (-1.0) ** (np.arange(len(r)) + phase), 0.0)


class _Corridor:
    """A scan of the corridor (``_corridor_cloud``): its range profile, every degree."""

    range_step_deg, max_mm = 1.0, 10000

    def __init__(self, phase):
        self.ranges_mm = _corridor_cloud(phase=phase).tolist()


def test_a_corridor_fixes_the_translation_across_it_not_along_it():
    # the current scan: the same corridor seen from farther along it, which changes nothing but
    # the noise
    tc, cc = echofit.cloud(_Corridor(0)), echofit.cloud(_Corridor(1))
    got = echofit.fit(tc, cc, 1.0, (150.0, 40.0))
    assert got is not None
    assert abs(got.d_mm[1]) < 1.0  # across: back onto the walls
    cov = got.cov[1:, 1:]
    # along: the walls say nothing (the normal equations are near singular that way)
    assert cov[0, 0] > 100.0 * cov[1, 1]  # σ along over 10× σ across


def test_a_fit_that_slides_along_a_corridor_is_found_out():
    tc, cc = echofit.cloud(_Corridor(0)), echofit.cloud(_Corridor(1))
    got = echofit.fit(tc, cc, 0.0, (0.0, 0.0))
    # slid 200–400 mm along the walls every point stays on them (but for the walls' visible ends)
    assert echofit.slides(tc, cc, got)


@pytest.fixture(scope="module")
def sparse():
    """Development sparse rooms (tools/rotation_choice.py: rooms 84000 onwards, never the
    evaluation's), all the changes at once: (room 84000 pair 3: no feature pair fixes any
    rotation; room 84002 pair 1: the features fix it on 3.8 consistent pairs, 39 mm off)."""
    return [changed.room_changed_pairs(room, [k], "all", "sparse")[0] for room, k in ((84000, 3), (84002, 1))]


def test_the_echoes_fix_a_pose_no_feature_pair_does(sparse):
    sp = sparse[0]
    off = DEFAULT.replace(echo_min_inliers=0.0)  # the echoes' registration turned off
    alone = solve(sp.target, sp.current, "robust", cfg=off)
    assert not alone.answerable and "rotation" in alone.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    assert abs(wrap180(sol.rotation_deg - sp.truth_rotation_deg)) < 1.0
    err, sig = error_and_sigma(sol, sp)
    assert err < 30.0 and err < 3.0 * sig
    got = sol.to_json()["rotation"]
    assert got["echo_inliers"] >= DEFAULT.echo_min_inliers
    assert got["echo_inliers"] - got["echo_alternative_inliers"] >= DEFAULT.echo_margin
    # the paper's modes answer from feature pairs only: none is left at this pose
    assert not solve(sp.target, sp.current, "fuzzy").answerable
    # a room's walls, boxes and corners fix the pose every way: slid, it lays few of the points
    assert not echofit.slides(echofit.cloud(sp.target), echofit.cloud(sp.current), sol.rotation.echo)


def test_a_pose_fixed_on_few_pairs_is_laid_by_the_echoes_and_a_conflict_joins_its_sigma(sparse):
    sp = sparse[1]
    off = DEFAULT.replace(echo_min_inliers=0.0)
    before = solve(sp.target, sp.current, "robust", cfg=off)
    sol = solve(sp.target, sp.current, "robust")
    assert before.answerable and sol.answerable and sol.rotation.echo is not None
    e0, _s0 = error_and_sigma(before, sp)
    e1, s1 = error_and_sigma(sol, sp)
    assert e1 < 0.5 * e0 and e1 < 2.0 * s1
    # the features' fit (3.8 pairs) is a second reading 33 mm away, within 3 of the two readings'
    # combined σ (the fit's own is large): no conflict, the echoes' σ stands; counted a conflict
    # (echo_conflict_sigmas 0), the disagreement joins σ along its direction. (The pairs' answer
    # does not join the echoes' there, conflicting too: both sides are compared with the
    # echoes' C − T alone, echo_join_pairs 0.)
    dis = sol.rotation.evidence["echo_disagreement_mm"]
    assert dis > 10.0 and s1 < dis and sol.rotation.echo.disagreement_mm is None
    own = DEFAULT.replace(echo_join_pairs=0)
    e1, s1 = error_and_sigma(solve(sp.target, sp.current, "robust", cfg=own), sp)
    assert s1 < dis
    strict = solve(sp.target, sp.current, "robust", cfg=own.replace(echo_conflict_sigmas=0.0))
    e2, s2 = error_and_sigma(strict, sp)
    assert e2 == pytest.approx(e1, abs=1e-6) and s2 >= dis > s1


def test_without_range_profiles_nothing_changes(sparse):
    sp = sparse[0]
    rot = rotation.estimate(as_arrays(sp.target), as_arrays(sp.current), DEFAULT)
    assert rot.echo is None
    assert echofit.cloud(None) is None


def test_scans_without_one_feature_alike_are_still_registered_by_their_echoes():
    # A development sparse room, unchanged (room 85003 pair 1): no feature of the current scan is
    # alike any of the target's, so the vote over pairs has nothing to count; the echoes alone
    # fix the pose (0 pairs matched at it), and robust answers from them.
    sp = changed.room_changed_pairs(85003, [1], "unchanged", "sparse")[0]
    tgt, cur = as_arrays(sp.target), as_arrays(sp.current)
    assert rotation._hypotheses(rotation._Scans(tgt, cur, rotation._feature_inputs(tgt, DEFAULT),
                                                rotation._feature_inputs(cur, DEFAULT)), DEFAULT, None) == []
    alone = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_min_inliers=0.0))
    assert not alone.answerable and "no feature" in alone.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    err, sig = error_and_sigma(sol, sp)
    assert err < 30.0 and err < 3.0 * sig


def test_the_edges_chance_agreement_is_its_closed_form():
    # Target: three rising edges with a range and one falling; current: two of each. A random
    # bearing lands within tol of a given edge with probability p = 2·tol/360, so an edge with k
    # edges of its sign on the other side is predicted by chance with 1 − (1 − p)^k: current →
    # target each way and averaged.
    p = 2.0 * DEFAULT.rot_edge_tol_deg / 360.0
    tgt = {"g": np.array([1.0, 2.0, 3.0, -1.0, 4.0]), "r_mm": np.array([900.0, 800.0, 700.0, 600.0, 0.0]),
           "theta_deg": np.array([10.0, 50.0, 90.0, 130.0, 170.0])}
    cur = {"g": np.array([1.0, 1.0, -1.0, -1.0]), "r_mm": np.array([500.0, 500.0, 500.0, 500.0]),
           "theta_deg": np.array([20.0, 60.0, 100.0, 140.0])}
    def q(k):
        return 1.0 - (1.0 - p) ** k
    # the target's edge without a range predicts nothing, but can be predicted: 4 rising, 1 falling
    into_cur = (q(3) + q(3) + q(1) + q(1)) / 4.0      # current's edges by the target's 3 + 1
    into_tgt = (q(2) * 4 + q(2)) / 5.0                 # target's edges by the current's 2 + 2
    assert rotation._edge_chance(tgt, cur, DEFAULT) == pytest.approx(0.5 * (into_cur + into_tgt), rel=1e-12)


@pytest.mark.parametrize("room, k, kind", [(130005, 0, "people"), (141006, 1, "furniture")])
def test_an_echoes_pose_the_features_do_not_confirm_is_refused(room, k, kind):
    # Development rooms 130000 and 140000 onwards (the rule's own check; never the evaluation's or
    # the held-out check's), the evaluation's kind of room: the features fix no φ, and the echoes
    # lay more than half the points at a pose 65° (room 130005 pair 0: a person stands in for a
    # wall) or 94° (room 141006 pair 1) off, 1.1–1.6 m from the truth with σ_v 15 and 7 mm. At that
    # pose no feature pair is consistent and no edge of either scan predicts one of the other's
    # (3.6–4.5 % by chance); its evidence (15 × pose check) is 3.1 behind the best distinct
    # fit's in the first, 2.4 ahead but short of rot_min_evidence (6.4) in the second. (Where the
    # features have no fit at all and the echoes' pose clears the bar, it stands: room 85003's
    # test above.)
    sp = changed.room_changed_pairs(room, [k], kind, "evaluation")[0]
    # (echo_alone_margin off too: it refuses the first as well, no feature pair being at the pose;
    # echo_near_share_fitted: the first says 248 mm and lays 50 %, under the fitted bar; and the
    # half turn's check, rot_half_turn_pairs: the first's half turn keeps pairs of its own; the
    # outline's turns, rot_outline_pairs: a turn of it lines up more edges)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_edge_chance=0.0, echo_alone_margin=0.0, echo_alone_edges=0.0,
                                       echo_near_edges=0.0, echo_floor_edges=0.0,
                                       echo_near_share_fitted=0.0, rot_half_turn_pairs=0.0,
                                       rot_outline_pairs=0.0, echo_near_pairs=0.0))
    assert before.answerable and before.rotation.echo is not None
    err, sig = error_and_sigma(before, sp)
    assert err > 1000.0 and err > 3.0 * sig  # confidently wrong
    assert abs(wrap180(before.rotation_deg - sp.truth_rotation_deg)) > 30.0
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and sol.rotation.echo is None
    got = sol.to_json()["rotation"]
    assert got["echo_feature_pairs"] < DEFAULT.rot_min_pairs
    assert got["echo_edges_agreement"] < DEFAULT.echo_edge_chance * got["echo_edges_chance"]
    assert (got["echo_evidence"] < DEFAULT.rot_min_evidence
            or got["echo_evidence"] < got["echo_best_other_evidence"] + DEFAULT.rot_margin)
    assert "is not one the features confirm" in sol.reason


def test_an_echoes_pose_on_no_pair_whose_edges_agree_stands():
    # Rooms 134000 onwards (sparse, everything changed), room 134008 pair 1: the echoes' pose keeps
    # no consistent feature pair, but its edges predict 16 % of the other scan's (2.7 % by
    # chance): the answer stands, 6 mm off.
    sp = changed.room_changed_pairs(134008, [1], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    got = sol.to_json()["rotation"]
    assert got["echo_feature_pairs"] < DEFAULT.rot_min_pairs
    assert got["echo_edges_agreement"] >= DEFAULT.echo_edge_chance * got["echo_edges_chance"]
    err, sig = error_and_sigma(sol, sp)
    assert err < 30.0 and err < 3.0 * sig


def test_when_the_echoes_cannot_tell_either_the_reason_says_so():
    # A development sparse room, everything changed (room 84005 pair 2): the features keep 2.5
    # consistent pairs at best, and the echoes fit the pose and its half turn about as well (55 %
    # and 51 % of them: a margin under echo_margin): no answer, and the reason names both. The
    # features' best is the echoes' best, but their runner-up is the same half turn: both readings
    # doubt the same pose, so together they do not tell either. (What each reads through the
    # target's walls and the light do: the net share and the light together answer it, 14.4 mm
    # off with σ_v 32.8 mm — off here.)
    sp = changed.room_changed_pairs(84005, [2], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_joint_margin=0.0))
    assert not sol.answerable and sol.rotation.echo is None
    ev = sol.rotation.evidence
    assert DEFAULT.echo_min_inliers <= ev["echo_inliers"] < ev["echo_alternative_inliers"] + DEFAULT.echo_margin
    assert "the range profiles fit two poses about equally well" in sol.reason
    assert "%.1f°" % ev["echo_deg"] in sol.reason
    assert abs(wrap180(ev["chosen_deg"] - ev["echo_deg"])) <= DEFAULT.rot_distinct_deg
    assert abs(wrap180(sol.rotation.alternative_deg - ev["echo_alternative_deg"])) <= DEFAULT.rot_distinct_deg


def test_a_pose_of_few_pairs_the_echoes_refute_gives_no_answer():
    # A room of the evaluation's kind, everything changed (room 97004 pair 3, apart from every
    # set the project reports and from the development rooms): the features fix a pose on 3.9
    # consistent pairs that is 0.78 m off the truth, with σ_v 85 mm — confidently wrong. Fitted
    # from it, the echoes lay a quarter of each other: under echo_confirm_inliers, no answer.
    sp = changed.room_changed_pairs(97004, [3], "all", "evaluation")[0]
    # (without the echoes' reading joining σ, echo_reading_sigma, which widens it to 294 mm, nor
    # the near check, echo_near_share, which refuses it too: 0.78 m off, it lays fewer echoes
    # than its distance predicts; nor the bar on a loose turn, rot_max_sigma_few_deg: the same
    # widening puts σ_φ over it)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_confirm_inliers=0.0, echo_reading_sigma=False,
                                       echo_near_share=0.0, rot_max_sigma_few_deg=0.0))
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and err > max(100.0, 3.0 * sig)
    assert DEFAULT.rot_few_pairs <= before.rotation.support < DEFAULT.echo_refine_pairs
    # (the echoes' search after the refusal, echo_after_refusal, off: it finds the truth's turn,
    # 12.9 mm off with σ_v 6.4 mm — right, though just beyond 2σ_v —, below)
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_after_refusal=False))
    assert not sol.answerable
    assert sol.rotation.evidence["echo_inliers"] < DEFAULT.echo_confirm_inliers
    assert "range profiles' echoes" in sol.reason
    after = solve(sp.target, sp.current, "robust")
    assert after.answerable and after.rotation.evidence["echo_after_refusal"] is True
    err, sig = error_and_sigma(after, sp)
    assert err < 40.0 and err <= 3.0 * sig


@pytest.mark.parametrize("room, k, kind, rooms", [(144013, 2, "all", "sparse"), (140004, 1, "people", "evaluation")])
def test_features_and_echoes_that_agree_fix_a_pose_neither_fixes_alone(room, k, kind, rooms):
    # Development rooms 140000 onwards (apart from every set the project evaluates on). In room
    # 144013 pair 2 (sparse, all changes) the features' best explanation keeps 2.5 consistent pairs,
    # its evidence below rot_min_evidence; in room 140004 pair 1 (people) it keeps 5.0 pairs and
    # leads a distinct alternative by less than rot_margin. In both, the echoes' best fit lays half
    # their points but leads its own runner-up (a different pose) by less than echo_margin. Each
    # reading alone refuses; both name one pose, and it is the true one.
    sp = changed.room_changed_pairs(room, [k], kind, rooms)[0]
    # (the features' edges break the echoes' tie in both too, echo_tiebreak_edges: off, to test
    # the corroboration alone; so do the echoes' net share, echo_net_share, and the line sensors'
    # word, echo_light_best and echo_light_two_poses, and the net share with the light,
    # echo_joint_margin)
    alone = solve(sp.target, sp.current, "robust",
                  cfg=DEFAULT.replace(echo_corroborate=False, echo_tiebreak_edges=0.0,
                                      echo_net_share=0.0, echo_light_best=0.0, echo_joint_margin=0.0,
                                      echo_light_two_poses=False))
    assert not alone.answerable and "rotation" in alone.reason
    assert "about equally well" in alone.reason  # the echoes' own refusal, added to the features'
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    ev = sol.to_json()["rotation"]
    assert ev["echo_corroborated"] is True
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] < DEFAULT.echo_margin
    assert abs(wrap180(ev["chosen_deg"] - sol.rotation_deg)) <= DEFAULT.rot_distinct_deg
    assert abs(wrap180(sol.rotation_deg - sp.truth_rotation_deg)) < 3.0
    err, sig = error_and_sigma(sol, sp)
    assert err < 30.0 and err < 3.0 * sig


def test_features_that_name_another_pose_than_the_echoes_do_not_corroborate():
    # A refused rotation whose best explanation lies farther than rot_distinct_deg from the echoes'
    # best fit (or farther than echo_distinct_mm in C − T, or holds fewer than rot_min_pairs or
    # fewer than its own runner-up, or a pose check under rot_min_pose), or whose runner-up is the
    # echoes' runner-up, is no second reading; the same explanation with different runners-up is.
    fit = echofit.EchoFit(100.0, np.array([0.0, 0.0]), np.eye(3), 0.6)
    other = echofit.EchoFit(280.0, np.array([0.0, 0.0]), np.eye(3), 0.55)
    rot = rotation.unfixed("test", evidence={"chosen_deg": 100.0 + DEFAULT.rot_distinct_deg + 1.0,
                                              "pose_agreement": 0.3},
                           support=4.0, translation_mm=np.array([0.0, 0.0]), alternative_deg=200.0)
    assert not rotation._corroborated(rot, fit, other, DEFAULT)
    rot.evidence["chosen_deg"] = 101.0
    assert rotation._corroborated(rot, fit, other, DEFAULT)
    assert not rotation._corroborated(rot, fit, other, DEFAULT.replace(echo_corroborate=False))
    rot.alternative_deg = 280.0 + DEFAULT.rot_distinct_deg - 1.0  # both doubt the same pose
    assert not rotation._corroborated(rot, fit, other, DEFAULT)
    rot.alternative_deg = 200.0
    rot.alternative_support = 4.5  # the features' own runner-up holds more pairs: they are split
    assert not rotation._corroborated(rot, fit, other, DEFAULT)
    rot.alternative_support = 3.0
    rot.support = DEFAULT.rot_min_pairs - 0.1
    assert not rotation._corroborated(rot, fit, other, DEFAULT)
    rot.support, rot.translation_mm = 4.0, np.array([DEFAULT.echo_distinct_mm + 1.0, 0.0])
    assert not rotation._corroborated(rot, fit, other, DEFAULT)
    rot.translation_mm, rot.evidence["pose_agreement"] = np.array([0.0, 0.0]), DEFAULT.rot_min_pose - 0.01
    assert not rotation._corroborated(rot, fit, other, DEFAULT)


@pytest.mark.parametrize("room, k, kind, rooms", [(153012, 1, "all", "evaluation"), (153012, 2, "all", "evaluation")])
def test_a_pose_of_few_pairs_the_echoes_leave_gives_no_answer(room, k, kind, rooms):
    # Development rooms 150000 onwards (room 153012 pairs 1 and 2, everything changed: the
    # features fix a pose 174° and 106° off on 3.5 and 3.6 pairs). Laid from the features' pose,
    # the echoes move to another (24.5° and 8.4° away: beyond rot_distinct_deg), so the range
    # profiles do not confirm it; before, the features' pose stood, confidently wrong. (The
    # echoes' own end is not taken: 24.5° is beyond echo_follow_deg, and at 8.4° they lay fewer
    # than echo_min_inliers; a held-out check's room 214013 pair 2, whose echoes went to the
    # truth, is now answered from there: tests/test_method_echoes_follow.py.)
    # (the wider search where the echoes would refuse and the two checks that yield to the net
    # share and the light off in both: with them pair 1 is answered by the echoes' own pose, 30 mm
    # off with σ_v 207 mm, main at 17c1b38 with them)
    sp = changed.room_changed_pairs(room, [k], kind, rooms)[0]
    before = solve(sp.target, sp.current, "robust",
                   cfg=_LIFTED_OFF.replace(echo_refine_refutes=False, echo_near_share=0.0,
                                           echo_follow_deg=0.0, rot_half_turn_pairs=0.0,
                                           echo_near_contrary_edges=0.0))
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is None and err > max(100.0, 3.0 * sig)
    assert before.rotation.support < DEFAULT.echo_refine_pairs
    sol = solve(sp.target, sp.current, "robust", cfg=_LIFTED_OFF)
    assert not sol.answerable and sol.rotation.echo is None
    ev = sol.rotation.evidence
    assert ev["echo_left_deg"] > DEFAULT.rot_distinct_deg
    assert abs(wrap180(ev["echo_left_to_deg"] - ev["chosen_deg"])) == pytest.approx(ev["echo_left_deg"])
    assert "not where the range profiles fit" in sol.reason
    assert "%.1f°" % ev["echo_left_to_deg"] in sol.reason


def test_the_features_best_explanation_contradicts_an_echoes_pose_on_no_pair():
    # A held-out check's light room 212009 pair 2: the features' best explanation is the truth on
    # 3.0 pairs (29 % of the edges predicted; evidence 5.6, under rot_min_evidence, leading every
    # distinct fit by 2.6), the echoes' best pose is a quarter turn (0 pairs, 8 % of the edges:
    # 2.7 × chance, so echo_edge_chance lets it pass; its evidence, 15 × a pose check of 0.62,
    # reaches rot_min_evidence). Features-only evidence 7.3 against 1.3: refused.
    sp = changed.room_changed_pairs(212009, [2], "light", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_features_contradict=False,
                                                                     echo_near_edges=0.0,
                                                                     echo_floor_edges=0.0,
                                                                     echo_near_pairs=0.0,
                                                                     echo_near_contrary_edges=0.0))
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is not None and err > max(100.0, 3.0 * sig)
    assert abs(wrap180(before.rotation_deg - sp.truth_rotation_deg)) > 30.0
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and sol.rotation.echo is None
    ev = sol.rotation.evidence
    assert ev["echo_feature_pairs"] < DEFAULT.rot_min_pairs <= sol.rotation.support
    assert ev["features_only_evidence"] >= ev["echo_features_only_evidence"] + DEFAULT.rot_margin
    assert abs(wrap180(ev["chosen_deg"] - sp.truth_rotation_deg)) < 1.0  # the features held the truth
    assert "is contradicted by the features' best explanation" in sol.reason


def _stored_fit(phi, x, y, inliers, off_mm, sigma_mm):
    """A row of ``tools/rotation_choice.py``'s stored fits: C − T's covariance isotropic with
    σ_mm² / 2 on each axis (trace σ_mm², so σ_v = σ_mm at a σ scale of 1)."""
    cov = np.diag([1e-6, sigma_mm ** 2 / 2.0, sigma_mm ** 2 / 2.0])
    return (phi, x, y, inliers, off_mm, [float(v) for v in cov.ravel()])


def test_the_echoes_choice_replayed_on_stored_fits_is_echofits_own():
    """``echofit.ranked`` is ``best``'s choice on fitted poses, and the tool's replay of stored fits
    goes through it and ``clear``: the most inliers first, the alternative the best distinct fit
    (one within rot_distinct_deg and echo_distinct_mm is the same explanation, not an
    alternative)."""
    import importlib.util
    from pathlib import Path
    spec = importlib.util.spec_from_file_location(
        "rotation_choice", Path(__file__).resolve().parents[1] / "tools" / "rotation_choice.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    same = [_stored_fit(10.0, 0.0, 0.0, 0.62, 20.0, 10.0),   # the best, 20 mm off
            _stored_fit(12.0, 100.0, 0.0, 0.58, 80.0, 10.0)]  # 2° and 100 mm away: the same
    a = [echofit.EchoFit(f[0], np.array(f[1:3]), np.reshape(f[5], (3, 3)), f[3]) for f in same]
    chosen, alt = echofit.ranked(a[::-1])
    assert chosen is a[0] and alt is None
    # clear at margin 0.1: a distinct runner-up at 0.55 is within 0.1 of 0.62 (refused), at 0.45 not
    tied = same + [_stored_fit(100.0, 0.0, 0.0, 0.55, 900.0, 10.0)]
    ahead = same + [_stored_fit(100.0, 0.0, 0.0, 0.45, 900.0, 10.0)]
    wrong = [_stored_fit(10.0, 0.0, 0.0, 0.7, 500.0, 10.0)]   # clear, 500 mm off with σ_v 10·scale
    w, refused, answered, share = tool.echo_replay([tied, ahead, wrong], 0.5, 0.1, 2.0)
    # ahead: 20 mm off, σ_v 20 mm → within 2σ; wrong: 500 > max(100, 3·20) → wrong, not within
    assert (w, refused, answered, share) == (1, 1, 2, 0.5)
    # below echo_min_inliers nothing is answered
    assert tool.echo_replay([ahead, wrong], 0.75, 0.1, 2.0)[:3] == (0, 2, 0)


def _confident_wrong(sol, sp):
    err, sig = error_and_sigma(sol, sp)
    return err > max(100.0, 3.0 * sig)


def _wrong_without(sp, echo_fixed, **rule_off):
    """(the robust solve with a rule turned off — asserted confidently wrong, its pose the
    echoes' or not as ``echo_fixed`` says —, the solve with every rule)."""
    # (echo_near_share off too, and the features' fit of fewer than rot_few_pairs no second
    # reading: they refuse, or widen the σ of, some of the same answers — a pose at the wrong
    # place lays fewer echoes than its distance predicts, its two pairs read C − T elsewhere —,
    # and each rule is tested alone; so are the edge bar of an echoes' pose alone, echo_alone_edges,
    # and of an echoes' pose that says near, echo_near_edges, echo_floor_edges and
    # echo_near_pairs; the checks against what the echoes read through the target's walls,
    # echo_net_behind and echo_elsewhere_margin, refuse some of the same wrong poses)
    alone = DEFAULT.replace(echo_near_share=0.0, echo_disagreement_pairs=DEFAULT.rot_few_pairs,
                            echo_alone_edges=0.0, echo_near_edges=0.0, echo_floor_edges=0.0,
                            echo_near_pairs=0.0, echo_net_behind=False, echo_elsewhere_margin=0.0,
                            echo_near_contrary_edges=0.0)
    before = solve(sp.target, sp.current, "robust", cfg=alone.replace(**rule_off))
    assert before.answerable and (before.rotation.echo is not None) == echo_fixed
    assert _confident_wrong(before, sp)
    return before, solve(sp.target, sp.current, "robust")


@pytest.mark.parametrize("room, k, kind, unchanged", [(242011, 1, "light", False), (161008, 2, "furniture", True)])
def test_two_pairs_at_an_echoes_pose_do_not_confirm_it_where_its_edges_are_chance(room, k, kind, unchanged):
    # Development rooms 240000 and 160000 onwards (the first a light pair, the second a furniture
    # pair's unchanged twin): the echoes' best pose is 54° off (1914 mm) or 1.4 m off at the right
    # φ (1555 mm), with σ_v of 14–17 mm. The features matched at it, guided by its own C − T, hold
    # 2.0 pairs, which rot_min_pairs took as a confirmation; their edges predict the other scan's no
    # more often than a pose unrelated to the scans (1.0–1.7 × chance): the pairs are chance, and
    # the pose must pass the choice's own bar, which it does not (evidence 5.3–6.4 < 7).
    got = changed.room_changed_pairs(room, [k], kind, "evaluation", unchanged=unchanged)[0]
    sp = got[1] if unchanged else got
    _before, sol = _wrong_without(sp, True, echo_confirm_pairs=DEFAULT.rot_min_pairs)
    assert not sol.answerable and sol.rotation.echo is None
    # (the light pair's pose also reads a third of its echoes through the target's walls, which
    # refuses it first: the edge rule is asked with that check off)
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_net_behind=False))
    assert not sol.answerable and sol.rotation.echo is None
    ev = sol.rotation.evidence
    assert DEFAULT.rot_min_pairs <= ev["echo_feature_pairs"] < DEFAULT.echo_confirm_pairs
    assert ev["echo_edges_agreement"] < DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
    assert "is not one the features confirm" in sol.reason


def test_an_echoes_pose_no_feature_pair_confirms_must_lead_clearly():
    # Development room 180004 pair 2 (people): the features' best explanation holds 3.6 pairs but
    # falls short of the bar; the echoes' best pose is a quarter turn (91° off, 1609 mm, σ_v 11 mm)
    # at which no feature pair is found, laying 53 % of the echoes against the next pose's 37 %:
    # ahead by echo_margin, not by echo_alone_margin. The edges at it, 2.5 × chance, let it pass
    # the edge rule. From 1.2 m away a room's outline turned fits its echoes almost as well.
    sp = changed.room_changed_pairs(180004, [2], "people", "evaluation")[0]
    before, sol = _wrong_without(sp, True, echo_alone_margin=0.0)
    assert abs(wrap180(before.rotation_deg - sp.truth_rotation_deg)) > 80.0
    assert not sol.answerable
    ev = sol.rotation.evidence
    lead = ev["echo_inliers"] - ev["echo_alternative_inliers"]
    assert DEFAULT.echo_margin <= lead < DEFAULT.echo_alone_margin
    assert ev["echo_feature_pairs"] < DEFAULT.rot_min_pairs
    # (its edges, 2.5 × chance, are under echo_alone_edges too: that bar, checked first, refuses
    # it as unconfirmed; with it off the rule of a lead under echo_alone_margin does)
    assert "is not one the features confirm" in sol.reason
    off = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_alone_edges=0.0))
    assert not off.answerable
    assert "no feature pair confirms the range profiles' best pose" in off.reason


def test_a_pose_of_two_pairs_the_echoes_lay_fewer_of_than_another_gives_no_answer():
    # Development sparse room 184007 pair 3 (everything changed): the features fix a pose 86° off
    # on 2.0 pairs (1468 mm off, σ_v 46 mm). The echoes' best fit is the truth (58 % of them), the
    # features' pose, laid from there, 57 %: too close for the echoes to fix either, but two pairs
    # leave no residual to say the features' pose is the better.
    # (with the rules of _LIFTED_OFF the net share and the light name the truth: 22 mm off with
    # σ_v 632 mm, main at 17c1b38 with them)
    sp = changed.room_changed_pairs(184007, [3], "all", "sparse")[0]
    _wrong_without(sp, False, echo_prefer_best=False, echo_wide_phis=0, echo_joint_bare_net=0.0,
                   echo_joint_support=False)
    sol = solve(sp.target, sp.current, "robust", cfg=_LIFTED_OFF)
    assert not sol.answerable
    ev = sol.rotation.evidence
    assert ev["echo_at_features_inliers"] < ev["echo_inliers"]
    assert abs(wrap180(ev["echo_deg"] - sp.truth_rotation_deg)) < 2.0  # the echoes' best: the truth
    assert "too few pairs to tell which is right" in sol.reason


def test_the_echoes_reading_of_the_position_joins_a_features_answers_sigma():
    # Development sparse room 174008 pair 1 (everything changed): the features fix φ right (0.7°
    # off) on 3.8 pairs, but their position is 335 mm off with σ_v 62 mm. The echoes laid from that
    # pose keep φ and move C − T 334 mm (beyond echo_distinct_mm: not the same explanation, so not
    # the answer), to within 8 mm of the truth: a second reading far outside the two σ. Its
    # difference joins the answer's σ, which then covers the error.
    sp = changed.room_changed_pairs(174008, [1], "all", "sparse")[0]
    before, sol = _wrong_without(sp, False, echo_reading_sigma=False)
    assert sol.answerable and sol.rotation.echo is None
    assert (sol.l_mm, sol.alpha_deg) == (before.l_mm, before.alpha_deg)  # the answer is the same
    err, sig = error_and_sigma(sol, sp)
    _e0, sig0 = error_and_sigma(before, sp)
    reading = sol.rotation.evidence["echo_reading_mm"]
    assert reading > DEFAULT.echo_distinct_mm
    # the difference added along its direction: σ_v² grows by about |diff|² (closed form of the
    # added outer product's trace; the answer's own x and the features' C − T differ by little)
    assert sig >= 0.9 * math.hypot(sig0, reading)
    assert not _confident_wrong(sol, sp) and err <= 2.0 * sig



def test_a_pose_of_many_pairs_is_refined_by_the_echoes_laid_from_it():
    # Development room 240009 pair 3 (people): the features fix φ on 9.8 pairs, their position 77 mm
    # off (σ_v 36 mm): a pair or two of a person pull it. The echoes laid from that pose keep its
    # rotation, lay 51 % of the echoes, do not slide: their C − T, 7 mm off, is the answer's
    # reading; the 9 pairs matched at that pose (63 mm off) lie within 3σ of it and join it
    # (docs/ROTATION.md, "One vector from both readings"), 21 mm off with σ_v 14 mm — a case
    # where the pairs' answer pulls the position away, within its σ.
    sp = changed.room_changed_pairs(240009, [3], "people", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_refine_all=False))
    err0, _sig0 = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is None and err0 > 60.0
    assert before.rotation.support >= DEFAULT.echo_refine_pairs
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    assert sol.rotation.evidence["echo_inliers"] >= DEFAULT.echo_min_inliers
    err, sig = error_and_sigma(sol, sp)
    assert err < 0.5 * err0 and err <= 2.0 * sig
    assert sol.uncertainty["pairs_joined_echoes"] is True
    alone = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_join_pairs=0))
    assert error_and_sigma(alone, sp)[0] < 15.0
