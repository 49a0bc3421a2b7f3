"""A supported answer whose way home is blocked is driven round what blocks it in one step, two
legs (``homing.round_legs``): the first free as a drive home is (``blocked_mm``), the second clear
of every place the sonar does not show free up to ROUND_SHADOW_MM beyond (``clear_of``), the pair
of the shortest way. Every expected value follows from the rules' definitions on a constructed
room: every reading 3000 mm but a box 400 mm ahead, the readings from 340° to 20°."""

import pytest

from omnihoming import homing
from omnihoming.method import rotation
from omnihoming.method.solve import Solution
from omnihoming.scanfile import Scan


def _box_ahead():
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, max_mm=10000,
                ranges_mm=[400 if (k <= 20 or k >= 340) else 3000 for k in range(360)])


def test_what_the_sonar_does_not_show_free_is_clear_only_beyond_a_shadow():
    assert homing.ROUND_SHADOW_MM == 900.0
    scan = _box_ahead()
    # a bearing is free out to the farthest reading whose 15° cone holds it: up to 13.5° off ahead
    # only the 400 mm readings do (the first 3000 mm one, at 21°, holds 13.5°-28.5°)
    assert list(homing.free_range_mm(scan, [13.25, 13.75])) == [400.0, 3000.0]
    # ahead: nearer than 400 mm clear, 400-1300 mm (the box and what may stand behind it) not,
    # beyond clear; 400 mm aside of 1000 mm ahead (21.8° off) clear
    got = homing.clear_of(scan, [[350, 0], [1000, 0], [1350, 0], [1000, 400]])
    assert list(got) == [True, False, True, True]


def test_the_way_home_blocked_by_a_box_is_driven_round_it_in_two_legs():
    scan = _box_ahead()
    assert homing.blocked_mm(scan, 0.0, 2000.0) == pytest.approx(389.35, abs=0.01)
    # home 2000 mm ahead: at 15° and 30° off the first leg's corridor (120 mm + a·tan 3° each
    # side) meets the box's edge (13.5°, 400 mm: 114 mm aside of the 30° way, 383 mm along) before
    # the second leg could clear the shadow; 45° for 1300 mm clears it, and the second leg from
    # there (1300·(cos 45°, sin 45°) = (919, 919)) to (2000, 0): 1419 mm towards 319.6°. The
    # right side is as long (the room is symmetric): the left is tried first.
    (h1, d1), (h2, d2) = homing.round_legs(scan, 0.0, 2000.0)
    assert (h1, d1) == (45.0, 1300.0)
    assert h2 == pytest.approx(319.62, abs=0.01) and d2 == pytest.approx(1418.82, abs=0.01)
    # touching towards 60° (just bumped there): no first leg within 90° of it, so the right side
    (h1, d1), (h2, d2) = homing.round_legs(scan, 0.0, 2000.0, touching_deg=60.0)
    assert (h1, d1) == (315.0, 1300.0) and h2 == pytest.approx(40.38, abs=0.01)
    # home 1200 mm ahead lies in the shadow (400-1300 mm): no way there is known clear
    assert homing.round_legs(scan, 0.0, 1200.0) is None
    # the room open all round: nothing blocks, and the first leg tried (15° left, 100 mm) with a
    # straight second leg is the shortest pair
    open_room = Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, max_mm=10000,
                     ranges_mm=[3000] * 360)
    assert homing.round_legs(open_room, 0.0, 2000.0)[0] == (15.0, 100.0)


class _StuckMover:
    """A base against what the sonar does not show (a walking person's way): every move turns as
    asked and bumps at once, 0 mm driven."""

    turns = True

    def __init__(self):
        self.moves, self.phi_deg = [], 0.0

    def move(self, heading_deg, distance_mm):
        self.moves.append((heading_deg, distance_mm))
        self.phi_deg = (self.phi_deg + homing.turn_for(heading_deg)) % 360.0
        return homing.Moved(0.0, bumped=True)


def _box_turned(phi_deg):
    """The box-ahead room seen by a robot turned by ``phi_deg`` (ccw): the box at −φ."""
    k0 = int(round(phi_deg)) % 360
    box = _box_ahead().ranges_mm
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, max_mm=10000,
                ranges_mm=[box[(k + k0) % 360] for k in range(360)])


def test_after_two_steps_round_that_bump_the_loop_goes_by_the_rules_before(monkeypatch):
    # the robot 2000 mm from the place, the box between, turning as asked and never moving
    # (every move bumps at once); every solve a supported answer (8 pairs, σ_l 5 mm) with the
    # robot's true turn, so dead reckoning agrees: each scan finds the way home blocked. Seen in
    # go's trials (the final check's seed 1821 with world seed 297680, evaluation-297700-people
    # #22): with no bound the loop tried 7 steps round from one spot, each bumping at once, until
    # the step limit.
    assert homing.ROUND_MAX_BUMPS == 2
    mover = _StuckMover()
    unc = {"pairs_used": 8, "agreement": 0.9, "l_sigma_mm": 5.0, "alpha_sigma_deg": 0.2}

    def answer(target, current, **k):
        phi = mover.phi_deg  # home at −φ in the turned frame (α 180°: the place straight ahead)
        return Solution(mode="robust", l_mm=2000.0, alpha_deg=180.0,
                        home_heading_deg=(180.0 + 180.0 - phi) % 360.0, answerable=True,
                        reason=None, uncertainty=dict(unc), n_target=20,
                        rotation=rotation.given(phi, 0.2))

    monkeypatch.setattr(homing, "take_scan", lambda dev, raw=True: [_box_turned(mover.phi_deg)])
    monkeypatch.setattr(homing, "solve", answer)
    monkeypatch.setattr(homing, "estimate_rotation", lambda *a, **k: None)
    dev = type("Dev", (), {"info": {"board": "none"}})()
    first = _box_turned(0.0)
    assert homing.supports(answer(None, first))[0]
    run = homing.home_to(dev, "home", first, mover, max_steps=8, first_scan=first)
    rounds = [s for s in run.steps if not s.explore and (s.doubt or "").startswith(
        "the way home is blocked") and s.bumped]
    # the first two scans go round (each its first leg only: it bumped at once), dead reckoning
    # agreeing; then the rules before: exploratory moves round it (EXPLORE_MOVES, 2), then a stop
    assert [s.step for s in rounds] == [1, 2]
    assert all(s.second_leg is None for s in rounds)
    assert [s.dead_reckoning for s in run.steps[1:]] == ["agrees"] * (len(run.steps) - 1)
    assert [s.explore for s in run.steps[2:4]] == [True, True]
    assert not run.arrived and run.reason.startswith("blocked") and len(run.steps) == 5
