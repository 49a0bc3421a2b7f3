"""The echoes' net share and the light together (``rotation._net_and_light``,
``rotation._joint_pick``, ``echo_joint_light``, ``echo_joint_net``, ``echo_joint_best``,
``echo_joint_margin``, ``echo_joint_checks``) and the two places in sight of each other
(``rotation._in_sight``).

Where the echoes leave the pose undecided and every rule before would refuse it, each fitted pose
is scored by its net share (laid less read through what the target saw) plus ``echo_joint_light``
× the line sensors' agreement at it; the best is taken when it leads every distinct pose by
``echo_joint_margin``, reads ``echo_joint_best`` or more, keeps a net share of ``echo_joint_net``,
a pose check of ``rot_min_pose`` and leaves each place in sight of the other. The room is a
development room (795000 onwards, where the rule was chosen); "before" is the rule switched off
(docs/ROTATION.md "What the pose reads through and the light, together")."""

from types import SimpleNamespace

import numpy as np
import pytest

from test_method_echoes_search import _refused_then_right, _scan_pair

from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT


def _scan(ranges_mm):
    """A scan that carries only a range profile (1° bins, 6 m reach)."""
    return SimpleNamespace(ranges_mm=np.asarray(ranges_mm, float), range_step_deg=1.0, max_mm=6000.0)


def test_each_place_in_sight_of_the_other():
    # A round room of 2 m about both places: a pose 1 m apart leaves each in sight, 2.5 m apart
    # puts the current place beyond the target's wall (and the target beyond the current's).
    t, c = _scan(np.full(360, 2000.0)), _scan(np.full(360, 2000.0))
    assert rotation._in_sight(t, c, 30.0, (1000.0, 0.0), DEFAULT)
    assert not rotation._in_sight(t, c, 30.0, (2500.0, 0.0), DEFAULT)


def test_a_box_between_the_places_seen_past_within_half_a_cone():
    # The target's sonar reads a box at 800 mm over the 5° toward the current place (1.5 m away)
    # and the wall at 2 m beside it: within half a cone (7.5°) a reading reaches past the
    # place, so it stays in sight; a box 20° wide hides it.
    r = np.full(360, 2000.0)
    r[[358, 359, 0, 1, 2]] = 800.0
    assert rotation._in_sight(_scan(r), _scan(np.full(360, 2000.0)), 0.0, (1500.0, 0.0), DEFAULT)
    r[np.arange(-10, 11) % 360] = 800.0
    assert not rotation._in_sight(_scan(r), _scan(np.full(360, 2000.0)), 0.0, (1500.0, 0.0), DEFAULT)


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_the_truth_under_two_wrong_poses_taken_for_its_net_share_and_light():
    # Room 798006 pair 2 (everything changed): the echoes lay 55 % at 244.5° and 52 % at 328.2°
    # (both wrong, reading 9 % and 8 % through the target's walls, their light −0.32 and −0.73),
    # the truth (150.2°) 50 % with none read through and the light 0.88: before refused ("fit two
    # poses about equally well"), now 8.2 mm off with σ_v 31.8 mm, φ 0.2° off (main at 9a1a15f
    # with the rule).
    sp = _scan_pair(798006, 2, "all", "evaluation")
    # (the light between two poses laid alike, echo_light_two_poses, takes the truth too: off)
    sol = _refused_then_right(sp, DEFAULT.replace(echo_joint_margin=0.0, echo_light_two_poses=False),
                              "about equally well")
    ev = sol.rotation.evidence
    assert ev["echo_joint_lead"] is True
    assert ev["echo_joint"] - ev["echo_joint_alternative"] >= DEFAULT.echo_joint_margin
    assert ev["echo_light"] >= DEFAULT.echo_joint_best
