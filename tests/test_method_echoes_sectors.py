"""An echoes' pose held by the echoes of one sector alone: fitted again without each sector of the
current echoes (``echofit.left_out``), a fit that moves beyond the two fits' combined σ joins
the pose's σ with its move (``rotation._sector_spread``)."""

import numpy as np
import pytest
from conftest import solved_off_and_on

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, error_and_sigma
from omnihoming.method import echofit
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve


def test_the_sectors_left_out_partition_the_cloud():
    # Points at bearings 10°, 100°, 190°, 280° and 350° (one each; four sectors of 90°): each
    # sector's cloud lacks exactly its own points, and the empty one is skipped.
    th = np.radians([10.0, 100.0, 190.0, 280.0, 350.0])
    p = np.stack([1000 * np.cos(th), 1000 * np.sin(th)], axis=1)
    cl = echofit.Cloud(p, np.zeros_like(p), (p * p).sum(axis=1))
    got = echofit.left_out(cl, 4)
    assert [k for k, _ in got] == [0, 1, 2, 3]
    assert [len(c.points) for _, c in got] == [4, 4, 4, 3]
    assert not np.any(np.all(np.isclose(got[3][1].points[:, None, :], p[[3, 4]][None]), axis=2))
    # eight sectors of 45°: the sectors at 45–90°, 135–180°, 225–270° hold no point
    assert [k for k, _ in echofit.left_out(cl, 8)] == [0, 2, 4, 6, 7]


def test_an_echoes_pose_that_one_sector_holds_off_the_truth_says_so_in_its_sigma():
    # Room 714002 pair 0, changed (sparse, everything at once; a check on rooms nothing was chosen
    # on, where it was the one confident wrong answer): the echoes fix the turn (0.3° off) on no
    # feature pair, laying 58 %, but 181 mm off with σ_v 11 mm — fitted from the truth they end
    # there too. Without the current echoes between 90° and 135° — the box that moved 505 mm
    # stands at 122° — they move 187 mm (the other sectors 0–18 mm): that sector held the pose,
    # and its move now joins σ.
    sp = changed.room_changed_pairs(714002, [0], "all", "sparse")[0]
    (before, err0, sig0), (sol, err, sig) = solved_off_and_on(sp, DEFAULT.replace(echo_leave_sectors=0))
    assert before.answerable and before.rotation.echo is not None and confident_wrong(err0, sig0)
    assert sol.answerable and not confident_wrong(err, sig) and err <= 2.0 * sig
    assert abs(err - err0) < 1.0  # the answer as it was: only its σ says more
    assert sol.rotation.evidence["echo_sector_mm"] > 150.0


def test_a_right_echoes_pose_no_sector_holds_alone_keeps_its_sigma():
    # Room 714006 pair 1, changed (the same check's): an echoes' pose 24 mm off with σ_v 10 mm; no
    # sector left out moves it beyond the fits' combined σ (at most 7.7 mm): σ as it was.
    sp = changed.room_changed_pairs(714006, [1], "all", "sparse")[0]
    on = solve(sp.target, sp.current, "robust")
    off = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_leave_sectors=0))
    assert on.answerable and on.rotation.echo is not None
    assert on.uncertainty["l_sigma_mm"] == off.uncertainty["l_sigma_mm"]
    assert on.l_mm == off.l_mm
    assert 0.0 < on.rotation.evidence["echo_sector_mm"] < 20.0


def test_a_refined_pose_of_few_pairs_that_one_sector_holds_says_so_in_its_sigma():
    # Room 344008 pair 0, changed (sparse, everything at once; a held-out verdict's room, since
    # used): the features fix the turn on 4 pairs and the echoes refine their position, 312 mm
    # said, 341 mm off with σ_v 7 mm. Without the echoes of one 45° sector they move 343 mm (to
    # 1 mm from the truth): σ_v 343 mm. A features' pose of fewer than echo_refine_pairs is asked.
    sp = changed.room_changed_pairs(344008, [0], "all", "sparse")[0]
    (before, err0, sig0), (sol, err, sig) = solved_off_and_on(sp, DEFAULT.replace(echo_leave_sectors=0))
    assert before.answerable and confident_wrong(err0, sig0)
    assert before.rotation.support < DEFAULT.echo_refine_pairs and "echo_evidence" not in before.rotation.evidence
    assert sol.answerable and not confident_wrong(err, sig) and err <= 2.0 * sig


@pytest.mark.parametrize("room, k, kind, rooms", [(609000, 1, "all", "sparse"), (762205, 0, "light", "evaluation")])
def test_a_sector_that_moves_the_pose_beyond_two_sigmas_joins_its_sigma(room, k, kind, rooms):
    # Room 609000 pair 1's twin (sparse; a held-out verdict's room, since used) and room 762205
    # pair 0 (light; a hunt's, used): an echoes' pose on no pair, φ 2.5° off, 101.7 mm off with
    # σ_v 30 mm; the echoes laid from a features' pose of 2 pairs followed 14.6° to their own,
    # 108.4 mm off with σ_v 21 mm. Without one 45° sector of the current echoes the fit moves 79
    # and 48 mm, 2.1 and 2.0 times the two fits' combined σ: under echo_conflict_sigmas (3), so
    # σ stayed as it was and both answers were confidently wrong; past echo_sector_sigmas (2)
    # the move joins σ (σ_v 85 and 52 mm) and the answers stay.
    both = changed.room_changed_pairs(room, [k], kind, rooms, unchanged=True)[0]
    sp = both[1] if room == 609000 else both[0]
    (before, err0, sig0), (sol, err, sig) = solved_off_and_on(sp, DEFAULT.replace(echo_sector_sigmas=3.0))
    assert before.answerable and before.rotation.echo is not None and confident_wrong(err0, sig0)
    assert sol.answerable and not confident_wrong(err, sig) and sig > 1.5 * sig0
    assert abs(err - err0) < 1.0  # the answer as it was: only its σ says more


def test_a_right_pose_that_one_sector_holds_keeps_its_answer_with_the_wider_sigma():
    # Room 729008 pair 0, changed (sparse, everything at once; a check on rooms nothing was chosen
    # on): an echoes' pose 2 mm off with σ_v 5 mm, which the echoes of 45–90° alone fix along a
    # direction the rest leave loose: without them the fit moves 338 mm. The echoes cannot tell
    # this from 714002/0's moved box, so σ_v becomes 338 mm — honest, and no unanswered pair —
    # while the answer stays. (The features' edges, tried as the judge, lined up worse at such a
    # right answer's move, but at 764006/1's moved-box truth, a sparse room, not once.)
    sp = changed.room_changed_pairs(729008, [0], "all", "sparse")[0]
    on = solve(sp.target, sp.current, "robust")
    off = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_leave_sectors=0))
    assert on.answerable and on.rotation.echo is not None and on.l_mm == off.l_mm
    err, sig = error_and_sigma(on, sp)
    _e, sig0 = error_and_sigma(off, sp)
    assert err < 10.0 and sig0 < 10.0 and sig > 300.0


def test_an_echoes_pose_whose_turn_lays_as_well_at_another_translation_says_so_in_its_sigma():
    # Room 634012 pair 0, changed (sparse, everything at once; development rooms of the rotation's
    # checks, where a check of these found it): the echoes fix the turn (0.7° off) 571 mm off with
    # σ_v 10 mm; another of the range profiles' translations at that turn, fitted, lays 0.003
    # more of the echoes and ends 10 mm from the truth. Its difference joins σ: 570 mm. (The near
    # readings' check, echo_near_readings_mm, now refuses the pose outright — 2.0 pairs, edges
    # 3.3 × chance, the features' evidence at it 5.7 against 6.1 at another turn —: off here.)
    sp = changed.room_changed_pairs(634012, [0], "all", "sparse")[0]
    own = DEFAULT.replace(echo_near_readings_mm=0.0)
    before = solve(sp.target, sp.current, "robust", cfg=own.replace(echo_tie_starts=0))
    err0, sig0 = error_and_sigma(before, sp)
    assert before.answerable and before.rotation.echo is not None and confident_wrong(err0, sig0)
    assert not solve(sp.target, sp.current, "robust").answerable
    sol = solve(sp.target, sp.current, "robust", cfg=own)
    err, sig = error_and_sigma(sol, sp)
    assert sol.answerable and not confident_wrong(err, sig) and err <= 2.0 * sig
    assert abs(err - err0) < 1.0
    assert sol.rotation.evidence["echo_translation_tie_mm"] > 500.0


def test_a_right_echoes_pose_no_other_translation_ties_keeps_its_sigma():
    # Room 714006 pair 1, changed (above): the best other translation at its turn lays 0.23 fewer
    # of the echoes: no tie, σ as it was.
    sp = changed.room_changed_pairs(714006, [1], "all", "sparse")[0]
    on = solve(sp.target, sp.current, "robust")
    off = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_tie_starts=0))
    assert on.answerable and "echo_translation_tie_mm" not in on.rotation.evidence
    assert on.uncertainty["l_sigma_mm"] == off.uncertainty["l_sigma_mm"]
