"""A room's outline turned lays the echoes as well as the truth: the half turn of a near pose of
few pairs (``rotation._half_turn``) — where a pose half a turn away, laid by the echoes from the
range profiles' translations, keeps feature pairs of its own and lines up as many edges or keeps
as many pairs, no rotation —, and an echoes' pose of a pair or two whose edges line up under
twice chance (``rotation._few_pairs_edges``), refused whatever its evidence; and an echoes' own pose
of a pair or two whose outline turned by a quarter or a half lays the echoes about as well and
lines up more edges (``rotation._outline_turned``)."""

import numpy as np
import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve


def _twin(room, k, kind):
    """The unchanged twin of pair ``k`` of ``room`` (the evaluation's rooms)."""
    return changed.room_changed_pairs(room, [k], kind, "evaluation", unchanged=True)[0][1]


# (the near pose the light reads contrary off too, echo_near_contrary_edges: it refuses some of
# the same half turns)
OFF = DEFAULT.replace(rot_half_turn_pairs=0.0, echo_near_contrary_edges=0.0)


@pytest.mark.parametrize("room, k, kind", [(500012, 1, "people"), (692000, 0, "light")])
def test_a_near_few_pair_pose_whose_half_turn_explains_as_well_gives_no_answer(room, k, kind):
    # Unchanged twins of two fresh checks' rooms (500012/1: a held-out verdict's; 692000/0: a hunt
    # on rooms never used before). The features fix a pose of 4.0 and 4.5 pairs 179° off that
    # puts the robot 315 and 529 mm from the place, 1.1 and 1.4 m away in truth: off by 984 and
    # 1286 mm with σ_v 15 and 51 mm (the room's outline, half turned, lays 66 % and 58 % of the
    # echoes). Half a turn from it, the range profiles' second translation, laid by the echoes,
    # is the truth: 3.0 and 5.5 pairs there, edges 4.9 and 4.3 × chance against the answer's
    # 3.8 and 2.7.
    sp = _twin(room, k, kind)
    before = solve(sp.target, sp.current, "robust", cfg=OFF)
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and err > max(100.0, 3.0 * sig)
    assert abs(wrap180(before.rotation_deg - sp.truth_rotation_deg)) > 170.0
    assert before.rotation.support < DEFAULT.rot_half_turn_pairs and before.l_mm < DEFAULT.rot_half_turn_mm
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable
    assert "half a turn away" in sol.reason
    ev = sol.rotation.evidence
    # the rival is the true turn (within rot_distinct_deg), with pairs of its own
    assert abs(wrap180(ev["half_turn_deg"] - sp.truth_rotation_deg)) < DEFAULT.rot_distinct_deg
    assert ev["half_turn_pairs"] >= DEFAULT.rot_min_pairs
    assert "%.1f°" % ev["half_turn_deg"] in sol.reason


def test_the_half_turn_with_more_pairs_and_fewer_edges_also_refuses():
    # Room 463006 pair 0's twin (everything changed in the evaluation's rooms; a hunt's, used
    # since): the features' half turn of 3.3 pairs claims 322 mm, 1603 mm off with σ_v 71 mm.
    # Half a turn away the echoes' pose is the truth with 4.8 pairs, though it lines up fewer
    # edges (9 % against 21 %): more pairs alone refuse.
    sp = _twin(463006, 0, "all")
    before = solve(sp.target, sp.current, "robust", cfg=OFF)
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and err > max(100.0, 3.0 * sig)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "half a turn away" in sol.reason
    ev = sol.rotation.evidence
    assert ev["half_turn_pairs"] > before.rotation.support


def test_a_right_near_answer_whose_half_turn_keeps_a_pair_or_two_stands():
    # Room 618012 pair 2 (development rooms 615000 onwards, changed: everything at once): the
    # echoes refine a features' pose of 5 pairs, 1.8 mm off. Half a turn away a pose keeps 1.9
    # pairs by chance but lines up 0.54 of the answer's edges, the nearest any right answer of
    # the 220 measured came: the answer stands, the same with the check on and off.
    sp = changed.room_changed_pairs(618012, [2], "all", "evaluation")[0]
    on, off = solve(sp.target, sp.current, "robust"), solve(sp.target, sp.current, "robust", cfg=OFF)
    assert on.answerable and off.answerable
    err, sig = error_and_sigma(on, sp)
    assert err < 40.0 and err <= 2.0 * sig
    assert on.l_mm == off.l_mm and on.alpha_deg == off.alpha_deg
    assert on.rotation.support < DEFAULT.rot_half_turn_pairs and on.l_mm < DEFAULT.rot_half_turn_mm
    assert "half_turn_deg" not in on.rotation.evidence


def test_the_check_asks_only_near_poses_of_few_pairs_without_a_prior():
    # The early returns: a prior turn, a pose of rot_half_turn_pairs or more, one that says
    # rot_half_turn_mm or more, or no range profiles leave the rotation as it was (no FFT, no fit).
    rot = rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=4.0,
                            translation_mm=np.array([100.0, 0.0]))
    sc = rotation._Scans(None, None, None, None, None)  # no range profiles: sc.pose is None
    assert rotation._half_turn(sc, rot, DEFAULT, None, None) is rot and rot.fixed

    class _Pose:  # a pose check that is never asked: every case below returns before
        pose = object()

    for r, prior in ((rot, (10.0, 1.0)),
                     (rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=6.0,
                                        translation_mm=np.array([100.0, 0.0])), None),
                     (rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=4.0,
                                        translation_mm=np.array([800.0, 0.0])), None),
                     (rotation.Rotation(phi_deg=None, sigma_deg=None, fixed=False, support=4.0), None)):
        got = rotation._half_turn(_Pose(), r, DEFAULT, None, None, prior)
        assert got is r and got.fixed == r.fixed and "half_turn_deg" not in got.evidence


def test_an_echoes_pose_of_two_pairs_whose_edges_stay_near_chance_is_refused_whatever_its_evidence():
    # Room 682004 pair 3's twin (light; a hunt on rooms never used before): the echoes lay a
    # quarter turn best (50 %, the next 45 %), 2.5 feature pairs at it and edges 1.4 × chance;
    # its evidence (the pairs + 15 × the pose check, 7.9) leads the features' best explanation,
    # the truth's turn, by 2.4, so the edge rule let it by: 1182 mm off with σ_v 29 mm.
    sp = _twin(682004, 3, "light")
    # (the outline's turns, rot_outline_pairs, off too: its quarter turn back lays the echoes as
    # well and lines up more edges; and the near readings' check, echo_near_readings_mm: it says
    # under 700 mm and nothing but the echoes names it)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_few_pairs_edges=False, rot_outline_pairs=0.0,
                                       echo_near_readings_mm=0.0, echo_near_contrary_edges=0.0))
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is not None and err > max(100.0, 3.0 * sig)
    ev = before.rotation.evidence
    assert DEFAULT.rot_min_pairs <= ev["echo_feature_pairs"] < DEFAULT.echo_confirm_pairs
    assert ev["echo_edges_agreement"] < DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
    assert ev["echo_evidence"] >= ev["echo_best_other_evidence"] + DEFAULT.rot_margin  # it led
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "too few to confirm it" in sol.reason
    assert "%.1f°" % before.rotation_deg in sol.reason


def test_the_few_pairs_edges_check_leaves_other_poses_alone():
    # Its bounds, on a rotation's figures alone: fewer than rot_min_pairs (the edge rule's own
    # business), echo_confirm_pairs or more, edges at the bar, a corroborated or a followed pose,
    # one whose features' best explanation, fixed or not, lies at the same turn (within
    # rot_distinct_deg), a features' pose: all stand. The features' own pose at another turn
    # does not save it.
    def rot(**ev):
        base = {"echo_evidence": 8.0, "echo_feature_pairs": 2.0, "echo_edges_agreement": 0.05,
                "echo_edges_chance": 0.05}
        base.update(ev)
        return rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=2.0,
                                 evidence=base, echo=rotation.echofit.EchoFit(10.0, np.zeros(2), np.eye(3), 0.5),
                                 translation_mm=np.zeros(2))
    assert not rotation._few_pairs_edges(rot(), DEFAULT).fixed  # 2 pairs, edges 1 × chance
    for ev in ({"echo_feature_pairs": DEFAULT.rot_min_pairs - 0.01},
               {"echo_feature_pairs": DEFAULT.echo_confirm_pairs},
               {"echo_edges_agreement": DEFAULT.echo_edge_chance * 0.05},
               {"echo_corroborated": True}, {"echo_followed_from_deg": 12.0},
               {"features_rotation_deg": 10.0 + DEFAULT.rot_distinct_deg},
               {"chosen_deg": 10.0 - DEFAULT.rot_distinct_deg}):
        assert rotation._few_pairs_edges(rot(**ev), DEFAULT).fixed, ev
    for ev in ({"features_rotation_deg": 10.0 + DEFAULT.rot_distinct_deg + 0.5},
               {"chosen_deg": 100.0}):
        assert not rotation._few_pairs_edges(rot(**ev), DEFAULT).fixed, ev
    features = rot()
    features.echo = None
    assert rotation._few_pairs_edges(features, DEFAULT).fixed
    assert rotation._few_pairs_edges(rot(), DEFAULT.replace(echo_few_pairs_edges=False)).fixed


@pytest.mark.parametrize("room, k, key", [(714006, 1, "features_rotation_deg"), (639001, 3, "chosen_deg")])
def test_an_echoes_pose_of_few_pairs_at_the_features_own_turn_stands_though_its_edges_do_not_line_up(
        room, k, key):
    # Two checks on rooms nothing was chosen on (sparse, changed: everything at once), for which
    # the exemption was made (the second after the first): in 714006/1 the features fix 314.6° on
    # 3 pairs, in 639001/3 their best explanation, 25.5° on 2.0 pairs, is refused; the echoes fix
    # their own pose at the same turn (314.7°, 62 % laid, 2.5 pairs at it; 27.4°, 46 %, 2.0),
    # whose edges line up 0 and 1.3 times as often as chance. Right: 23.8 and 16.1 mm off (σ_v
    # 10 and 31 mm), φ 0.2° off. Two readings name the turn; refused, each would be an
    # unanswered pair and no confident wrong one the less.
    sp = changed.room_changed_pairs(room, [k], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    ev = sol.rotation.evidence
    assert DEFAULT.rot_min_pairs <= ev["echo_feature_pairs"] < DEFAULT.echo_confirm_pairs
    assert ev["echo_edges_agreement"] < DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
    assert abs(wrap180(ev[key] - sol.rotation_deg)) <= DEFAULT.rot_distinct_deg
    err, sig = error_and_sigma(sol, sp)
    assert err < 40.0 and abs(wrap180(sol.rotation_deg - sp.truth_rotation_deg)) < 1.0


def test_a_pose_the_net_share_took_whose_edges_stay_near_chance_is_refused_whatever_its_pairs():
    # Room 635012 pair 3's twin (people, the room as it was; development rooms 635000 onwards):
    # the echoes' pose taken by its net share (``_net_lead``) is a half turn, 254.5° against the
    # truth's 74.3°, with 3.5 feature pairs at it and edges 1.1 × chance; it said 867 mm, 2,235 mm
    # off with σ_v 115 mm (26 mm before the sectors' σ). The features' best explanation (266.4°)
    # lies at another turn, so nothing names it but the echoes.
    sp = _twin(635012, 3, "people")
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_net_lead_edges=False))
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is not None and err > max(100.0, 3.0 * sig)
    ev = before.rotation.evidence
    assert ev["echo_net_lead"] and ev["echo_feature_pairs"] >= DEFAULT.echo_confirm_pairs
    assert ev["echo_edges_agreement"] < DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
    assert abs(wrap180(before.rotation_deg - sp.truth_rotation_deg)) > 170.0
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "its pairs may be chance matches" in sol.reason


def test_a_net_lead_pose_whose_edges_clear_the_bar_or_with_the_check_off_stands():
    # Bounds of the net share's case, on a rotation's figures alone: 5 pairs, net lead, edges
    # 1 × chance refused; at echo_edge_chance × chance, or with echo_net_lead_edges off, or
    # without the net lead (5 pairs: not few), it stands.
    def rot(**ev):
        base = {"echo_evidence": 8.0, "echo_feature_pairs": 5.0, "echo_edges_agreement": 0.05,
                "echo_edges_chance": 0.05, "echo_net_lead": True}
        base.update(ev)
        return rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=5.0,
                                 evidence=base, echo=rotation.echofit.EchoFit(10.0, np.zeros(2), np.eye(3), 0.5),
                                 translation_mm=np.zeros(2))
    assert not rotation._few_pairs_edges(rot(), DEFAULT).fixed
    assert rotation._few_pairs_edges(rot(echo_edges_agreement=DEFAULT.echo_edge_chance * 0.05), DEFAULT).fixed
    assert rotation._few_pairs_edges(rot(), DEFAULT.replace(echo_net_lead_edges=False)).fixed
    assert rotation._few_pairs_edges(rot(echo_net_lead=None), DEFAULT).fixed


def test_an_echoes_pose_on_no_pair_is_not_outnumbered_by_the_half_turns_chance_pairs():
    # Room 633003 pair 3, changed (everything at once; development rooms of the rotation's
    # checks, a check of these on them): the echoes fix a pose on no feature pair, 501 mm from the
    # place, 6.2 mm off. Half a turn away a pose keeps 1.9 pairs — more than none — but lines up
    # 3 % of the edges against the answer's 19 %: more pairs count only against an answer that
    # holds rot_min_pairs, so it stands.
    sp = changed.room_changed_pairs(633003, [3], "all", "evaluation")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    assert sol.rotation.support < DEFAULT.rot_min_pairs and sol.l_mm < DEFAULT.rot_half_turn_mm
    err, sig = error_and_sigma(sol, sp)
    assert err < 20.0 and err <= 2.0 * sig


OUTLINE_OFF = DEFAULT.replace(rot_outline_pairs=0.0)


@pytest.mark.parametrize("room, k", [(784812, 0), (779212, 3)])
def test_an_echoes_pose_of_few_pairs_whose_outline_turned_lines_up_more_edges_gives_no_answer(room, k):
    # Unchanged twins of a hunt's sparse rooms (rooms 780200 and 775200 onwards, used since): the
    # echoes fix their own pose on no feature pair (784812/0: a far lead, 180° off, claiming
    # 1,290 mm) and on 2 (779212/3: a tie the edges broke, 92° off, claiming 1,576 mm): 858 and
    # 2,316 mm off with σ_v 10 and 124 mm. Half a turn from the first (the truth) and a quarter
    # turn from the second, one of the range profiles' translations, laid by the echoes, lays
    # 0.477 against 0.489 and 0.602 against 0.544 of them, and lines up 16 % of the features'
    # edges against 6 %, and 25 % against 17 %.
    sp = changed.room_changed_pairs(room, [k], "all", "sparse", unchanged=True)[0][1]
    before = solve(sp.target, sp.current, "robust", cfg=OUTLINE_OFF)
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is not None and err > max(100.0, 3.0 * sig)
    assert before.rotation.evidence["echo_feature_pairs"] < DEFAULT.rot_outline_pairs
    assert abs(wrap180(before.rotation_deg - sp.truth_rotation_deg)) > 60.0
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "from itself turned" in sol.reason
    ev = sol.rotation.evidence
    assert ev["outline_turn_edges"] > ev["outline_edges"]
    assert ev["outline_turn_laid"] >= DEFAULT.rot_outline_min_laid
    assert abs(wrap180(ev["outline_turn_deg"] - before.rotation_deg)) > 60.0
    assert "%.1f°" % ev["outline_turn_deg"] in sol.reason


def test_an_echoes_pose_whose_outline_turned_lines_up_fewer_edges_stands():
    # Room 776203 pair 0's twin (furniture; a hunt's room, used since): the echoes' pose, a tie the
    # edges broke on 2 pairs, 18.8 mm off. A turn of the room's outline lays nearly as many of
    # the echoes (0.548 against 0.551) but lines up fewer of the features' edges (12 % against
    # 24 %): the answer stands, the same with the check on and off.
    sp = _twin(776203, 0, "furniture")
    on, off = solve(sp.target, sp.current, "robust"), solve(sp.target, sp.current, "robust", cfg=OUTLINE_OFF)
    assert on.answerable and on.rotation.echo is not None
    assert on.l_mm == off.l_mm and on.alpha_deg == off.alpha_deg
    err, _sig = error_and_sigma(on, sp)
    assert err < 40.0
    ev = on.rotation.evidence
    assert ev["outline_edges"] > 0.2 and "outline_turn_deg" not in ev
