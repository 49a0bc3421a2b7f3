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
    # a wide σ: 600 mm, σ_l 290 (under half of l, as a tentative answer asks), σ_α 30°:
    # σ_v = √(290² + (600 · 0.5236)²) = √(84100 + 98696) = 427.6, l − σ_v = 172.4 < l / 2 = 300
    # = NEAR_MM: 300
    assert homing.last_step(_echo_answer(600.0, sigma_l=290.0, sigma_alpha=30.0)) == pytest.approx(300.0)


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


def _run(monkeypatch, answers, explore_moves=2, max_steps=5):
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
                         explore_moves=explore_moves)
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
