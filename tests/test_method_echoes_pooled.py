"""An echoes' best pose that lays fewer of the echoes than ``echo_min_inliers`` asks, but
``echo_pooled_inliers`` or more, taken where the features at it confirm it — ``echo_confirm_pairs``
consistent pairs matched there and edges ``echo_alone_edges`` times chance or more
(``rotation._pooled``): people and a moved box take a share of the echoes a pose lays, the features
that stayed still say where it is. And a features' fit a few degrees from the chosen one at the
same place counted as its neighbour, whose distance joins σ_φ, not as the alternative it must
outvote (``rotation._choose``, ``rot_near_deg``, ``rot_near_mm``). Each case is a development
room (rooms 325000, 345000 and 355000 onwards; 180000 onwards, used before); "before" is the rule
switched off (``echo_pooled_inliers`` 0, ``rot_near_deg`` = ``rot_distinct_deg``)."""

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import position_sigma_mm
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.solve import solve


def _pooled_answer(sp):
    """Refused with the rule off ("lay at best …"), answered with it from the echoes' pose,
    within 2σ_v and 40 mm of the truth: → the solve."""
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_pooled_inliers=0.0))
    assert not before.answerable
    assert "lay at best" in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    ev = sol.rotation.evidence
    assert ev["echo_pooled"] is True
    assert DEFAULT.echo_pooled_inliers <= ev["echo_inliers"] < DEFAULT.echo_min_inliers
    assert ev["echo_feature_pairs"] >= DEFAULT.echo_confirm_pairs
    assert ev["echo_pooled_edges"] >= DEFAULT.echo_alone_edges * ev["echo_edges_chance"]
    _dl, _da, err = errors_vs_truth(sol.l_mm, sol.alpha_deg, sp.truth_l_mm, sp.truth_alpha_deg)
    sig = position_sigma_mm(sol.l_mm, sol.uncertainty.get("l_sigma_mm"),
                            sol.uncertainty.get("alpha_sigma_deg"))
    assert err < 40.0 and err <= 2.0 * sig
    assert abs(wrap180(sol.rotation.phi_deg - sp.truth_rotation_deg)) < 1.0
    return sol


def test_people_take_the_echoes_and_the_features_at_the_pose_confirm_it():
    # Room 345002 pair 0 (people): two people hide part of the room; the echoes' best pose
    # (260.6°, true 260.5°) lays 40 % of them, under echo_min_inliers (0.5), while the features'
    # own best (68.7°, 3.0 pairs) is a wrong rotation too weak to stand. At the echoes' pose
    # 3.9 pairs match and the edges predict the other scan's 26 % of the time where chance gives
    # 5.7 % (4.6×): refused before, now answered 9 mm off.
    sp = changed.room_changed_pairs(345002, [0], "people", "evaluation")[0]
    _pooled_answer(sp)


def test_everything_changed_and_the_pose_the_features_name_is_the_echoes_best():
    # Room 358005 pair 3 (everything changed): the echoes' best (46.5°, true 46.2°) lays 47 %;
    # 3.9 pairs at it, edges 5× chance. Before, no answer (the features' two rotations 16°
    # apart, and the echoes under their bar); now 10 mm off.
    sp = changed.room_changed_pairs(358005, [3], "all", "evaluation")[0]
    _pooled_answer(sp)


def test_an_echoes_pose_under_the_bar_with_no_pair_at_it_stays_refused():
    # Room 184012 pair 1 (sparse, everything changed; a used development room): the echoes'
    # best pose lays 48 % and its edges are 7× chance, but no feature pair matches at it — and
    # it puts the robot 978 mm from where it is (φ within 0.4°, C − T along the room's long
    # walls). The pairs are what the rule asks first: refused, as before.
    sp = changed.room_changed_pairs(184012, [1], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable
    assert "lay at best" in sol.reason
    ev = sol.rotation.evidence
    assert DEFAULT.echo_pooled_inliers <= ev["echo_inliers"] < DEFAULT.echo_min_inliers
    assert "echo_pooled" not in ev


def test_a_fit_a_few_degrees_away_at_the_same_place_is_a_neighbour_not_an_alternative():
    # Room 326006 pair 2 (furniture moved): the features' best fit (81.5°, 5.5 pairs; true 79.8°)
    # and a second one 5.0° away (76.5°, 4.5 pairs) whose C − T lies 120 mm from it — the same
    # place, two fixed points of other pairs — were weighed as two rotations, within rot_margin
    # of each other: no answer. Within rot_near_deg (7°) and rot_near_mm (250 mm) the second is
    # the first's neighbour: their distance joins σ_φ (near_spread_deg), the alternative to
    # outvote is the next fit beyond, and the pose (refined by the echoes, 62 % laid) answers
    # within 2σ and 40 mm of the truth.
    sp = changed.room_changed_pairs(326006, [2], "furniture", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(rot_near_deg=DEFAULT.rot_distinct_deg))
    assert not before.answerable
    assert "two rotations explain the scans about equally well" in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable
    ev = sol.rotation.evidence
    assert DEFAULT.rot_distinct_deg < ev["near_spread_deg"] <= DEFAULT.rot_near_deg
    assert ev["evidence"] - ev["alternative_evidence"] >= DEFAULT.rot_margin
    _dl, _da, err = errors_vs_truth(sol.l_mm, sol.alpha_deg, sp.truth_l_mm, sp.truth_alpha_deg)
    sig = position_sigma_mm(sol.l_mm, sol.uncertainty.get("l_sigma_mm"),
                            sol.uncertainty.get("alpha_sigma_deg"))
    assert err < 40.0 and err <= 2.0 * sig


def test_a_neighbour_whose_place_lies_farther_stays_the_alternative():
    # The same pair with rot_near_mm below the 120 mm between the two fits' C − T: the second
    # fit is the alternative again, and no answer.
    sp = changed.room_changed_pairs(326006, [2], "furniture", "evaluation")[0]
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(rot_near_mm=100.0))
    assert not sol.answerable
    assert "two rotations explain the scans about equally well" in sol.reason
