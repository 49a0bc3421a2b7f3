"""The echoes' net share: laid, less what a pose sees through the target's walls.

``echofit.seen_through`` counts the current echoes a pose does not lay whose reading runs on past
a surface the target saw along the same ray: what a wrong pose gives, and nothing that was added
gives (a person or a moved box in front of a wall reads short of it). ``rotation._net_lead``
(``echo_net_share``, ``echo_net_margin``): where the echoes would be refused — their best laying
under ``echo_min_inliers``, or two poses laid about alike — and the features fixed no pose, the
pose whose share laid less its share seen through (its net share) reaches ``echo_net_share`` and
leads every distinct pose's by ``echo_net_margin``, with ``rot_min_pairs`` consistent feature
pairs at it, is taken, its covariance × ``echo_net_sigma_scale``², and every check after applies.
The rooms are development rooms (510000 and 170000 onwards); "before" is the rule switched
off."""

import numpy as np
import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import position_sigma_mm
from omnihoming.method import echofit
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.solve import solve


def _ring(radius_mm, degrees):
    """Points on a circle about the origin at the given bearings, normals pointing outwards."""
    th = np.radians(np.asarray(degrees, float))
    n = np.stack([np.cos(th), np.sin(th)], axis=1)
    p = radius_mm * n
    return echofit.Cloud(p, n, (p * p).sum(axis=1))


def _joined(*clouds):
    return echofit.joined(*clouds)


TARGET = _ring(2000.0, np.arange(360))  # a round room of 2 m radius seen from its centre


def test_readings_short_of_the_targets_wall_are_not_seen_through():
    # The same room from the same place with a person 0.8 m away over 20° of it: the person's
    # echoes are not laid (1.2 m in front of the wall) but read short of it, so nothing is seen
    # through, and the room's own echoes are laid.
    person = _ring(800.0, np.arange(0, 20))
    room = _ring(2000.0, np.arange(20, 360))
    cur = _joined(person, room)
    assert echofit.seen_through(TARGET, cur, 0.0, [0.0, 0.0]) == 0.0
    assert echofit.laid(TARGET, cur, 0.0, [0.0, 0.0]) == len(room.points) / len(cur.points)


def test_readings_past_the_targets_wall_are_seen_through():
    # Echoes 3 m away where the target saw its wall at 2 m run 1 m past it (more than
    # echo_through_mm, 200 mm): over the half of the bearings where they lie, the share seen
    # through is that half's; the other half is laid.
    far = _ring(3000.0, np.arange(0, 180))
    room = _ring(2000.0, np.arange(180, 360))
    cur = _joined(far, room)
    assert echofit.seen_through(TARGET, cur, 0.0, [0.0, 0.0]) == 0.5
    # ... and only 100 mm past it (under echo_through_mm) is not seen through (nor laid: beyond
    # the pairing's cut-off)
    near = _joined(_ring(2100.0, np.arange(0, 180)), room)
    assert echofit.seen_through(TARGET, near, 0.0, [0.0, 0.0]) == 0.0


def test_the_pose_moves_the_current_scanner_along_its_rays():
    # The current scanner 1.5 m east of the target's centre reads the east wall 0.5 m away and
    # the west wall 3.5 m away. Laid at its true C − T, (1500, 0), both echoes fall on the
    # target's wall: laid, nothing seen through. Laid 1.5 m west of the centre instead, the
    # eastward echo lands 1 m west of the centre, short of the east wall 3.5 m along its ray (not
    # seen through), while the westward one runs 3.5 m along a ray that meets the target's west
    # wall after 0.5 m: seen through, one of the two.
    east = np.array([[500.0, 0.0]])
    west = np.array([[-3500.0, 0.0]])
    pts = np.concatenate([east, west])
    n = pts / np.linalg.norm(pts, axis=1)[:, None]
    cur = echofit.Cloud(pts, n, (pts * pts).sum(axis=1))
    assert echofit.seen_through(TARGET, cur, 0.0, [1500.0, 0.0]) == 0.0
    assert echofit.seen_through(TARGET, cur, 0.0, [-1500.0, 0.0]) == 0.5


def _refused_then_right(room, k, kind, rooms, why):
    """Refused with the rule off for ``why``; answered with the defaults from the echoes' net
    lead, within 40 mm and 2σ_v of the truth, φ within 1°: → the solve."""
    sp = changed.room_changed_pairs(room, [k], kind, rooms)[0]
    # (the net share with the light, echo_joint_margin, would answer it too: off before)
    before = solve(sp.target, sp.current, "robust",
                   cfg=DEFAULT.replace(echo_net_share=0.0, echo_joint_margin=0.0))
    assert not before.answerable and why in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    ev = sol.rotation.evidence
    assert ev["echo_net_lead"] is True
    assert ev["echo_net"] >= DEFAULT.echo_net_share
    assert ev["echo_net"] - ev["echo_net_alternative"] >= DEFAULT.echo_net_margin
    _dl, _da, err = errors_vs_truth(sol.l_mm, sol.alpha_deg, sp.truth_l_mm, sp.truth_alpha_deg)
    sig = position_sigma_mm(sol.l_mm, sol.uncertainty.get("l_sigma_mm"),
                            sol.uncertainty.get("alpha_sigma_deg"))
    assert err < 40.0 and err <= 2.0 * sig
    assert abs(wrap180(sol.rotation.phi_deg - sp.truth_rotation_deg)) < 1.0
    return sol, ev


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_two_poses_laid_alike_one_of_them_seen_through_the_walls():
    # Room 514007 pair 1 (sparse, everything changed): the echoes lay 73 % at the truth's turn
    # and 65 % at a quarter turn, within echo_margin: two poses alike, no feature pair confirms
    # either. The quarter turn sees through the target's walls, the truth hardly: net 0.68
    # against 0.57, 2.0 feature pairs at the truth — before refused, now 1.5 mm off.
    _sol, ev = _refused_then_right(514007, 1, "all", "sparse", "fit two poses about equally well")
    assert ev["echo_inliers"] - ev["echo_alternative_inliers"] < DEFAULT.echo_margin


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_a_pose_under_the_echoes_bar_whose_rivals_see_through_the_walls():
    # Room 514012 pair 2 (sparse, everything changed): the echoes' best lays 47 %, under
    # echo_min_inliers (people and the moved boxes take the rest); its rivals see through the
    # target's walls: net 0.45 against 0.34, 2.1 pairs at it — before refused ("lay at best"),
    # now 17 mm off with σ_v 29 mm (10 mm without echo_net_sigma_scale).
    _sol, ev = _refused_then_right(514012, 2, "all", "sparse", "lay at best")
    assert ev["echo_inliers"] < DEFAULT.echo_min_inliers


@pytest.mark.slow  # renders and solves a development room's pair: 1-2 s
def test_a_net_lead_no_feature_pair_confirms_is_not_taken():
    # Room 174005 pair 0 (sparse, everything changed): the echoes' best lays 46 % at 175.6°, a
    # quarter turn of the room's outline (true 85.0°), and leads net 0.44 against 0.22 — but
    # no feature pair lies at it. Taken, it was 2148 mm off with σ_v 10 mm; the pairs asked of
    # the net pose (rot_min_pairs) keep it out, as they keep out 11 right answers with no pair
    # on the development rooms. (With the wider search where the echoes would refuse, its grid
    # reaches the truth's pose, which the net share and the light then name: 6.6 mm off with
    # σ_v 30.4 mm, main at 17c1b38 with it; the net lead is tested without it.)
    sp = changed.room_changed_pairs(174005, [0], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_wide_phis=0))
    assert not sol.answerable and "lay at best" in sol.reason
    ev = sol.rotation.evidence
    assert ev["echo_net"] >= DEFAULT.echo_net_share
    assert ev["echo_net"] - ev["echo_net_alternative"] >= DEFAULT.echo_net_margin
    assert ev["echo_net_pairs"] < DEFAULT.rot_min_pairs
    assert "echo_net_lead" not in ev
    assert abs(wrap180(ev["echo_deg"] - sp.truth_rotation_deg)) > 45.0
