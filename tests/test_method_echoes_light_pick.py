"""The light among poses laid alike under the echoes' bar (``rotation._light_under_bar``,
``echo_light_under_best``, ``echo_light_under_inliers``, ``echo_light_under_gap``).

Where the echoes' best pose lays fewer than ``echo_min_inliers`` of them and neither the features
at it, a far lead nor the net share takes it, the poses laid within ``echo_margin`` of it (and
``echo_light_under_inliers`` or more) are told apart by the line sensors: the one where they agree
most is taken when it reads ``echo_light_under_best`` or more and every one of another turn reads
``echo_light_under_gap`` less. The rooms are development rooms (790000 and 800000 onwards, where
the rule was chosen); "before" is the rule switched off (docs/ROTATION.md "The light among poses
laid alike")."""

import pytest

from test_method_echoes_search import _refused_then_right as _refused_then_right_by, _scan_pair

from omnihoming.method.config import DEFAULT


def _refused_then_right(sp):
    """Refused with the rule off for the echoes' share ("lay at best"); answered with the defaults
    through the rule within 40 mm and 2σ_v of the truth, φ within 1° (the search's tests'
    ``_refused_then_right``): → the solve."""
    # (the net share and the light together, echo_joint_margin, would take some of them: off)
    sol = _refused_then_right_by(sp, DEFAULT.replace(echo_light_under_best=0.0, echo_joint_margin=0.0),
                                 "lay at best")
    ev = sol.rotation.evidence
    assert ev["echo_light_under_bar"] is True
    assert ev["echo_light"] >= DEFAULT.echo_light_under_best
    assert DEFAULT.echo_light_under_inliers <= ev["echo_inliers"] < DEFAULT.echo_min_inliers
    return sol


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_the_truth_laid_alike_with_its_half_turn_told_by_the_light():
    # Room 794004 pair 2 (sparse, everything changed): the echoes lay 48 % at the truth and 46 %
    # at its half turn, no feature pair at either. The line sensors read 0.98 at the truth, at
    # every pose of another turn laid within echo_margin −0.38 or less: before refused ("lay at
    # best 48 %"), now 8.5 mm off with σ_v 11.2 mm (main at 8dd7979 with the rule).
    sp = _scan_pair(794004, 2, "all", "sparse")
    sol = _refused_then_right(sp)
    assert sol.rotation.evidence["echo_light"] > 0.9


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_a_pose_laid_below_the_best_taken_for_its_light():
    # Room 803007 pair 1's twin (nothing changed but the heading): the echoes' best lays 49 % at
    # a half turn of the room's outline (its light 0.17), the truth 40 % (within echo_margin of
    # it) with the light 0.86 and every other turn laid as well 0.27 or less: the pick is not the
    # echoes' best. Before refused ("lay at best 49 %"), now 19.8 mm off with σ_v 19.1 mm.
    sp = _scan_pair(803007, 1, "all", "evaluation", twin=True)
    sol = _refused_then_right(sp)
    assert sol.rotation.evidence["echo_inliers"] < 0.45
