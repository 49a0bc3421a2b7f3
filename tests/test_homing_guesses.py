"""Where a scan with no answer, and nothing remembered to go by, explores (``homing.guess_heading``,
GUESS_ORDER): home under the likeliest rotation, else the middle of the room the sonar shows, else
home under the echoes' best pose. The loop runs on stand-in scans (a room 3000 mm away all round:
every way free) whose solves give no answer; which guess gives a way is set by hand."""

import pytest

from conftest import RecordingMover
from omnihoming import homing
from omnihoming.method.solve import Solution
from omnihoming.scanfile import Scan


def _run(monkeypatch, likely, middle, echoes, scans=2):
    none = Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                    answerable=False, reason="no rotation", uncertainty={})
    max_steps = scans
    scans = [Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[3000] * 360,
                  max_mm=10000) for _ in range(scans)]
    later = iter(scans[1:])
    monkeypatch.setattr(homing, "take_scan", lambda dev, raw=True: [next(later)])
    monkeypatch.setattr(homing, "solve", lambda target, current, **k: none)
    monkeypatch.setattr(homing, "estimate_rotation", lambda *a, **k: None)
    monkeypatch.setattr(homing, "joint_answer", lambda *a, **k: (None, "no pose"))
    monkeypatch.setattr(homing, "likely_heading", lambda *a, **k: likely)
    monkeypatch.setattr(homing, "middle_heading", lambda *a, **k: middle)
    monkeypatch.setattr(homing, "echo_heading", lambda *a, **k: echoes)
    dev = type("Dev", (), {"info": {"board": "none"}})()
    mover = RecordingMover()
    run = homing.home_to(dev, "home", scans[0], mover, max_steps=max_steps, first_scan=scans[0])
    return mover.moves, run


def test_with_no_answer_the_middle_of_the_room_goes_before_the_echoes_best_pose(monkeypatch):
    # the echoes' best pose says 30°, the middle of the room 200°: the middle (on go's captures
    # of development seeds 1101-1171 with world seeds 296370-296449, the first scans with no
    # answer pointed within 30° of the true way home more often the middle's way than the
    # echoes': docs/CHANGED-WORLDS.md, "`go` in a changed world"); an exploratory move, 700 mm
    moves, run = _run(monkeypatch, likely=None, middle=200.0, echoes=30.0)
    assert moves[0] == (pytest.approx(200.0), homing.EXPLORE_MM)
    assert run.steps[0].explore_towards == homing.TOWARDS_MIDDLE


def test_the_likeliest_rotation_goes_first_and_the_echoes_last(monkeypatch):
    moves, run = _run(monkeypatch, likely=120.0, middle=200.0, echoes=30.0)
    assert moves[0][0] == pytest.approx(120.0)
    assert run.steps[0].explore_towards == homing.TOWARDS_ROTATION
    moves, run = _run(monkeypatch, likely=None, middle=None, echoes=30.0)
    assert moves[0][0] == pytest.approx(30.0)
    assert run.steps[0].explore_towards == homing.TOWARDS_ECHOES
    # none gives a way: where the sonar shows the most room (every way alike here: the middle of
    # the one run of them, 180°)
    moves, run = _run(monkeypatch, likely=None, middle=None, echoes=None)
    assert run.steps[0].explore_towards == homing.TOWARDS_ROOM


def test_after_an_exploratory_move_the_likeliest_rotation_is_not_a_guess(monkeypatch):
    # two scans with no answer: the first explores towards the likeliest rotation's way (120°),
    # the second towards the middle of the room (200°) though the likeliest rotation gives a way
    # too (AFTER_MOVE_ORDER: on go's captures the likeliest rotation's way from a second scan
    # with no answer led away more often than the middle's)
    moves, run = _run(monkeypatch, likely=120.0, middle=200.0, echoes=30.0, scans=3)
    assert [m[0] for m in moves] == [pytest.approx(120.0), pytest.approx(200.0)]
    assert [s.explore_towards for s in run.steps[:2]] == [homing.TOWARDS_ROTATION,
                                                           homing.TOWARDS_MIDDLE]
