"""What the homing loop knows between scans: each answer it drove on, moved by the move it made,
says where the next scan should find the robot (``homing.Guess``); an answer that disagrees is
not driven on. And the way around an obstacle in the way home (``homing.detour_heading``)."""

import math

import pytest

from omnihoming import homing
from omnihoming.scanfile import Scan


def _guess(phi, x, y, sigma_mm=10.0, phi_sigma=1.0):
    return homing.Guess(phi, phi_sigma, x, y, (sigma_mm ** 2, 0.0, sigma_mm ** 2))


def test_a_move_carries_a_guess_along_the_way_it_went_in_the_targets_frame():
    # the robot 1000 mm along the target frame's x (α = 0) and turned φ = 90°: home is
    # α + 180° − φ = 90° in its own frame. Driving 600 mm that way moves it along 90° + φ = 180°
    # of the target's frame, to (400, 0), and turning by turn_for(90°) = 90° makes φ 180°.
    g = _guess(90.0, 1000.0, 0.0).moved(90.0, 600.0)
    assert (g.x_mm, g.y_mm) == pytest.approx((400.0, 0.0), abs=1e-9)
    assert g.phi_deg == pytest.approx(180.0)
    # the move's errors join the covariance: along the way (x here) the distance's share,
    # DR_DISTANCE_SIGMA_FRAC × 600 mm; across it (y) 600 mm × the turn's and drift's σ with φ's
    # own σ, √(σ_turn² + (drift × 0.6 m)² + σ_φ²) in radians
    along = homing.DR_DISTANCE_SIGMA_FRAC * 600.0
    s_turn = math.hypot(homing.DR_TURN_SIGMA_DEG, homing.DR_DRIFT_SIGMA_DEG_PER_M * 0.6)
    across = 600.0 * math.radians(math.hypot(s_turn, 1.0))
    assert g.cov[0] == pytest.approx(100.0 + along ** 2)
    assert g.cov[2] == pytest.approx(100.0 + across ** 2)
    assert g.cov[1] == pytest.approx(0.0, abs=1e-6)
    assert g.phi_sigma_deg == pytest.approx(math.hypot(1.0, s_turn))


def test_a_holonomic_base_keeps_its_rotation():
    g = _guess(90.0, 1000.0, 0.0).moved(90.0, 600.0, turns=False)
    assert g.phi_deg == pytest.approx(90.0)
    assert (g.x_mm, g.y_mm) == pytest.approx((400.0, 0.0), abs=1e-9)


def test_an_answer_agrees_with_a_guess_within_their_joint_sigma():
    here = _guess(180.0, 400.0, 0.0, sigma_mm=30.0, phi_sigma=2.0)
    # joint σ per axis √(30² + 30² + DR_FLOOR_MM²) = 47.0 mm: 100 mm off is 2.1 σ, agreed;
    # 200 mm off is 4.3 σ (over DR_AGREE_SIGMAS), not
    assert here.agrees(_guess(180.0, 500.0, 0.0, sigma_mm=30.0, phi_sigma=2.0))
    assert not here.agrees(_guess(180.0, 600.0, 0.0, sigma_mm=30.0, phi_sigma=2.0))
    d, sig, dphi, _ = here.off(_guess(180.0, 400.0, 200.0, sigma_mm=30.0, phi_sigma=2.0))
    assert d == pytest.approx(200.0) and sig == pytest.approx(200.0 / math.sqrt(2 * 900 + 400))
    # within DR_AGREE_MIN_MM whatever the σ
    tight = _guess(180.0, 400.0, 0.0, sigma_mm=1.0, phi_sigma=2.0)
    assert tight.agrees(_guess(180.0, 430.0, 0.0, sigma_mm=1.0, phi_sigma=2.0))
    # a rotation off by more than 3 joint σ (2.8°) and DR_PHI_FLOOR_DEG: not the same answer,
    # wherever it puts the robot (180° off: a symmetric room's other explanation)
    assert not here.agrees(_guess(192.0, 400.0, 0.0, sigma_mm=30.0, phi_sigma=2.0))
    assert not here.agrees(_guess(0.0, 400.0, 0.0, sigma_mm=30.0, phi_sigma=2.0))
    assert here.agrees(_guess(188.0, 400.0, 0.0, sigma_mm=30.0, phi_sigma=2.0))


def _scan(ranges):
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=360.0 / len(ranges),
                ranges_mm=list(ranges), max_mm=10000)


def test_the_way_around_an_obstacle_is_the_free_corridor_nearest_home():
    # 3 m of room all round, readings of 400 mm straight ahead over ±10°: the sonar's 15° cones
    # show free all but ±3.25° there (``free_range_mm``: the bearings no 3 m reading's cone holds,
    # on the 0.5° grid), an obstacle ±2.5° wide. A heading h is blocked while that lies within the
    # corridor (robot 100 + 20 mm + along·tan 3°): at 15° its edge at 3.25° is 400 sin 11.75° =
    # 81 mm aside (blocked), at 30° 400 sin 26.75° = 180 mm (> 120 + 357·tan 3° = 139: free): the
    # first free one, 15° apart from home, the left side first.
    ranges = [3000] * 360
    for k in range(-10, 11):
        ranges[k % 360] = 400
    scan = _scan(ranges)
    assert homing.detour_heading(scan, 0.0, 300.0) == (30.0, 300.0)
    assert homing.detour_heading(scan, 0.0, 300.0, side=-1) == (330.0, 300.0)
    # home 90° away from the obstacle: that way is free already at 15° off
    assert homing.detour_heading(scan, 90.0, 300.0) == (105.0, 300.0)
    # walled in 500 mm all round: no way of 300 mm (+ 250 mm clearance) is free
    assert homing.detour_heading(_scan([500] * 360), 0.0, 300.0) is None
