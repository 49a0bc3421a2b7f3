"""The last chance of a run whose exploratory moves are spent (``homing.last_step``): once in a
run, a tentative answer (the echoes fixed its pose on fewer feature pairs than carry it) of at
least LAST_MIN_PAIRS pairs whose echoes' pose leads the next distinct one by LAST_MIN_LEAD is
explored towards for a step bounded by its σ and by an exploratory move, rather than the run
stopping there. Every expected step follows from the rule's definition (l − σ_v, at least l / 2
and min(l, NEAR_MM), at most the exploratory move, EXPLORE_MM by default; σ_v =
√(σ_l² + (l·σ_α)²))."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import RecordingMover
from omnihoming import homing
from omnihoming.method import echofit, rotation
from omnihoming.method.solve import Solution
from omnihoming.scanfile import Scan


def _echo_answer(l_mm, used=2, inliers=0.7, alternative=0.5, sigma_l=8.0, sigma_alpha=0.5,
                 n_target=7, alpha=110.0, phi=300.0):
    unc = {"pairs_used": used, "agreement": 0.0, "l_sigma_mm": sigma_l,
           "alpha_sigma_deg": sigma_alpha}
    ans = Solution(mode="robust", l_mm=l_mm, alpha_deg=alpha,
                   home_heading_deg=(alpha + 180.0 - phi) % 360.0, answerable=True, reason=None,
                   uncertainty=unc, n_target=n_target, rotation=rotation.given(phi, 0.5))
    x, y = l_mm * math.cos(math.radians(alpha)), l_mm * math.sin(math.radians(alpha))
    fit = echofit.EchoFit(phi_deg=phi, d_mm=np.array([x, y]), cov=np.eye(3), inliers=inliers)
    evidence = {"echo_inliers": inliers}
    if alternative is not None:
        evidence["echo_alternative_inliers"] = alternative
    ans.rotation = dataclasses.replace(rotation.given(phi, 0.5), echo=fit, evidence=evidence)
    return ans


def test_a_clear_tentative_answer_of_two_pairs_is_the_last_chance():
    assert (homing.LAST_MIN_PAIRS, homing.LAST_MIN_LEAD, homing.EXPLORE_MM) == (2, 0.05, 700.0)
    ans = _echo_answer(620.0)
    # remembered, not driven on, as any tentative answer (two pairs are below ECHO_MIN_PAIRS = 3)
    assert not homing.supports(ans)[0] and homing.weak_step(ans) is None
    assert homing.tentative(ans) is not None
    # 620 mm, σ_l 8, σ_α 0.5°: σ_v = √(8² + (620 · 0.0087266)²) = √(64 + 29.27) = 9.66 mm
    across = 620.0 * math.radians(0.5)
    assert homing.last_step(ans) == pytest.approx(620.0 - math.hypot(8.0, across))
    # no alternative pose at all: the lead is the share laid (0.7)
    assert homing.last_step(_echo_answer(620.0, alternative=None)) == pytest.approx(620.0 - math.hypot(8.0, across))
    # 834 mm: l − σ_v (823 mm) is more than an exploratory move: 700 mm; a shorter move, 500
    assert homing.last_step(_echo_answer(834.0)) == 700.0
    assert homing.last_step(_echo_answer(834.0), 500.0) == 500.0
    # near the place (250 mm ≤ NEAR_MM): the whole of it
    assert homing.last_step(_echo_answer(250.0, sigma_l=30.0)) == pytest.approx(250.0)
    # 400 mm, σ_l 150, σ_α 0.5°: σ_v = √(150² + 3.49²) = 150.04, l − σ_v = 249.96 < NEAR_MM: 300
    assert homing.last_step(_echo_answer(400.0, sigma_l=150.0)) == pytest.approx(300.0)
    # a wide σ: 600 mm, σ_l 290 (under half of l, as a tentative answer asks), σ_α 30°:
    # σ_v = √(290² + (600 · 0.5236)²) = √(84100 + 98696) = 427.6, over half of l (300): no last
    # chance (LAST_MAX_SIGMA_V_FRACTION; go's trials drove one on such an answer, 353 mm with σ_v
    # 230 mm, 2.9 m from the truth); σ_α 5° (σ_v √(84100 + 52.36²) = 294.7 mm) is within it:
    # l − σ_v = 305.3
    assert homing.LAST_MAX_SIGMA_V_FRACTION == homing.MAX_SIGMA_FRACTION == 0.5
    assert homing.last_step(_echo_answer(600.0, sigma_l=290.0, sigma_alpha=30.0)) is None
    sigma_v = math.hypot(290.0, 600.0 * math.radians(5.0))
    assert sigma_v == pytest.approx(294.7, abs=0.05)
    assert homing.last_step(_echo_answer(600.0, sigma_l=290.0, sigma_alpha=5.0)) == pytest.approx(600.0 - sigma_v)


def test_what_is_not_the_last_chance():
    # one pair or none (100 right, 7 wrong and 10 right, 6 wrong on go's captures)
    assert homing.last_step(_echo_answer(834.0, used=1)) is None
    assert homing.last_step(_echo_answer(834.0, used=0)) is None
    # the echoes lay another pose about as well: a lead of 0.04 < 0.05; 0.06 is enough
    assert homing.last_step(_echo_answer(834.0, inliers=0.56, alternative=0.52)) is None
    assert homing.last_step(_echo_answer(834.0, inliers=0.61, alternative=0.55)) is not None
    # not tentative: three pairs (carried, driven the whole way), a place of 16 features or more,
    # σ_l over half the distance
    assert homing.last_step(_echo_answer(834.0, used=3)) is None
    assert homing.last_step(_echo_answer(834.0, n_target=16)) is None
    assert homing.last_step(_echo_answer(834.0, sigma_l=420.0)) is None


def _run(monkeypatch, answers, explore_moves=2, max_steps=5, said=None):
    """The loop on stand-in scans (a room 3000 mm away all round: every way free) whose solves
    give ``answers`` in turn (None: no answer), no joint answer and no preferred way to explore:
    what is tested is the loop's branch, with expectations derived by hand. → (moves, run)."""
    none = Solution(mode="robust", l_mm=None, alpha_deg=None, home_heading_deg=None,
                    answerable=False, reason="no rotation", uncertainty={})
    scans = [Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[3000] * 360,
                  max_mm=10000) for _ in answers]
    by_scan = {id(sc): (a if a is not None else none) for sc, a in zip(scans, answers)}
    later = iter(scans[1:])
    monkeypatch.setattr(homing, "take_scan", lambda dev, raw=True: [next(later)])
    monkeypatch.setattr(homing, "solve", lambda target, current, **k: by_scan[id(current)])
    monkeypatch.setattr(homing, "estimate_rotation", lambda *a, **k: None)
    monkeypatch.setattr(homing, "joint_answer", lambda *a, **k: (None, "no pose"))
    for name in ("likely_heading", "echo_heading", "middle_heading"):
        monkeypatch.setattr(homing, name, lambda *a, **k: None)
    dev = type("Dev", (), {"info": {"board": "none"}})()
    mover = RecordingMover()
    run = homing.home_to(dev, "home", scans[0], mover, max_steps=max_steps, first_scan=scans[0],
                         explore_moves=explore_moves,
                         say=(lambda m: None) if said is None else said.append)
    return mover.moves, run


def test_with_the_moves_spent_the_loop_takes_the_last_chance_once(monkeypatch):
    ans = _echo_answer(834.0)
    # two scans with no answer (two exploratory moves, 700 mm each), then the tentative answer:
    # a step of 700 mm (l − σ_v = 823 mm, capped) towards its home direction (α + 180° − φ =
    # 110 + 180 − 300 = −10°: 350°); then the same answer again: not a second time — lost
    moves, run = _run(monkeypatch, [None, None, ans, ans])
    assert [m[1] for m in moves] == [700.0, 700.0, 700.0]
    assert moves[2][0] == pytest.approx(350.0)
    assert [s.last_chance for s in run.steps] == [False, False, True, False]
    assert run.steps[2].explore_towards == homing.TOWARDS_TENTATIVE and not run.steps[2].explore
    assert run.steps[2].as_dict()["last_chance"] is True
    assert not run.arrived and run.reason.startswith("lost")


def test_with_no_exploratory_moves_allowed_there_is_no_last_chance(monkeypatch):
    # --explore 0: the first doubtful answer ends the run, tentative or not
    moves, run = _run(monkeypatch, [_echo_answer(834.0)], explore_moves=0)
    assert moves == [] and [s.last_chance for s in run.steps] == [False]
    assert not run.arrived and run.reason.startswith("lost")


# -- the last chance on a tentative answer remembered since ------------------------------------


def _turn(h):
    """The relative turn that faces ``h`` (ccw, in (−180°, 180°]), written out again here."""
    t = (h + 180.0) % 360.0 - 180.0
    return 180.0 if t == -180.0 else t


def _after(phi, x, y, moves):
    """Where an answer (the robot at (x, y) from the place, its scanner turned by φ, the target
    scan's frame) says the robot is after ``moves`` ((heading in the scan's frame, mm) each, a
    base that turns to drive): each move goes along φ + heading and turns the scanner by it."""
    for h, m in moves:
        a = math.radians(phi + h)
        x, y, phi = x + m * math.cos(a), y + m * math.sin(a), phi + _turn(h)
    return phi, x, y


def test_a_remembered_guess_s_last_chance_is_towards_home_as_it_says_for_l_less_its_sigma():
    # home lies at −(x, y) in the target's frame, turned by −φ into the scan's: (600, 0) with
    # φ = 30° puts it at 180° − 30° = 150°; σ_v = √(400 + 900) = 36.06 mm (√ of the trace), so
    # the step is 600 − 36.06 = 563.94 mm (more than l / 2 and NEAR_MM, less than 700)
    g = homing.Guess(30.0, 1.0, 600.0, 0.0, (400.0, 0.0, 900.0))
    heading, step = g.last_chance()
    assert heading == pytest.approx(150.0) and step == pytest.approx(600.0 - math.sqrt(1300.0))
    # 1000 mm at (0, −1000), φ 0: home at 90°; l − σ_v = 985.9 mm, capped at the move, 700 (or 500)
    g = homing.Guess(0.0, 1.0, 0.0, -1000.0, (100.0, 0.0, 100.0))
    assert g.last_chance() == (pytest.approx(90.0), 700.0)
    assert g.last_chance(500.0)[1] == 500.0
    # 200 mm (within NEAR_MM): the whole of it, however wide σ is
    g = homing.Guess(0.0, 1.0, 200.0, 0.0, (90000.0, 0.0, 90000.0))
    assert g.last_chance()[1] == pytest.approx(200.0)


def test_the_shorter_way_goes_along_a_way_as_far_as_the_sonar_shows_it_free():
    # 1° readings: 3000 mm all round but 800 mm within 15° of 90° (one reading at 90°): the way
    # is free to 800 − EXPLORE_CLEAR_MM (250) = 550 mm
    assert (homing.EXPLORE_WINDOW_DEG, homing.EXPLORE_CLEAR_MM, homing.EXPLORE_MIN_MM) == (15.0, 250.0, 300.0)
    ranges = [3000] * 360
    ranges[90] = 800
    scan = Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=ranges, max_mm=10000)
    assert homing.shorter_way(scan, 90.0, 700.0) == (90.0, 550.0)
    assert homing.shorter_way(scan, 104.0, 700.0) == (104.0, 550.0)   # 90° is within its window
    assert homing.shorter_way(scan, 106.0, 700.0) == (106.0, 700.0)   # not: free the whole way
    assert homing.shorter_way(scan, 450.0, 500.0) == (90.0, 500.0)    # a move of 500 fits
    # free for less than EXPLORE_MIN_MM: none (540 − 250 = 290 mm); for a move of 120 mm (near
    # the place) 290 mm is enough: the whole of it
    ranges[90] = 540
    assert homing.shorter_way(scan, 90.0, 700.0) is None
    assert homing.shorter_way(scan, 90.0, 120.0) == (90.0, 120.0)
    # towards what the robot just bumped into (within BLOCKED_AHEAD_DEG, 90°): none
    assert homing.shorter_way(scan, 200.0, 700.0, touching_deg=250.0) is None
    assert homing.shorter_way(scan, 200.0, 700.0, touching_deg=300.0) == (200.0, 700.0)
    # no echo within the window says nothing: not free
    blank = Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[0] * 360,
                 max_mm=10000)
    assert homing.shorter_way(blank, 90.0, 700.0) is None


def test_with_the_moves_spent_and_no_answer_the_last_chance_is_a_remembered_tentative_answer(monkeypatch):
    # the first scan's answer is tentative (the echoes' on 2 pairs: remembered, explored towards,
    # 834 / 2 = 417 mm towards its home, 350°); the next two scans have no answer: an exploratory
    # move towards home as that doubtful answer, moved by the move, says (``TOWARDS_EARLIER``:
    # straight ahead after the turn of −10°, half the 417 mm left, at least EXPLORE_MIN_MM), then,
    # the moves spent, the last chance on the remembered answer, moved by both moves
    # (``_after``), for l − σ_v capped at 700 mm
    ans = _echo_answer(834.0)
    said = []
    moves, run = _run(monkeypatch, [ans, None, None, None], said=said)
    assert [m[1] for m in moves[:2]] == pytest.approx([417.0, 300.0]) and moves[0][0] == pytest.approx(350.0)
    assert abs(homing.wrap180(moves[1][0])) < 1e-6
    assert run.steps[1].explore_towards == homing.TOWARDS_EARLIER
    assert any(m.startswith("step 3: no answer") and "the last chance" in m
               and "the tentative answer of step 1, remembered since" in m for m in said), said
    phi, x, y = _after(300.0, *homing.polar_to_xy(834.0, 110.0), moves[:2])
    assert moves[2][0] == pytest.approx((math.degrees(math.atan2(-y, -x)) - phi) % 360.0)
    l_mm = math.hypot(x, y)
    assert 0.5 * l_mm <= moves[2][1] <= min(700.0, l_mm)
    assert [s.last_chance for s in run.steps] == [False, False, True, False]
    assert [s.remembered_from for s in run.steps] == [None, None, 1, None]
    assert [s.explore for s in run.steps] == [True, True, False, False]
    third = run.steps[2]
    assert third.explore_towards == homing.TOWARDS_TENTATIVE and not third.answerable
    assert third.as_dict()["remembered_from"] == 1
    # once in a run: the fourth scan has no answer either, and the run stops there
    assert len(moves) == 3 and not run.arrived and run.reason.startswith("no answer")


def test_an_answer_no_tentative_answer_cleared_is_not_remembered_for_the_last_chance(monkeypatch):
    # one feature pair (the last chance asks two): remembered for a confirmation, not for the
    # last chance; with the moves spent and no answer the run stops after 3 scans
    moves, run = _run(monkeypatch, [_echo_answer(834.0, used=1), None, None, None])
    assert len(moves) == 2 and [s.last_chance for s in run.steps] == [False] * 3
    assert not run.arrived and run.reason.startswith("no answer")


def test_a_remembered_answer_that_says_the_robot_is_at_the_place_is_no_last_chance(monkeypatch):
    # the first scan's tentative answer says 415 mm: explored towards, EXPLORE_MIN_MM (300 mm,
    # more than half of 415), then with no answer towards it again as it says, moved (115 mm
    # left, within NEAR_MM: NEAR_EXPLORE_MM, 120 mm); with the moves spent and still no answer
    # it says the robot is 5 mm from the place (the 120 mm overshoot), within the 20 mm
    # tolerance: no last chance of 5 mm (go's trials, seed 1531 with world seed 297190,
    # sparse-297193-furniture: such a step of 2.8 mm on an answer 1.65 m off), the run stops
    moves, run = _run(monkeypatch, [_echo_answer(415.0), None, None, None])
    assert [m[1] for m in moves] == pytest.approx([300.0, 120.0])
    phi, x, y = _after(300.0, *homing.polar_to_xy(415.0, 110.0), moves)
    assert math.hypot(x, y) == pytest.approx(5.0, abs=1e-6)
    assert [s.last_chance for s in run.steps] == [False, False, False]
    assert not run.arrived and run.reason.startswith("no answer")
    # 100 mm more to go (515 mm said): the last chance as before, the whole of it (within NEAR_MM)
    moves, run = _run(monkeypatch, [_echo_answer(515.0), None, None, None])
    assert [s.last_chance for s in run.steps][:3] == [False, False, True]
    assert moves[2][1] == pytest.approx(515.0 - sum(m[1] for m in moves[:2]), abs=1.0)


def _near(l_mm, phi, alpha=40.0):
    """An echoes' answer near the place: 2 feature pairs, σ_l 3 mm, rotation ``phi``."""
    return _echo_answer(l_mm, sigma_l=3.0, sigma_alpha=2.0, alpha=alpha, phi=phi)


def test_after_the_remembered_last_chance_arrival_needs_an_answer_that_agrees_with_it(monkeypatch):
    # no answer, then a tentative answer 250 mm out (within NEAR_MM: explored towards for
    # NEAR_EXPLORE_MM, 120 mm), then no answer: the last chance on it, moved, the whole of what
    # is left (l ≤ NEAR_MM), which puts the robot at the place as the answer says. A fourth scan
    # answering 5 mm (4 pairs, σ_l 15 mm: alone never an arrival, its σ_l over
    # ARRIVE_MAX_L_SIGMA_MM, 10 mm; an echoes' answer of 2 pairs arrives on nothing,
    # ECHO_CONFIRMED_ARRIVE_MIN_PAIRS) arrives only when it agrees with where that remembered
    # answer, moved, says the robot is — its rotation within 3σ + 3° of the moved one's (φ + the
    # turns of the two moves made since)
    def here(phi):
        return _echo_answer(5.0, used=4, sigma_l=15.0, sigma_alpha=2.0, alpha=40.0, phi=phi)
    first = _run(monkeypatch, [None, _near(250.0, 300.0), None, None])[0]
    assert first[1][1] == 120.0
    phi, x, y = _after(300.0, *homing.polar_to_xy(250.0, 40.0), first[1:2])
    assert first[2][1] == pytest.approx(math.hypot(x, y))
    phi, _, _ = _after(phi, x, y, first[2:3])
    moves, run = _run(monkeypatch, [None, _near(250.0, 300.0), None, here(phi % 360.0)])
    assert moves == first and run.steps[2].remembered_from == 2
    assert run.arrived and run.steps[3].dead_reckoning == "agrees"
    assert not homing.supports(here(phi), arriving=True)[0]
    assert not homing.supports(_near(5.0, phi), arriving=True, confirmed=True)[0]
    # the same answer turned 90° from it does not agree: no arrival; the few mm it says and a
    # new scan (within the tolerance, too unsure to arrive on), which has no answer: the end
    moves, run = _run(monkeypatch, [None, _near(250.0, 300.0), None,
                                    here((phi + 90.0) % 360.0), None])
    assert not run.arrived and run.steps[3].dead_reckoning is None
    assert moves[:3] == first and moves[3][1] == pytest.approx(5.0) and len(moves) == 4
    assert run.reason.startswith("no answer")


def test_an_echoes_pose_the_echoes_lay_another_about_as_well_is_not_driven_on():
    # the answer of go's trials that was driven on confidently wrong (seed 501, default-all, its
    # first scan: 4 feature pairs at a 28-feature place, the echoes' pose laying 0.378 of the
    # echoes and another 0.346): a lead of 0.032 < LAST_MIN_LEAD (0.05), not supported
    tied = _echo_answer(1343.0, used=4, inliers=0.378, alternative=0.346, n_target=28)
    ok, why = homing.supports(tied)
    assert homing.echo_lead(tied) == pytest.approx(0.032)
    assert not ok and why.startswith("the sonar's echoes lay another pose about as well")
    assert "38 % and 35 %" in why
    # the same pose a lead of 0.06 ahead (0.406 against 0.346) is driven on, as 4 pairs ask
    assert homing.supports(_echo_answer(1343.0, used=4, inliers=0.406, alternative=0.346,
                                        n_target=28)) == (True, None)
    # where dead reckoning confirms it (``confirmed``) the other pose is not where the robot is
    assert homing.supports(tied, confirmed=True)[0]
    # a pose the features fixed (no echoes' fit) carries no echoes' lead: their own rules hold
    features = dataclasses.replace(tied, rotation=dataclasses.replace(tied.rotation, echo=None))
    assert homing.echo_lead(features) is None and homing.supports(features) == (True, None)
    # no share given (a pose two scans gave, ``joint_answer``): nothing to compare
    joint = dataclasses.replace(tied, rotation=dataclasses.replace(tied.rotation, evidence={}))
    assert homing.echo_lead(joint) is None and homing.supports(joint) == (True, None)
