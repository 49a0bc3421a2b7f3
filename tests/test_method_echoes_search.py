"""The echoes' search where the features cannot fix the pose: more of the registration's poses, the
search run after the features' own pose is refused, and the light that stayed.

* ``echo_next_poses``: where the echoes from the registration's ``rot_range_poses`` strongest
  poses lay under ``echo_min_inliers`` at best, its next poses are fitted too: in a changed room
  the truth's φ can rank below the room's outline turned.
* ``echo_after_refusal`` (``rotation._echoes_after_refusal``): a features' pose of
  ``rot_few_pairs`` or more that a later check refuses leaves the features fixing no φ, and the
  echoes' own search runs as where they fix none (before, a pose of three pairs or more skipped it).
* ``echo_light_best`` (``rotation._light_agrees``): an echoes' pose they would refuse is taken
  where the line sensors agree at it and disagree at every other turn laid about as well.

The rooms are development rooms (730000 and 735000 onwards, where these were chosen); "before" is
the rule switched off."""

import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import position_sigma_mm
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.solve import solve


def _scan_pair(room, k, kind, rooms, twin=False):
    both = changed.room_changed_pairs(room, [k], kind, rooms, unchanged=True)[0]
    return both[1] if twin else both[0]


def _refused_then_right(sp, before_cfg, why):
    """Refused with ``before_cfg`` for ``why``; answered with the defaults within 40 mm and 2σ_v of
    the truth (the evaluation's bar for a right answer), φ within 1°: → the solve."""
    before = solve(sp.target, sp.current, "robust", cfg=before_cfg)
    assert not before.answerable and why in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    _dl, _da, err = errors_vs_truth(sol.l_mm, sol.alpha_deg, sp.truth_l_mm, sp.truth_alpha_deg)
    sig = position_sigma_mm(sol.l_mm, sol.uncertainty.get("l_sigma_mm"),
                            sol.uncertainty.get("alpha_sigma_deg"))
    assert err < 40.0 and err <= 2.0 * sig
    assert abs(wrap180(sol.rotation.phi_deg - sp.truth_rotation_deg)) < 1.0
    return sol


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_the_truths_turn_ranked_eighth_by_the_registration():
    # Room 733004 pair 2 (everything changed): the registration's six strongest φ lie 56–162°
    # from the truth's and the echoes lay at best 35 % there; the features split between 40.2°
    # and 31.6° (the truth 38.2°). The registration's eighth φ is the truth's (0.2° off): laid
    # from it the echoes lay 42 %, with 6.5 feature pairs and the edges 4.7 × chance at it — taken
    # as the echoes' best pose under their bar with the features at it (``echo_pooled_inliers``);
    # before refused, now 0.3 mm off with σ_v 11.7 mm.
    # (Without the next poses the search of every turn, ``echo_wide_turns``, reaches the truth
    # too — 2.0 mm off at bf94993 —, so both are off for "before".)
    sp = _scan_pair(733004, 2, "all", "evaluation")
    sol = _refused_then_right(sp, DEFAULT.replace(echo_next_poses=0, echo_wide_turns=0), "two rotations explain")
    assert sol.rotation.evidence["echo_next_poses"] == DEFAULT.echo_next_poses


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_a_loose_features_turn_refused_then_the_echoes_search():
    # Room 734000 pair 0 (sparse, everything changed): the features fix 229.0° on 3.5 pairs, but
    # only to ±25°, and the loose-turn check refuses it; the echoes' own search had not run (three
    # pairs or more skip it). Run after the refusal, the echoes lay 80 % at the truth's turn (the
    # next pose 36 %) — before refused, now 2.4 mm off with σ_v 7.0 mm.
    sp = _scan_pair(734000, 0, "all", "sparse")
    sol = _refused_then_right(sp, DEFAULT.replace(echo_after_refusal=False), "fixes the rotation only to")
    assert sol.rotation.evidence["echo_after_refusal"] is True
    assert sol.rotation.evidence["echo_inliers"] >= DEFAULT.echo_min_inliers


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_two_poses_laid_alike_told_apart_by_the_light_that_stayed():
    # Room 734002 pair 3 (sparse, everything changed): the echoes lay 67 % at the truth's turn and
    # 58 % at its half turn (within echo_margin), no feature pair is alike at either (the light in
    # the whole room changed), the net share does not lead by enough. The line sensors, read at
    # the points each pose says are one surface, agree at the truth (r = 0.93) and disagree at
    # the half turn (−0.45: walls of other albedos where the truth's were) — before refused, now
    # 3.7 mm off with σ_v 8.3 mm.
    sp = _scan_pair(734002, 3, "all", "sparse")
    # (the net share and the light together, echo_joint_margin, and the light between two poses
    # laid alike, echo_light_two_poses, read the light too: off before)
    sol = _refused_then_right(sp, DEFAULT.replace(echo_light_best=0.0, echo_joint_margin=0.0,
                                                  echo_light_two_poses=False),
                              "fit two poses about equally well")
    ev = sol.rotation.evidence
    assert ev["echo_light_tiebreak"] is True
    assert ev["echo_light"] >= DEFAULT.echo_light_best
    assert ev["echo_light_alternative"] < DEFAULT.echo_light_other


def test_the_light_at_a_pose_reads_one_surface_in_both_scans():
    # The same pair (734002/3): at the true pose the log intensities of what both scans see as
    # one surface correlate (0.93 measured); at the echoes' half turn, laid nearly as well, walls
    # of other albedos are put together (−0.45). Every intensity of one scan scaled: the same r.
    import math

    import numpy as np

    from omnihoming.method import rotation
    sp = _scan_pair(734002, 3, "all", "sparse")
    a = math.radians(sp.truth_alpha_deg)
    d = np.array([math.cos(a), math.sin(a)]) * sp.truth_l_mm
    here = rotation.light_at(sp.target, sp.current, sp.truth_rotation_deg, d, DEFAULT)
    half = [f for f in rotation.echo_poses(sp.target, sp.current)
            if abs(wrap180(f.phi_deg - sp.truth_rotation_deg)) > 170.0][0]
    there = rotation.light_at(sp.target, sp.current, half.phi_deg, half.d_mm, DEFAULT)
    assert here > 0.8 and there < 0.0
    sp.current.intensity = [1.3 * v for v in sp.current.intensity]
    assert rotation.light_at(sp.target, sp.current, sp.truth_rotation_deg, d, DEFAULT) == pytest.approx(here)
