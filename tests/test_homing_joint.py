"""Evidence from two scans (``homing.joint_pose``, ``joint_answer``): the echoes of the scan before,
moved into this scan's frame by the move between (``homing.scan_move``, ``echofit.moved``), laid
onto the place's together with this scan's (``echofit.joined``), and the rule that decides when
such a pose may be driven on (``JointPose.accepted``)."""

import math

import numpy as np
import pytest

from conftest import RecordingMover
from omnihoming import homing
from omnihoming.method import echofit


def _rot(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def test_a_moved_cloud_is_seen_from_the_new_place_turned_by_the_turn():
    # a point 1000 mm ahead (x) with its wall's normal facing the scanner (−x); the scanner moves
    # 400 mm along y and turns 90° ccw: the point lies at (1000, −400) from there in the old
    # frame, which R(−90°) takes to (−400, −1000); the normal (−1, 0) to (0, 1)
    cl = echofit.Cloud(np.array([[1000.0, 0.0]]), np.array([[-1.0, 0.0]]), np.array([1e6]))
    got = echofit.moved(cl, 90.0, (0.0, 400.0))
    assert got.points == pytest.approx(np.array([[-400.0, -1000.0]]), abs=1e-9)
    assert got.normals == pytest.approx(np.array([[0.0, 1.0]]), abs=1e-12)
    assert got.norms2 == pytest.approx([400.0 ** 2 + 1000.0 ** 2])


def test_joined_clouds_hold_every_point_and_leave_none_out():
    a = echofit.Cloud(np.array([[1.0, 2.0]]), np.array([[0.0, 1.0]]), np.array([5.0]))
    b = echofit.Cloud(np.array([[3.0, 4.0], [0.0, 2.0]]), np.array([[1.0, 0.0], [0.0, 1.0]]),
                      np.array([25.0, 4.0]))
    got = echofit.joined(a, None, b)
    assert got.points.tolist() == [[1.0, 2.0], [3.0, 4.0], [0.0, 2.0]]
    assert got.normals.tolist() == [[0.0, 1.0], [1.0, 0.0], [0.0, 1.0]]
    assert got.norms2.tolist() == [5.0, 25.0, 4.0]
    assert echofit.joined(None, None) is None


@pytest.mark.parametrize("heading, moved, turns", [(90.0, 500.0, True), (-135.0, 700.0, True),
                                                    (30.0, 650.0, False)])
def test_the_scan_after_a_move_is_tied_to_the_scan_before_as_dead_reckoning_moves_an_answer(
        heading, moved, turns):
    # the pose a move ties to the scan before's is where Guess.moved puts that scan's answer
    turn, origin = homing.scan_move(heading, moved, turns)
    assert turn == pytest.approx(homing.turn_for(heading) if turns else 0.0)
    assert math.hypot(*origin) == pytest.approx(moved)
    g = homing.Guess(phi_deg=200.0, phi_sigma_deg=1.0, x_mm=-900.0, y_mm=650.0, cov=(1.0, 0.0, 1.0))
    after = g.moved(heading, moved, turns)
    phi, d = homing.tied(g.phi_deg, (g.x_mm, g.y_mm), turn, origin)
    assert phi == pytest.approx(after.phi_deg)
    assert d == pytest.approx([after.x_mm, after.y_mm], abs=1e-9)


def _wall(a, b, step=20.0):
    """Points every ``step`` mm from a to b and the wall's unit normal."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = int(round(np.hypot(*(b - a)) / step)) + 1
    pts = a + (b - a) * np.linspace(0.0, 1.0, n)[:, None]
    t = (b - a) / np.hypot(*(b - a))
    return pts, np.tile([-t[1], t[0]], (n, 1))


def _seen(points, normals, phi_deg, d_mm):
    """World points as a scanner at C − T = ``d_mm`` turned by ``phi_deg`` sees them."""
    r = _rot(-phi_deg)
    p = (points - np.asarray(d_mm, float)) @ r.T
    return echofit.Cloud(p, normals @ r.T, (p * p).sum(axis=1))


def test_two_scans_each_seeing_one_wall_fix_the_pose_that_neither_fixes_alone():
    # The place's scan (at the origin, turned 0) sees two walls of a room: y = 1500 (x from −2000
    # to 2000) and x = 2000 (y from −1500 to 1500). The scan before saw only the wall x = 2000,
    # this scan only y = 1500 (a person or a box hid the rest): alone, each leaves the position
    # along its wall free. Tied by the move (heading 90°, 600 mm, the scanner turning with the
    # robot), the two see both walls, and the joint fit from a start 150 mm off along each wall
    # ends at the true pose.
    wa, na = _wall((-2000.0, 1500.0), (2000.0, 1500.0))
    wb, nb = _wall((2000.0, -1500.0), (2000.0, 1500.0))
    tc = _seen(np.concatenate([wa, wb]), np.concatenate([na, nb]), 0.0, (0.0, 0.0))
    phi2, d2 = 30.0, np.array([-400.0, 200.0])
    turn, origin = homing.scan_move(90.0, 600.0)
    phi1 = phi2 - turn
    d1 = d2 - _rot(phi1) @ origin
    assert homing.tied(phi1, d1, turn, origin)[1] == pytest.approx(d2)
    c2 = _seen(wa, na, phi2, d2)
    c1 = _seen(wb, nb, phi1, d1)
    start = d2 + np.array([150.0, 150.0])
    alone = echofit.fit(tc, c2, phi2 + 2.0, start)
    assert alone is not None and echofit.slides(tc, c2, alone)  # along its one wall: not fixed
    joint_cloud = echofit.joined(c2, echofit.moved(c1, turn, origin))
    joint = echofit.fit(tc, joint_cloud, phi2 + 2.0, start)
    assert joint is not None
    assert joint.d_mm == pytest.approx(d2, abs=1.0)
    assert joint.phi_deg == pytest.approx(phi2, abs=0.05)
    assert joint.inliers == pytest.approx(1.0)
    assert not echofit.slides(tc, joint_cloud, joint)


def test_the_joint_poses_sigma_holds_how_far_this_scans_own_echoes_move_it():
    # This scan sees two walls of the place's room and fixes the pose alone. A joint pose 30 mm off
    # across the wall y = 1500 and 20 mm along x (the scan before's points, placed by a move a
    # little off, pulled it there): this scan's echoes fitted alone from it return to the truth,
    # so (−20, −30) mm joins its covariance: d_cov grows by that outer product, a σ of at least
    # 36 mm along it (the fit's own covariance, scaled, stays near 0 on noiseless points).
    wa, na = _wall((-2000.0, 1500.0), (2000.0, 1500.0))
    wb, nb = _wall((2000.0, -1500.0), (2000.0, 1500.0))
    walls, normals = np.concatenate([wa, wb]), np.concatenate([na, nb])
    tc = _seen(walls, normals, 0.0, (0.0, 0.0))
    phi, d = 30.0, np.array([-400.0, 200.0])
    cc = _seen(walls, normals, phi, d)
    off = echofit.EchoFit(phi, d + np.array([20.0, 30.0]), np.zeros((3, 3)), 0.9)
    before = off.d_cov().copy()
    got = homing.with_own_reading(tc, cc, off)
    assert got is off
    assert off.disagreement_mm == pytest.approx([-20.0, -30.0], abs=0.5)
    grown = off.d_cov() - before
    assert grown == pytest.approx(np.outer([-20.0, -30.0], [-20.0, -30.0]), abs=40.0)
    v = np.array([-20.0, -30.0]) / math.hypot(20.0, 30.0)
    assert math.sqrt(v @ off.d_cov() @ v) >= math.hypot(20.0, 30.0) - 0.5


def _fit(share, phi=10.0):
    return echofit.EchoFit(phi, np.array([800.0, 300.0]), np.eye(3), share)


def _joint(share=0.6, alt=0.45, slides=False, edges=(0.2, 0.2), chance=(0.03, 0.03)):
    return homing.JointPose(_fit(share), None if alt is None else _fit(alt, 100.0), slides, 0.0,
                            np.zeros(2), edges, chance)


def test_a_joint_pose_is_driven_on_only_when_it_leads_does_not_slide_and_both_scans_features_confirm_it():
    assert _joint().accepted() == (True, None)
    assert _joint(alt=None).accepted() == (True, None)
    # each rule's limit, just short of it and just past it
    s, m, e, c = (homing.JOINT_MIN_SHARE, homing.JOINT_MIN_LEAD, homing.JOINT_MIN_EDGES,
                  homing.JOINT_EDGE_CHANCE)
    assert _joint(share=s, alt=s - m - 1e-9).accepted()[0]
    ok, why = _joint(share=s - 0.01, alt=0.0).accepted()
    assert s == 0.55 and not ok and "lay at best 54 %" in why
    ok, why = _joint(share=0.6, alt=0.6 - m + 0.01).accepted()
    assert not ok and "two poses about equally well" in why
    ok, why = _joint(slides=True).accepted()
    assert not ok and "slid along a wall" in why
    # the features of both scans must confirm it, each: this scan's, then the scan before's
    ok, why = _joint(edges=(e - 0.01, 0.3)).accepted()
    assert not ok and "this scan's features" in why
    ok, why = _joint(edges=(0.3, e - 0.01)).accepted()
    assert not ok and "the scan before's features" in why
    # ... and as often as JOINT_EDGE_CHANCE times chance: 0.15 where chance gives 0.08 is not
    assert c * 0.08 > 0.15 > e
    ok, why = _joint(edges=(0.3, 0.15), chance=(0.03, 0.08)).accepted()
    assert not ok and "where chance gives 8 %" in why
    assert _joint(edges=(0.3, 0.17), chance=(0.03, 0.08)).accepted()[0]
    # the quarter turn of go's trials (seed 111, sparse-71609-people, 3.2 m off): it laid 0.504 of
    # the points with a lead of 0.12, edges 0.153 and 0.144 where chance gave 0.029 and 0.033 —
    # every rule of the first rule set passed it. Two bars refuse it now, each alone: the share
    # (JOINT_MIN_SHARE 0.55) and the better edge check (JOINT_STRONG_EDGES 0.2)
    quarter = dict(share=0.504, alt=0.384, edges=(0.153, 0.144), chance=(0.029, 0.033))
    ok, why = _joint(**quarter).accepted()
    assert not ok and "lay at best 50 %" in why
    assert homing.JOINT_STRONG_EDGES == 0.2
    ok, why = _joint(**dict(quarter, share=0.604, alt=0.484)).accepted()
    assert not ok and "only weakly (15 % and 14 %" in why
    assert _joint(edges=(0.2, 0.1)).accepted()[0] and _joint(edges=(0.1, 0.2)).accepted()[0]
    assert not _joint(edges=(0.199, 0.199)).accepted()[0]


def _scan():
    from omnihoming.scanfile import Scan
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[3000] * 360,
                max_mm=10000)


def _near_answer():
    """An answer 60 mm out, α = 0°, turned φ = 0° (home at 180° in the scan's frame), carried by
    10 pairs with σ_l 2 mm and agreement 0.9: one ``final_move`` drives the whole way (within
    FINAL_MAX_MM, it supports arrival, and 2√trace after the move is 2·√(2² + (60·0.5°)² + the
    move's (6 %·60)² along and (60·(5° ⊕ 0.24° ⊕ 0.5°))² across) = 2·√(4 + 0.27 + 12.96 + 27.8)
    = 13.4 mm, within the 20 mm tolerance)."""
    from omnihoming.method import rotation
    from omnihoming.method.solve import Solution
    unc = {"pairs_used": 10, "agreement": 0.9, "l_sigma_mm": 2.0, "alpha_sigma_deg": 0.5}
    return Solution(mode="robust", l_mm=60.0, alpha_deg=0.0, home_heading_deg=180.0,
                    answerable=True, reason=None, uncertainty=unc, n_target=30,
                    rotation=rotation.given(0.0, 0.5))


def _two_scans(monkeypatch, joint):
    """The loop's first scan has no answer (an exploratory move), the second none alone either;
    ``joint`` is what the two together give (``joint_answer``, a stand-in: no pair of real scans
    gives a 60 mm joint answer on demand). → the mover's moves and the run."""
    from omnihoming.method.solve import Solution
    none = Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                    answerable=False, reason="no rotation", uncertainty={})
    monkeypatch.setattr(homing, "take_scan", lambda dev, raw=True: [_scan()])
    monkeypatch.setattr(homing, "solve", lambda *a, **k: none)
    monkeypatch.setattr(homing, "likely_heading", lambda *a, **k: None)
    monkeypatch.setattr(homing, "echo_heading", lambda *a, **k: None)
    monkeypatch.setattr(homing, "joint_answer", lambda *a, **k: (joint, None if joint else "no"))
    dev = type("Dev", (), {"info": {"board": "none"}})()
    mover = RecordingMover()
    run = homing.home_to(dev, "home", _scan(), mover, max_steps=3, first_scan=_scan())
    return mover.moves, run


def test_a_joint_answer_is_driven_on_but_never_arrived_on_without_a_scan_from_there(monkeypatch):
    sol = _near_answer()
    after = homing.Guess.of(sol).moved(180.0, 60.0)
    assert 2.0 * math.sqrt(after.cov[0] + after.cov[2]) == pytest.approx(13.4, abs=0.1)
    assert homing.final_move(sol, None, 20.0) == 60.0  # a scan's own answer would arrive so
    moves, run = _two_scans(monkeypatch, sol)
    # the first scan: an exploratory move (the middle of a round room is none: the most room);
    # the second: the joint answer, driven the whole 60 mm towards 180° — and a third scan, not
    # an arrival by dead reckoning (that scan has no answer, the last step allowed: stopped)
    assert len(moves) == 2 and moves[1] == (180.0, 60.0)
    second = run.steps[1]
    assert second.joint and not second.final and not second.explore
    assert len(run.steps) == 3 and not run.arrived


def test_a_refused_joint_says_why_beside_the_scans_own_reason(monkeypatch):
    moves, run = _two_scans(monkeypatch, None)
    second = run.steps[1]
    assert not second.joint and second.doubt == "no rotation; with the scan before: no"
