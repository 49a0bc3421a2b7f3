"""Four checks that keep an answer from being sure where it should not be, each on the development
room where it was found; "before" is the check switched off.

* ``rotation._net_behind`` (``echo_net_behind``): an echoes' pose chosen by the share of the echoes
  it lays, while another fitted pose leads it net of what each reads through surfaces the target
  saw (``echofit.seen_through``), is refused.
* ``rotation._echoes_elsewhere`` (``echo_elsewhere_margin``): a features' pose of fewer than
  ``rot_decisive_pairs`` whose echoes lay under ``echo_elsewhere_laid`` from it is refused where
  the range profiles' own best pose lays ``echo_elsewhere_margin`` more, net.
* ``rotation._decisive_laid`` (``echo_check_laid``): a pose of 14–16 pairs whose echoes lay under
  three quarters at it is read by them too, their disagreement joining σ.
* ``rotation._corroborating_reading`` (``echo_corroborated_reading``): where the echoes' pose
  corroborates the features' refused best explanation, the features' own C − T is a second reading
  whose disagreement joins σ.
"""

import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, error_and_sigma
from omnihoming.method import echofit
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve

pytestmark = pytest.mark.slow


def _confidently_wrong(sol, sp):
    err, sig = error_and_sigma(sol, sp)
    return sol.answerable and confident_wrong(err, sig)


@pytest.mark.parametrize("unchanged", [False, True])
def test_an_echoes_quarter_turn_that_reads_through_the_targets_walls_is_refused(unchanged):
    # Room 533009 pair 2 (everything changed; its unchanged twin the same): the echoes' best pose,
    # 92° off on 1.9 feature pairs, lays 63 % of the echoes where the truth's pose (fitted from the
    # features' best explanation) lays 52 %, so it was taken: 1,888 mm off with σ_v 7 mm. But 12–14 %
    # of its echoes run past surfaces the target saw along their rays, the truth's none: net of
    # those the truth leads (0.52 against 0.49–0.51).
    pair = changed.room_changed_pairs(533009, [2], "all", "evaluation", unchanged=True)[0]
    sp = pair[1] if unchanged else pair[0]
    # (the outline's turns, rot_outline_pairs, off too: in the changed pair the quarter turn back
    # lays the echoes as well and lines up more edges, and refuses it as well; so does the near
    # readings' check, echo_near_readings_mm, where it says under 700 mm)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_net_behind=False, rot_outline_pairs=0.0,
                                       echo_near_readings_mm=0.0, echo_near_contrary_edges=0.0))
    assert before.rotation.echo is not None and _confidently_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable
    assert "through surfaces the target saw" in sol.reason
    ev = sol.rotation.evidence
    mine = ev["echo_inliers"] - ev["echo_through"]
    assert ev["echo_net_other"] - mine >= DEFAULT.echo_net_behind_margin
    # the pose that leads net is the truth's turn, the chosen one a quarter turn off it
    assert abs(wrap180(ev["echo_net_other_deg"] - sp.truth_rotation_deg)) < 5.0
    assert abs(wrap180(ev["echo_deg"] - sp.truth_rotation_deg)) > 80.0


def test_the_figure_is_what_the_echoes_read_through():
    # The chosen pose's echo_through is echofit.seen_through at that pose, a share in [0, 1].
    sp = changed.room_changed_pairs(533009, [2], "all", "evaluation")[0]
    sol = solve(sp.target, sp.current, "robust",
                cfg=DEFAULT.replace(echo_net_behind=False, rot_outline_pairs=0.0,
                                    echo_near_readings_mm=0.0, echo_near_contrary_edges=0.0))
    tc, cc = echofit.cloud(sp.target, DEFAULT), echofit.cloud(sp.current, DEFAULT)
    ev = sol.rotation.evidence
    got = echofit.seen_through(tc, cc, sol.rotation.phi_deg, sol.rotation.translation_mm, DEFAULT)
    assert ev["echo_through"] == pytest.approx(got)
    assert 0.0 < got < 1.0


def test_a_few_pair_features_pose_whose_echoes_fit_the_room_elsewhere_is_refused():
    # Room 425005 pair 0 (people): the features fix a pose 108° off on 7.9 pairs, claiming 1.4 m;
    # laid from it the echoes lay 35 % (net of what they read through, 28 %). The range profiles'
    # own registration finds a pose laying 55 % (net 44 %): before, 2,507 mm off with σ_v 51 mm.
    sp = changed.room_changed_pairs(425005, [0], "people", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_elsewhere_margin=0.0))
    assert before.rotation.echo is None and _confidently_wrong(before, sp)
    assert before.rotation.support < DEFAULT.rot_decisive_pairs
    # (the echoes' search after the refusal, echo_after_refusal, off for the figures: it refuses
    # the echoes' own pose too — "not one the features support" —, their figures replacing these)
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_after_refusal=False))
    assert not sol.answerable and "fit the room elsewhere" in sol.reason
    ev = sol.rotation.evidence
    assert ev["echo_elsewhere_net"] - ev["echo_here_net"] >= DEFAULT.echo_elsewhere_margin
    assert ev["echo_inliers"] < DEFAULT.echo_elsewhere_laid
    after = solve(sp.target, sp.current, "robust")
    assert not after.answerable and after.reason.startswith(sol.reason)


def test_the_features_own_reading_widens_a_corroborated_echoes_pose():
    # Room 552014 pair 0 (light): the echoes' pose corroborates the features' best explanation
    # (φ 41.0° and 37.9°, the truth 38.7°); the echoes' C − T is 118 mm off with σ_v 25 mm, the
    # features' own fit lies 112 mm from it: joined, σ_v covers the error.
    sp = changed.room_changed_pairs(552014, [0], "light", "evaluation")[0]
    # (the sectors' σ, echo_leave_sectors, widens it too: off with the reading)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_corroborated_reading=False, echo_leave_sectors=0))
    assert before.rotation.evidence.get("echo_corroborated") and _confidently_wrong(before, sp)
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.evidence["echo_corroborated"]
    err, sig = error_and_sigma(sol, sp)
    assert not confident_wrong(err, sig) and err <= 3.0 * sig
    # the widening is the disagreement of the two readings, no more
    assert sig >= 0.9 * sol.rotation.evidence["echo_corroborated_mm"]


def test_a_pose_of_fourteen_pairs_whose_echoes_lay_under_three_quarters_is_read_by_them_too():
    # Room 570013 pair 2's unchanged twin (people set): the features fix a pose on 14.3 pairs,
    # φ 1.4° off, 106 mm off with σ_v 23 mm; the echoes lay 0.667 at it — under echo_check_laid
    # (0.75), over the 0.5 it was — and fitted from it they move 106 mm, to 8 mm from the truth:
    # their reading's disagreement joins σ, which then covers the error.
    sp = changed.room_changed_pairs(570013, [2], "people", "evaluation", unchanged=True)[0][1]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_check_laid=0.5))
    assert _confidently_wrong(before, sp)
    assert DEFAULT.rot_decisive_pairs <= before.rotation.support < DEFAULT.echo_check_pairs
    sol = solve(sp.target, sp.current, "robust")
    ev = sol.rotation.evidence
    assert 0.5 <= ev["echo_laid_decisive"] < DEFAULT.echo_check_laid
    assert ev["echo_reading_mm"] > 90.0
    err, sig = error_and_sigma(sol, sp)
    assert sol.answerable and not confident_wrong(err, sig)
