"""The echoes' search where the features cannot fix the pose: more of the registration's poses, and
the search run after the features' own pose is refused.

* ``echo_next_poses``: where the echoes from the registration's ``rot_range_poses`` strongest
  poses lay under ``echo_min_inliers`` at best, its next poses are fitted too: in a changed room
  the truth's φ can rank below the room's outline turned.
* ``echo_after_refusal`` (``rotation._echoes_after_refusal``): a features' pose of
  ``rot_few_pairs`` or more that a later check refuses leaves the features fixing no φ, and the
  echoes' own search runs as where they fix none (before, a pose of three pairs or more skipped it).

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
    sp = _scan_pair(733004, 2, "all", "evaluation")
    sol = _refused_then_right(sp, DEFAULT.replace(echo_next_poses=0), "two rotations explain")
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
