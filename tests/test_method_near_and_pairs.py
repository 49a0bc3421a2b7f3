"""Checks of an answer against what it rests on: the echoes a pose lays against the distance it
claims (``rotation._near_check``), the features' edges at an echoes' pose that claims to be near
(``rotation._near_edges``), the feature pairs at an echoes' pose as a second reading of its
C − T (``rotation._disagreement`` from ``echo_disagreement_pairs``), and two echoes' poses alike
told apart by the features' edges (``rotation._edges_break_tie``)."""

import math

import numpy as np

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method import echofit
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve


def _confident_wrong(sol, sp):
    err, sig = error_and_sigma(sol, sp)
    return err > max(100.0, 3.0 * sig)


def _square_room_cloud(half_mm=1500.0, step_deg=1.0):
    """A scan's cloud at the middle of a square room: the nearest wall along every bearing."""
    from types import SimpleNamespace
    th = np.radians(np.arange(0.0, 360.0, step_deg))
    r = half_mm / np.maximum(np.abs(np.cos(th)), np.abs(np.sin(th)))
    scan = SimpleNamespace(ranges_mm=r, range_step_deg=step_deg, max_mm=6000.0)
    return echofit.cloud(scan, DEFAULT)


def test_the_echoes_laid_at_a_pose_as_it_stands():
    # A cloud laid on itself at the identity pose: every point on itself (residual 0, within the
    # last stage's cut-off and reach) → 1. Moved 1 m along x: the points of the two walls across
    # x — the bearings within 45° of ±x, 180 of the 360, half the cloud — lie 1 m off their walls,
    # beyond the 80 mm cut-off; only the walls along x can keep theirs (sliding along the wall),
    # and not those slid past the corner → above 0, at most 0.5. Moved 10 m, nothing is within
    # the 150 mm reach → 0.
    c = _square_room_cloud()
    assert echofit.laid(c, c, 0.0, [0.0, 0.0]) == 1.0
    moved = echofit.laid(c, c, 0.0, [1000.0, 0.0])
    assert 0.0 < moved <= 0.5
    assert echofit.laid(c, c, 0.0, [10000.0, 0.0]) == 0.0
    # a quarter turn of a square room is the same room
    assert echofit.laid(c, c, 90.0, [0.0, 0.0]) > 0.95


def test_a_pose_that_says_near_yet_lays_few_echoes_is_refused():
    # Development room 166014 pair 3 (furniture, evaluation's rooms): the features fix φ 3° off on
    # 3.0 pairs and place the robot 83 mm from the place when it is 1309 mm away (σ_v 45 mm); the
    # echoes laid at that pose lay 44 % of each other, where the right answers of the development
    # rooms laid 63 % or more already at 0.3–0.45 m. The bar at 83 mm: 0.55 − 0.35 × 0.083 = 0.521.
    sp = changed.room_changed_pairs(166014, [3], "furniture", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_near_share=0.0, echo_near_contrary_edges=0.0))
    assert before.answerable and _confident_wrong(before, sp)
    # (the echoes' search after the refusal, echo_after_refusal, off: it answers from the echoes'
    # own pose, 1302 mm with σ_v 1374 mm — not confidently wrong, below)
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_after_refusal=False))
    assert not sol.answerable and sol.rotation.echo is None
    ev = sol.rotation.evidence
    bar = DEFAULT.echo_near_share - DEFAULT.echo_near_share_per_m * before.l_mm / 1000.0
    assert ev["echo_laid_at_answer"] < bar
    assert "puts the robot" in sol.reason and "from so near" in sol.reason
    after = solve(sp.target, sp.current, "robust")
    assert not after.answerable or not _confident_wrong(after, sp)


def test_two_pairs_at_an_echoes_pose_join_its_sigma_where_they_disagree():
    # Room 234007 pair 1 (sparse, everything changed; a verdict room, since used): the echoes fix
    # φ right (0.4° off) and lay 71 % of each other, but a box turned in place pulls their C − T
    # 100 mm off with σ_v 11.5 mm. The features' fit at that pose holds 2.0 pairs and reads C − T
    # about 100 mm from the echoes' — beyond echo_conflict_sigmas of the two σ —; from
    # echo_disagreement_pairs (1.5) pairs on, not only from rot_few_pairs (3), its difference joins
    # the answer's σ, which then covers the error. The answer itself (the echoes' C − T) is the same.
    sp = changed.room_changed_pairs(234007, [1], "all", "sparse")[0]
    # (the sectors' σ, echo_leave_sectors, widens it too — without one sector the echoes move
    # 83 mm, σ_l 7.6 → 41 mm —: off with the pairs' reading)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_disagreement_pairs=DEFAULT.rot_few_pairs, echo_leave_sectors=0))
    assert before.answerable and before.rotation.echo is not None and _confident_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert (sol.l_mm, sol.alpha_deg) == (before.l_mm, before.alpha_deg)
    ev = sol.rotation.evidence
    assert DEFAULT.echo_disagreement_pairs <= ev["echo_feature_pairs"] < DEFAULT.rot_few_pairs
    err, sig = error_and_sigma(sol, sp)
    _e0, sig0 = error_and_sigma(before, sp)
    assert not _confident_wrong(sol, sp) and err <= 2.0 * sig
    # the difference joined along its direction: σ_v² grows by about |diff|² ≈ (100 mm)²
    assert sig >= math.hypot(sig0, 0.8 * ev["echo_disagreement_mm"])


def test_two_echoes_poses_alike_are_told_apart_by_the_features_edges():
    # Development sparse room 169012 pair 0 (everything changed): the echoes lay 74 % of each
    # other at 164.3° and 70 % at its half turn, 344.5° — within echo_margin, so before no
    # answer (the features too are split: 2.8 pairs against 2.0). At the best, 2.8 consistent
    # pairs and edges predicted 36 % of the time, 14 × the 2.6 % a pose unrelated to the scans
    # gets by chance; at the half turn under echo_edge_chance × chance. The features' edges break
    # the tie: the answer is the best's, 5 mm off, with the truth within 2σ.
    sp = changed.room_changed_pairs(169012, [0], "all", "sparse")[0]
    # (the echoes' net share, echo_net_share, the line sensors' word, echo_light_best and
    # echo_light_two_poses, and the two together, echo_joint_margin, off before too: each takes the
    # best here as well)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_tiebreak_edges=0.0, echo_net_share=0.0, echo_light_best=0.0,
                                       echo_joint_margin=0.0, echo_light_two_poses=False))
    assert not before.answerable and "fit two poses about equally well" in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    ev = sol.rotation.evidence
    assert ev["echo_edges_tiebreak"] is True
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] < DEFAULT.echo_margin
    assert ev["echo_feature_pairs"] >= DEFAULT.rot_min_pairs
    assert ev["echo_edges_agreement"] >= DEFAULT.echo_tiebreak_edges * ev["echo_edges_chance"]
    err, sig = error_and_sigma(sol, sp)
    assert err < 20.0 and err <= 2.0 * sig


def _edges_times_chance(ev):
    return ev["echo_near_edges"] / ev["echo_near_edges_chance"]


def test_an_echoes_pose_that_says_near_yet_moves_no_edge_into_place_is_refused():
    # Development room 320001 pair 0 (people; the same in its unchanged twin): the echoes lay
    # 63 % of each other best at a turn that puts the robot 135 mm from the place, when it is
    # 1173 mm away — a 1038 mm error with σ_v 159 mm. The near check passes it (0.55 − 0.35 ×
    # 0.135 = 0.50 < 0.63), but at that pose the features' edges predict each other's not once
    # (chance: 4.8 %): from 135 mm the things that stayed would line up.
    sp = changed.room_changed_pairs(320001, [0], "people", "evaluation")[0]
    # (the half turn's check, rot_half_turn_pairs, and the near pose's pairs and light,
    # echo_near_pairs, refuse it too: off with the two)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_near_edges=0.0, echo_floor_edges=0.0, rot_half_turn_pairs=0.0,
                                       echo_near_pairs=0.0))
    assert before.answerable and before.rotation.echo is not None and _confident_wrong(before, sp)
    assert before.l_mm < DEFAULT.echo_near_edges_mm
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and sol.rotation.echo is None
    assert _edges_times_chance(sol.rotation.evidence) < DEFAULT.echo_near_edges
    assert "the features' edges line up only" in sol.reason and "from so near" in sol.reason


def test_the_near_edges_bar_holds_just_under_its_multiple():
    # Room 320007 pair 3 (people): the echoes' pose says 304 mm, truth 1245 mm (1431 mm off);
    # its edges line up 2.6 × chance — the nearest of the wrong near poses to the bar of 3 —
    # where every right echoes' answer under 320 mm on the twelve ranges measured had 5.3 × or
    # more. A bar at 2.5 lets it through; at 3 it is refused.
    sp = changed.room_changed_pairs(320007, [3], "people", "evaluation")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable
    ratio = _edges_times_chance(sol.rotation.evidence)
    assert 2.5 < ratio < DEFAULT.echo_near_edges
    # (the half turn's check, rot_half_turn_pairs, and the near pose's pairs and light,
    # echo_near_pairs, refuse it too: off for the lower bar's answer)
    lower = solve(sp.target, sp.current, "robust",
                  cfg=DEFAULT.replace(echo_near_edges=2.5, rot_half_turn_pairs=0.0, echo_near_pairs=0.0))
    assert lower.answerable and _confident_wrong(lower, sp)


def test_a_right_near_echoes_answer_keeps_its_edges_above_the_bar():
    # The other side: the near check of the edges must not refuse a right near answer. Room
    # 303005 pair 2 (people): the echoes' answer says 298 mm and is 10.7 mm off, its edges 5.3 ×
    # chance — the lowest of the right ones under 320 mm on the ranges measured.
    sp = changed.room_changed_pairs(303005, [2], "people", "evaluation")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    assert sol.l_mm < DEFAULT.echo_near_edges_mm
    assert _edges_times_chance(sol.rotation.evidence) >= DEFAULT.echo_near_edges
    err, sig = error_and_sigma(sol, sp)
    assert err < 40.0 and err <= 2.0 * sig


def test_an_echoes_pose_the_features_outvote_needs_its_edges_well_above_chance():
    # Verdict room 315014 pair 1 (people; used since): the echoes lay a half turn of the room
    # best, 61 % against 39 %, with 2.0 consistent pairs at it and its edges predicting 12.4 %
    # where chance gives 4.8 % (2.6 ×): above echo_edge_chance (2), so it passed as confirmed —
    # 1611 mm off with σ_v 10 mm —, though the features' evidence at it (7.5) is below their own
    # fit 174° away (8.0, 12° from the truth). Outvoted by the features, such a pose counts its
    # edges only from echo_alone_edges (3) × chance, as a pose with no pair at all does: refused.
    sp = changed.room_changed_pairs(315014, [1], "people", "evaluation")[0]
    # (the near readings' check, echo_near_readings_mm, refuses it as well: each rule is tested
    # alone)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_outvoted_edges=False, echo_near_readings_mm=0.0,
                                       echo_near_contrary_edges=0.0))
    assert before.answerable and before.rotation.echo is not None and _confident_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and sol.rotation.echo is None
    ev = sol.rotation.evidence
    assert ev["echo_outvoted"] is True
    assert ev["echo_evidence"] < ev["echo_best_other_evidence"]
    assert DEFAULT.rot_min_pairs <= ev["echo_feature_pairs"] < DEFAULT.rot_few_pairs
    ratio = ev["echo_edges_agreement"] / ev["echo_edges_chance"]
    assert DEFAULT.echo_edge_chance <= ratio < DEFAULT.echo_alone_edges
    assert "is not one the features confirm" in sol.reason


def test_an_echoes_pose_under_a_metre_whose_edges_line_up_less_than_by_chance_is_refused():
    # Verdict room 353010 pair 3 (everything changed; used since): the features fix a half turn
    # on 6 pairs and the echoes, laid from it, refine it to a pose 401 mm from the place, when the
    # truth is 1078 mm away — 727 mm off with σ_v 14 mm. It says more than echo_near_edges_mm
    # (350), so the near bar of 3 × chance does not ask; at that pose the features' edges line up
    # 0.5 × as often as at a pose unrelated to the scans: under echo_floor_edges (1) within
    # echo_floor_edges_mm (800). Its unchanged twin is answered right at the true turn.
    both = changed.room_changed_pairs(353010, [3], "all", "evaluation", unchanged=True)[0]
    sp, twin = both
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_floor_edges=0.0))
    assert before.answerable and before.rotation.echo is not None and _confident_wrong(before, sp)
    assert DEFAULT.echo_near_edges_mm <= before.l_mm < DEFAULT.echo_floor_edges_mm
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and sol.rotation.echo is None
    assert _edges_times_chance(sol.rotation.evidence) < DEFAULT.echo_floor_edges
    assert "the features' edges line up only" in sol.reason and "from under 800 mm" in sol.reason
    right = solve(twin.target, twin.current, "robust")
    assert right.answerable and not _confident_wrong(right, twin)


def test_a_right_echoes_answer_under_a_metre_with_few_edges_in_place_stands():
    # The other side of the floor: room 175014 pair 1 (people): the echoes' answer says 451 mm
    # and is 4 mm off; its edges line up 1.45 × chance — above the floor of 1 (a bar of 1.5 out
    # to 600 mm would have refused it, and one other right answer of the 4,101 measured).
    sp = changed.room_changed_pairs(175014, [1], "people", "evaluation")[0]
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    assert DEFAULT.echo_near_edges_mm <= sol.l_mm < DEFAULT.echo_floor_edges_mm
    ratio = _edges_times_chance(sol.rotation.evidence)
    assert DEFAULT.echo_floor_edges <= ratio < 1.5
    err, sig = error_and_sigma(sol, sp)
    assert err < 40.0 and err <= 2.0 * sig


def test_two_positions_of_one_turn_the_edges_chose_between_join_the_sigma_along_their_line():
    # Closed form: the chosen pose at C − T (800, −600) mm, the runner-up of the same turn at
    # (−200, −600): the difference (1000, 0) joins the covariance as its outer product, so σ_x
    # grows from the fit's 2 mm to √(2² + 1000²) and σ_y stays 3 mm. A smaller second reading
    # already there (the features' pairs, 100 mm) gives way to the larger; a larger one stays.
    from omnihoming.method import rotation
    cov = np.diag([1e-6, 4.0, 9.0])
    scale = DEFAULT.echo_sigma_scale ** 2
    chosen = echofit.EchoFit(10.0, np.array([800.0, -600.0]), cov, 0.54,
                             disagreement_mm=np.array([0.0, 100.0]))
    alt = echofit.EchoFit(10.4, np.array([-200.0, -600.0]), cov, 0.50)
    rotation._tie_spread(chosen, alt)
    got = chosen.d_cov(DEFAULT)
    assert got[0, 0] == 4.0 * scale + 1000.0 ** 2 and got[1, 1] == 9.0 * scale
    assert got[0, 1] == 0.0
    wide = echofit.EchoFit(10.0, np.array([800.0, -600.0]), cov, 0.54,
                           disagreement_mm=np.array([0.0, 1500.0]))
    rotation._tie_spread(wide, alt)
    assert list(wide.disagreement_mm) == [0.0, 1500.0]


def test_the_bench_pair_whose_edges_chose_between_two_positions_of_one_turn_says_how_wide():
    # The bench's aligned pairs, room 20308 pair 1 (not turned; truth 1374 mm at 332.5°): the
    # echoes lay 54 % at 0.7° and 50 % at 1.1°, their C − T 1 m apart along a wall; the edges
    # line up 4 × chance at the first and under 1 × at the second, so they broke the tie, and
    # the answer (1035 mm) was 401 mm off with σ_v 5 mm — the truth lies 400 mm beyond it along
    # the same wall. With the two positions' difference in σ the answer stands, within 2σ.
    from omnihoming.bench import core
    sp = core._light(core._render_room((20308, 300.0, 1500.0))[1])
    # (the feature pairs' answer joins an echoes' pose whose σ no disagreement widened, so
    # before takes the echoes' C − T alone, as the answer with the spread does: echo_join_pairs 0)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_tie_spread=False, echo_join_pairs=0))
    assert before.answerable and before.rotation.evidence.get("echo_edges_tiebreak") is True
    assert _confident_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.l_mm == before.l_mm
    ev = sol.rotation.evidence
    assert abs(ev["echo_deg"] - ev["echo_alternative_deg"]) <= DEFAULT.rot_distinct_deg
    assert ev["echo_tie_spread_mm"] > DEFAULT.echo_distinct_mm
    l, a = sp.truth_l_mm, math.radians(sp.truth_alpha_deg)
    truth = np.array([l * math.cos(a), l * math.sin(a)])
    # the error along the two positions' line is within 2σ of the answer's C − T covariance
    d = np.asarray(sol.rotation.echo.d_mm, float) - truth
    assert float(d @ np.linalg.solve(sol.rotation.echo.d_cov(DEFAULT), d)) <= 4.0


def test_a_few_pair_turn_fixed_only_to_a_few_degrees_is_refused():
    # Verdict room 351013 pair 0 (furniture; used since): the features fix a quarter turn of the
    # room on 3.5 pairs, with other pairs' fixed point about as well supported 4° away, so σ_φ is
    # 4.4°; the echoes laid from it stay (43 %), and the answer was 1262 mm off with σ_v 109 mm.
    # At rot_max_sigma_few_deg (3.5°) or more such a pose is refused; every right features'
    # answer of few pairs on the ranges measured had σ_φ 3.1° at most.
    sp = changed.room_changed_pairs(351013, [0], "furniture", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(rot_max_sigma_few_deg=0.0))
    assert before.answerable and before.rotation.echo is None and _confident_wrong(before, sp)
    assert before.rotation.support < DEFAULT.rot_decisive_pairs
    assert before.rotation.sigma_deg >= DEFAULT.rot_max_sigma_few_deg
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable
    assert "fixes the rotation only to" in sol.reason


def test_an_echoes_pose_that_says_near_asks_more_of_its_fitted_share():
    # Development room 389005 pair 1 (sparse, everything changed): an echoes' pose with no pair
    # says 119 mm when the truth is 314 mm away — 201 mm off with σ_v 9 mm. Its fitted share,
    # 0.514, clears the near check's bar for a pose as it stands, 0.55 − 0.35 × 0.119 = 0.508, by
    # 0.006; an echoes' pose's bar is echo_near_share_fitted (0.05) higher.
    sp = changed.room_changed_pairs(389005, [1], "all", "sparse")[0]
    # (the sectors' σ, echo_leave_sectors, widens it too — one sector left out moves it 200 mm —,
    # and the near pose's pairs and light, echo_near_pairs, refuse it: off with the fitted bar)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_near_share_fitted=0.0, echo_leave_sectors=0,
                                       echo_near_pairs=0.0))
    assert before.answerable and before.rotation.echo is not None and _confident_wrong(before, sp)
    l_m = before.l_mm / 1000.0
    bar = DEFAULT.echo_near_share - DEFAULT.echo_near_share_per_m * l_m
    laid = before.rotation.evidence["echo_laid_at_answer"]
    assert bar <= laid < bar + DEFAULT.echo_near_share_fitted
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "from so near they would lay" in sol.reason


def test_a_corroborated_echoes_pose_whose_runner_up_lines_up_more_edges_is_refused():
    # Development room 398000 pair 1, unchanged twin (everything-changed set): the echoes lay a
    # quarter turn of the room best, 51 % against 43 % at the truth (within echo_margin), and the
    # features' refused best explanation (307.4°) agrees with it: corroborated, it was answered
    # 1703 mm off with σ_v 8 mm. At it the features' edges line up 2.1 × chance, at the runner-up
    # — the truth — 6.3 ×: over echo_tiebreak_edges (3) and more than the best's, so the edges
    # would break the tie the other way; refused.
    sp = changed.room_changed_pairs(398000, [1], "all", "evaluation", unchanged=True)[0][1]
    # (echo_net_behind and echo_near_readings_mm off too: net of what each reads through the
    # target's walls the truth leads, and nothing but the echoes names the quarter turn under
    # 700 mm, so those checks refuse it as well; each rule is tested alone)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_runner_up_edges=False, echo_net_behind=False,
                                       echo_near_readings_mm=0.0, echo_near_contrary_edges=0.0))
    assert before.answerable and before.rotation.evidence.get("echo_corroborated") is True
    assert _confident_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "lines up more of the features' edges" in sol.reason
    from omnihoming.method import rotation
    from omnihoming.method.solve import as_arrays
    ev = sol.rotation.evidence
    _e, chance = rotation.edges_at(as_arrays(sp.target), as_arrays(sp.current), 0.0, [0.0, 0.0], DEFAULT)
    other, mine = ev["echo_alternative_edges_agreement"], ev["echo_edges_agreement"]
    assert mine < DEFAULT.echo_tiebreak_edges * chance <= other


def test_an_echoes_pose_barely_ahead_of_another_turn_that_lines_up_more_edges_is_refused():
    # Development room 401007 pair 0 (furniture; the same in its twin): the echoes lay a quarter
    # turn of the room at 55 % and the truth at 43 % — a lead of 0.13, under echo_alone_margin —
    # with the features' edges 2.3 × chance at the quarter turn and 3.2 × at the truth. It was
    # answered 851 mm off with σ_v 15 mm.
    sp = changed.room_changed_pairs(401007, [0], "furniture", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_runner_up_edges=False))
    assert before.answerable and before.rotation.echo is not None and _confident_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "the next lines up more of the features' edges" in sol.reason
    ev = sol.rotation.evidence
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] < DEFAULT.echo_alone_margin
    assert ev["echo_alternative_edges_agreement"] > ev["echo_edges_agreement"]


def test_an_echoes_pose_well_ahead_of_its_runner_up_stands_whatever_the_runner_ups_edges():
    # The project's sparse set, pair 3: the echoes lay 68 % at the answer and 47 % at a turn
    # 90° away — a lead of 0.22, over echo_alone_margin (0.2) —, and the runner-up lines up more
    # of the features' edges (0.127 against 0.028). So clear a lead stands: the answer is 6 mm off.
    sp = changed.set_pairs("sparse all")[3]
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    ev = sol.rotation.evidence
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] >= DEFAULT.echo_alone_margin
    assert ev["echo_alternative_edges_agreement"] > ev["echo_edges_agreement"]
    err, sig = error_and_sigma(sol, sp)
    assert err < 40.0 and err <= 2.0 * sig


def test_echoes_that_turn_a_few_degrees_from_a_few_pair_pose_and_lay_more_widen_its_sigma():
    # Development room 338005 pair 1 (everything changed): the features hold φ 4° off on 6.5
    # pairs, and the answer was 101 mm off with σ_v 34 mm — just past 3σ. Laid from it, the echoes
    # turn 6° (beyond rot_distinct_deg, so no reading was kept) and move 107 mm, laying more than
    # the features' pose does as it stands: kept as a second reading, their difference joins σ.
    # The answer itself is the same.
    sp = changed.room_changed_pairs(338005, [1], "all", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_reading_turned=False))
    assert before.answerable and before.rotation.echo is None and _confident_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert (sol.l_mm, sol.alpha_deg) == (before.l_mm, before.alpha_deg)
    ev = sol.rotation.evidence
    assert DEFAULT.rot_distinct_deg < ev["echo_reading_turned_deg"] <= DEFAULT.echo_follow_deg
    err, sig = error_and_sigma(sol, sp)
    assert not _confident_wrong(sol, sp) and err <= 2.0 * sig
    assert sig >= 0.8 * ev["echo_reading_mm"]


def test_the_loose_turn_bar_asks_nothing_of_a_turn_known_from_elsewhere():
    # A features' pose of 3 pairs with σ_φ 4° is refused by the bar (3.5°) on the scans alone;
    # with a prior turn (odometry's φ₀, σ₀) joining the fit the prior's σ holds φ, and the bar —
    # measured on estimates without one — does not apply.
    from omnihoming.method import rotation
    def pose():
        return rotation.Rotation(phi_deg=30.0, sigma_deg=4.0, fixed=True, support=3.0,
                                 translation_mm=np.array([500.0, 0.0]))
    refused = rotation._loose_turn(pose(), DEFAULT)
    assert not refused.fixed and "fixes the rotation only to ±4.0°" in refused.reason
    kept = rotation._loose_turn(pose(), DEFAULT, prior=(30.0, 5.0))
    assert kept.fixed and kept.sigma_deg == 4.0


def _twin(room, k, kind):
    """The unchanged twin of a development pair (the same rooms and poses, nothing changed)."""
    (_changed, twin), = changed.room_changed_pairs(room, [k], kind, "evaluation", unchanged=True)
    return twin


def test_a_pose_of_many_pairs_whose_echoes_lay_few_takes_their_reading_into_its_sigma():
    # Two unchanged twins of development rooms (a hunt for confident wrong answers): the features
    # fix the pose on 14.6 and 15.3 pairs — the shortcut's and the choice's many — with φ 0.9°
    # and 1.2° off, the position 112 and 113 mm off while σ_v says 24–25 mm. Laid at that pose
    # the echoes lay 0.44 and 0.48 (the right answers of 14–16 pairs on twelve ranges 0.45 and
    # more, 0.86 at the median); fitted from it they move 127 and 102 mm, to the truth. Their
    # C − T joins σ as a second reading: the answer stands, its σ_v covers its error.
    for room, k, kind in ((496007, 3, "furniture"), (381002, 1, "furniture")):
        sp = _twin(room, k, kind)
        before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_check_pairs=0.0))
        assert _confident_wrong(before, sp)
        sol = solve(sp.target, sp.current, "robust")
        rot = sol.rotation
        assert DEFAULT.rot_decisive_pairs <= rot.support < DEFAULT.echo_check_pairs
        assert rot.echo is None and rot.echo_reading is not None
        assert rot.evidence["echo_laid_decisive"] < DEFAULT.echo_check_laid
        assert rot.evidence["echo_reading_mm"] > 90.0
        assert (sol.l_mm, sol.alpha_deg) == (before.l_mm, before.alpha_deg)
        assert not _confident_wrong(sol, sp)
        err, sig = error_and_sigma(sol, sp)
        assert err <= 2.0 * sig


def test_a_pose_of_more_pairs_than_the_check_asks_is_not_laid():
    # The changed pair of 496007/3 (two boxes moved): 19 pairs, at or above echo_check_pairs
    # (16; the right answers of 16 pairs or more on twelve ranges laid 0.556 at least): not
    # checked, and its answer is 1 mm off.
    (chg, _twin_sp), = changed.room_changed_pairs(496007, [3], "furniture", "evaluation",
                                                 unchanged=True)
    sol = solve(chg.target, chg.current, "robust")
    assert sol.rotation.support >= DEFAULT.echo_check_pairs
    assert "echo_laid_decisive" not in sol.rotation.evidence
