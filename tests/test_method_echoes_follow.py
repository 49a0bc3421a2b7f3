"""Two poses the echoes hold that were refused before: a features' pose of few pairs from which
the echoes move a few degrees to a pose they lay well (``rotation._echoes_follow``,
``echo_follow_deg``), and an echoes' pose no feature pair confirms that leads a distinct runner-up
by less than ``echo_alone_margin`` but whose edges, unlike the runner-up's, are far above chance
(``rotation._edges_alone``, ``echo_alone_edges``). Each case is a development room (rooms 205000
and 275000 onwards, sparse, everything changed); "before" is the rule switched off."""

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve


def _right_echoes_answer(sol, sp, followed=False):
    """The solve answers from an echoes' pose (followed from the features' one, where asked),
    within 2σ and 40 mm of the truth."""
    assert sol.answerable and sol.rotation.echo is not None
    assert ("echo_followed_from_deg" in sol.rotation.evidence) == followed
    err, sig = error_and_sigma(sol, sp)
    assert err <= 2.0 * sig and err < 40.0


def _refused_without(sp, words, **rule_off):
    """The solve with a rule switched off (``rule_off``) refused with ``words`` in its reason
    (None: any); → the solve with every rule."""
    # (the net share and the light together, echo_joint_margin, would answer some of them too)
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_joint_margin=0.0, **rule_off))
    assert not before.answerable
    assert words is None or words in before.reason
    return solve(sp.target, sp.current, "robust")


def _wrong_then_refused(sp, **rule_off):
    """The solve with a rule switched off is confidently wrong (error beyond max(100 mm, 3σ_v));
    with every rule it is refused: → that refused solve."""
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(**{"echo_near_contrary_edges": 0.0, **rule_off}))
    assert before.answerable
    err, sig = error_and_sigma(before, sp)
    assert err > max(100.0, 3.0 * sig)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable
    return sol


def test_echoes_that_move_a_few_degrees_from_a_few_pair_pose_give_the_answer():
    # Room 209009 pair 3: the features fix φ 6.0° off on 3.1 pairs (110.4° against a true
    # 104.4°). Laid from there, the echoes move 6.2° (beyond rot_distinct_deg, 5°) to 104.2° and
    # lay 71 % of each other: before, the pose was refused ("is not where the range profiles
    # fit"); now the echoes' pose is the answer, its φ within 0.5° of the truth and its position
    # within 2σ of it.
    sp = changed.room_changed_pairs(209009, [3], "all", "sparse")[0]
    sol = _refused_without(sp, "is not where the range profiles fit", echo_follow_deg=0.0)
    _right_echoes_answer(sol, sp, followed=True)
    rot = sol.rotation
    moved = abs(wrap180(rot.phi_deg - rot.evidence["echo_followed_from_deg"]))
    assert DEFAULT.rot_distinct_deg < moved <= DEFAULT.echo_follow_deg
    assert abs(wrap180(rot.phi_deg - sp.truth_rotation_deg)) < 0.5


def test_echoes_followed_from_the_features_pose_where_no_pair_confirms_their_own():
    # Room 279003 pair 0: the features' best (208.6°, 2.0 pairs) is 10.4° off the true 198.2°,
    # too few pairs to stand; the echoes' own best, at 198.1° (75 % laid, runner-up 42 %), has no
    # feature pair and no edge predicted, so it was refused as unconfirmed, and the features'
    # pose after it. Laid from the features' pose the echoes go to that same pose: followed, the
    # answer is within 2σ and 40 mm of the truth. It says 646 mm, and there no edge of either
    # scan lines up with the other's: the floor of the edges within echo_floor_edges_mm (1 ×
    # chance) refuses it now — the one right echoes' answer of 4,101 measured it costs (config.py)
    # —, so the follow is shown with the floor off.
    sp = changed.room_changed_pairs(279003, [0], "all", "sparse")[0]
    # (the net share and the light together, echo_joint_margin, would take the echoes' own
    # pose, the same, before the follow: off; so is the near readings' check, which refuses it
    # as the floor does: no pair, no edge, the features' evidence at it below another turn's)
    floor_off = DEFAULT.replace(echo_floor_edges=0.0, echo_joint_margin=0.0, echo_near_readings_mm=0.0)
    before = solve(sp.target, sp.current, "robust", cfg=floor_off.replace(echo_follow_deg=0.0))
    assert not before.answerable
    sol = solve(sp.target, sp.current, "robust", cfg=floor_off)
    _right_echoes_answer(sol, sp, followed=True)
    assert abs(wrap180(sol.rotation.phi_deg - sp.truth_rotation_deg)) < 1.0
    assert DEFAULT.echo_near_edges_mm <= sol.l_mm < DEFAULT.echo_floor_edges_mm
    floored = solve(sp.target, sp.current, "robust")
    assert not floored.answerable and "the features' edges line up only 0.0 times" in floored.reason


def test_no_follow_beyond_its_reach():
    # The same pair with echo_follow_deg below the 10.5° the echoes moved: refused as before.
    sp = changed.room_changed_pairs(279003, [0], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust",
                cfg=DEFAULT.replace(echo_follow_deg=10.0, echo_joint_margin=0.0))
    assert not sol.answerable
    assert "is not where the range profiles fit" in sol.reason


def test_an_echoes_pose_alone_whose_edges_are_far_above_chance_and_the_runner_ups_are_not():
    # Room 209007 pair 2: the echoes' best pose (219.9°, true 220.0°) lays 65 % of them, the
    # runner-up a quarter turn away (128.8°) 47 %: a lead of 0.19, under echo_alone_margin (0.2),
    # and no feature pair at it, so it was refused. Its edges predict the other scan's 16.7 % of
    # the time where chance gives 2.0 % (8×, over echo_alone_edges); the runner-up's predict none
    # (under echo_edge_chance × chance): the quarter turn moves no edge into place.
    sp = changed.room_changed_pairs(209007, [2], "all", "sparse")[0]
    sol = _refused_without(sp, "does not lead the next pose", echo_alone_edges=0.0)
    _right_echoes_answer(sol, sp)
    ev = sol.rotation.evidence
    assert ev["echo_edges_agreement"] >= DEFAULT.echo_alone_edges * ev["echo_edges_chance"]
    assert ev["echo_alternative_edges_agreement"] < DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] < DEFAULT.echo_alone_margin


def test_a_runner_up_whose_edges_stand_too_keeps_the_refusal():
    # Room 209005 pair 2: the echoes' best (217.4°, 70 %) leads a quarter turn (125.0°, 55 %) by
    # 0.16; its edges are 6.7× chance, but the runner-up's are 3.5× (over echo_edge_chance, 2):
    # the edges do not tell the two apart, and the pose stays refused — unless the line sensors
    # do (echo_light_best, off here): they read the best alike and the quarter turn not, and
    # the answer is the best's, 2.3 mm off with σ_v 4.3 mm.
    sp = changed.room_changed_pairs(209005, [2], "all", "sparse")[0]
    # (the net share and the light together, echo_joint_margin, read the light too: off)
    sol = solve(sp.target, sp.current, "robust",
                cfg=DEFAULT.replace(echo_light_best=0.0, echo_joint_margin=0.0))
    assert not sol.answerable
    ev = sol.rotation.evidence
    assert ev["echo_alternative_edges_agreement"] >= DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
    assert ev["echo_edges_agreement"] >= DEFAULT.echo_alone_edges * ev["echo_edges_chance"]
    assert "does not lead the next pose" in sol.reason
    lit = solve(sp.target, sp.current, "robust")
    assert lit.answerable and lit.rotation.evidence["echo_light_ok"] is True
    err, sig = error_and_sigma(lit, sp)
    assert err < 40.0 and err <= 2.0 * sig


def test_an_echoes_pose_alone_refused_where_the_runner_up_moves_the_edges_into_place():
    # Room 169006 pair 0, unchanged twin (sparse; a development room, since used): the echoes'
    # best pose (262.8°) lays 81 % of them and leads the next (353.8°, 58 %) by 0.23, past
    # echo_alone_margin, with no feature pair at it and the features' best (255.5°) 7° away: the
    # answer was a quarter turn, 1791 mm off with σ_v 7.3 mm. The runner-up — the truth, 353.25° —
    # moves 39 % of the edges into place against the best's 9 % (chance 2.3 %): refused.
    _c, sp = changed.room_changed_pairs(169006, [0], "all", "sparse", unchanged=True)[0]
    # (with the outline's turns, rot_outline_pairs, off: the truth's quarter turn refuses it too)
    sol = _wrong_then_refused(sp, echo_alone_alt_edges=0.0, rot_outline_pairs=0.0)
    ev = sol.rotation.evidence
    assert ev["echo_alternative_edges_agreement"] >= ev["echo_edges_agreement"]
    assert abs(wrap180(ev["echo_alternative_deg"] - sp.truth_rotation_deg)) < 1.0
    assert "moves more of the edges into place" in sol.reason


def test_a_runner_up_with_as_many_edges_does_not_refuse():
    # Room 209007 pair 0 (sparse, everything changed): the echoes' best (71.0°, true 70.9°) lays
    # 80 % and its runner-up (159.9°) 54 %; the edges of the two predict 13 of 84 alike (15.5 %,
    # chance 1.8 %): a tie is no evidence for the runner-up, and the answer stands.
    sp = changed.room_changed_pairs(209007, [0], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust")
    _right_echoes_answer(sol, sp)
    ev = sol.rotation.evidence
    assert abs(ev["echo_alternative_edges_agreement"] - ev["echo_edges_agreement"]) < 1e-9


def test_an_echoes_pose_alone_needs_its_edges_well_above_chance():
    # Room 285007 pair 0 (people, evaluation's rooms): the echoes' best pose (61.9°) lays 52 % and
    # leads the next (203.7°, 31 %) by 0.21, with no feature pair at it and the features' best
    # (187.0°) far from it; the truth is 150.1°. Its edges predict 13.5 % where chance gives
    # 5.2 % (2.6×): over echo_edge_chance (2), so it passed as confirmed, and the answer was
    # 1647 mm off with σ_v 7 mm. On rooms 160000–304999 (15 ranges, 9,000 scans) every right
    # echoes' answer of this kind had edges 3.6× chance or more (or evidence leading by
    # rot_margin). A pose alone now needs echo_alone_edges (3) × chance, else its evidence must
    # lead: refused.
    sp = changed.room_changed_pairs(285007, [0], "people", "evaluation")[0]
    # (the half turn's check, rot_half_turn_pairs, the outline's turns, rot_outline_pairs, and the
    # near pose's pairs and light, echo_near_pairs, refuse it too: off with the two)
    sol = _wrong_then_refused(sp, echo_alone_edges=0.0, echo_near_edges=0.0, rot_half_turn_pairs=0.0,
                              rot_outline_pairs=0.0, echo_near_pairs=0.0)
    ev = sol.rotation.evidence
    assert (DEFAULT.echo_edge_chance * ev["echo_edges_chance"] <= ev["echo_edges_agreement"]
            < DEFAULT.echo_alone_edges * ev["echo_edges_chance"])
    assert "is not one the features confirm" in sol.reason


def test_a_confident_wrong_few_pair_pose_whose_echoes_go_to_the_truth_is_answered_from_there():
    # A held-out check's sparse room 214013 pair 2 (used since): the features fix a pose 6.1° off
    # on 3.7 pairs, 333 mm from the truth with σ_v 76 mm — confidently wrong while nothing refused
    # it (echo_refine_refutes off). Laid from it the echoes move 6.4° to the truth and lay 53 %:
    # refused with the echoes' refusal alone, answered with them followed, within 2σ and 40 mm.
    sp = changed.room_changed_pairs(214013, [2], "all", "sparse")[0]
    plain = DEFAULT.replace(echo_refine_refutes=False, echo_near_share=0.0, echo_follow_deg=0.0)
    before = solve(sp.target, sp.current, "robust", cfg=plain)
    err, sig = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is None and err > max(100.0, 3.0 * sig)
    # (the echoes' search after the refusal, echo_after_refusal, off: it answers from the echoes'
    # own pose too, 12.4 mm off with σ_v 8.3 mm)
    refused = solve(sp.target, sp.current, "robust",
                    cfg=DEFAULT.replace(echo_follow_deg=0.0, echo_after_refusal=False))
    assert not refused.answerable
    sol = solve(sp.target, sp.current, "robust")
    _right_echoes_answer(sol, sp, followed=True)
