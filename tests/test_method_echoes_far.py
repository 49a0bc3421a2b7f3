"""Two ways the echoes answer more where people or a moved box stand between the scans.

``rotation._more_translations`` (``echo_more_translations``): where the echoes' fits from the
registration's poses leave the pose undecided, each pose's φ is fitted from its next best
translations too (``ranges.translations``) — what a person or a moved box lays onto a wall can put
the registration's best translation of the true φ on an alias along it. ``rotation._far_lead``
(``echo_far_inliers``, ``echo_far_mm``): an echoes' best pose under ``echo_min_inliers`` taken where
it puts the robot ``echo_far_mm`` or more away, leads every distinct pose by ``echo_margin`` and its
edges reach ``echo_alone_edges`` × chance. Each case is a development room (used ranges 165000,
175000, 180000, 205000 onwards; 435000 onwards); "before" is the rule switched off."""

import math

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve


def _refused_then_right(sp, off):
    """Refused with ``off`` (the config's change) for the echoes' share ("lay at best"); answered
    with the defaults from an echoes' pose within 40 mm and 2σ_v of the truth, φ within 1°: →
    the solve."""
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(**off))
    assert not before.answerable and "lay at best" in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    err, sig = error_and_sigma(sol, sp)
    assert err < 40.0 and err <= 2.0 * sig
    assert abs(wrap180(sol.rotation.phi_deg - sp.truth_rotation_deg)) < 1.0
    return sol


def _more_translations_answer(sp):
    # (the wider search where the echoes would refuse, off too: its grid reaches the same pose)
    sol = _refused_then_right(sp, {"echo_more_translations": 1, "echo_wide_phis": 0})
    ev = sol.rotation.evidence
    # the next translations were fitted, and the pose they found lays what the echoes ask alone
    assert ev["echo_more_starts"] > 0
    assert ev["echo_inliers"] >= DEFAULT.echo_min_inliers
    assert "echo_far_lead" not in ev and "echo_pooled" not in ev
    return sol


def test_people_put_the_true_turns_best_translation_on_an_alias_and_the_next_one_is_the_truth():
    # Room 165005 pair 2 (people): fitted from the registration's best translation of each pose,
    # the echoes lay at best 31 % (168.8°); from the true turn's next translations the fit lays
    # 72 % (true 168.4°, 5.8 feature pairs at it): before no answer, now 5 mm off.
    sp = changed.room_changed_pairs(165005, [2], "people", "evaluation")[0]
    sol = _more_translations_answer(sp)
    assert sol.rotation.evidence["echo_inliers"] > 0.7


def test_a_sparse_rooms_pose_along_its_long_walls_gives_way_to_the_truths_translation():
    # Room 184012 pair 1 (sparse, everything changed): the registration's best translation of the
    # true turn lies along the room's long walls, 978 mm from the truth (its fit lays 48 %); the
    # truth's translation, among the next ones, lays 66 %: before refused, now 5 mm off.
    sp = changed.room_changed_pairs(184012, [1], "all", "sparse")[0]
    _more_translations_answer(sp)


def _far_answer(sp):
    # (the light among poses laid alike, echo_light_under_best, and the net share and the light
    # together, echo_joint_margin, would take the same pose where the far rule does not: all off
    # for "before")
    sol = _refused_then_right(sp, {"echo_far_inliers": 0.0, "echo_light_under_best": 0.0,
                                   "echo_joint_margin": 0.0})
    ev = sol.rotation.evidence
    assert ev["echo_far_lead"] is True
    assert DEFAULT.echo_far_inliers <= ev["echo_inliers"] < DEFAULT.echo_min_inliers
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] >= DEFAULT.echo_margin
    assert ev["echo_far_edges"] >= DEFAULT.echo_alone_edges * ev["echo_edges_chance"]
    assert math.hypot(*sol.rotation.translation_mm) >= DEFAULT.echo_far_mm
    return sol


def test_a_far_pose_the_echoes_lay_under_their_bar_but_well_ahead_with_its_edges_in_place():
    # Room 179001 pair 1 (sparse, everything changed): the echoes' best pose (65.4°, true 65.1°)
    # lays 44 % against 31 % for the next, 1455 mm from the place, no feature pair at it, its
    # edges 9× chance: before refused, now 6 mm off.
    sp = changed.room_changed_pairs(179001, [1], "all", "sparse")[0]
    _far_answer(sp)


def test_a_far_pose_found_among_the_next_translations_is_taken_under_the_bar():
    # Room 439009 pair 1 (sparse, everything changed): from the registration's best translations
    # the echoes lay 30 % at best; from the next ones 50 % at the truth's turn (41.75°), just
    # short of echo_min_inliers, 20 points ahead of the next pose and 1342 mm away, edges 7×
    # chance: before (either rule off) refused, now 9 mm off.
    sp = changed.room_changed_pairs(439009, [1], "all", "sparse")[0]
    _far_answer(sp)
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_more_translations=1,
                                                                         echo_wide_phis=0))
    assert not before.answerable and "lay at best 30 %" in before.reason


def test_a_pose_under_the_far_distance_is_left_to_the_echoes_bar():
    # Room 209014 pair 2 (sparse, everything changed): the echoes' best pose lays 43 %, 12
    # points ahead, edges 7× chance — but puts the robot 584 mm from the place, under echo_far_mm:
    # from that near the room's outline turned lays the echoes as well (the wrong poses so taken
    # on the development rooms said 47–497 mm), so the rule does not take it. With the distance
    # asked of nobody it would be answered. (The light among poses laid alike answers it now —
    # 0.83 at the pose, 27.5 mm off with σ_v 14.1 mm, main at 8dd7979 with that rule —, and so
    # would the net share and the light together, not the far rule: both are off here.)
    sp = changed.room_changed_pairs(209014, [2], "all", "sparse")[0]
    off = {"echo_light_under_best": 0.0, "echo_joint_margin": 0.0}
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(**off))
    assert not sol.answerable and "lay at best 43 %" in sol.reason
    assert "echo_far_lead" not in sol.rotation.evidence
    near = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_far_mm=0.0, **off))
    assert near.answerable and near.rotation.evidence["echo_far_lead"] is True
    assert near.l_mm < DEFAULT.echo_far_mm
