"""tools/go_trials.py's count of the steps driven on a confident wrong answer (an error beyond
max(100 mm, 3 σ_v), ``evaluation.evaluate.confident_wrong``): a step driven on its own answer, and
the last chance on a remembered one (``Step.remembered_from``), which acts on the answer of the
step that gave it, as that step's scan said it; an exploratory move acts on no answer's distance."""

import importlib.util

from omnihoming.fw import FIRMWARE_DIR
from omnihoming.homing import HomingRun, Step


def _go_trials():
    spec = importlib.util.spec_from_file_location("go_trials", FIRMWARE_DIR.parent / "tools" / "go_trials.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _step(n, answerable=True, l_mm=800.0, true_mm=800.0, moved=300.0, **kw):
    # σ_l 10 mm, σ_α 1°: σ_v at 800 mm = √(10² + (800 · 0.01745)²) = √(100 + 194.9) = 17.2 mm, so
    # anything farther than max(100, 51.5) = 100 mm from the truth is confidently wrong
    return Step(step=n, answerable=answerable, l_mm=l_mm if answerable else None,
                alpha_deg=30.0 if answerable else None, home_heading_deg=None,
                uncertainty={"l_sigma_mm": 10.0, "alpha_sigma_deg": 1.0} if answerable else {},
                moved_mm=moved, true_error_mm=true_mm, true_alpha_deg=30.0, **kw)


def test_a_last_chance_on_a_remembered_answer_counts_as_driven_on_that_answer():
    count = _go_trials()._driven_on_confident_wrong
    # step 1's answer says 800 mm where the truth is 1000 (200 mm off along the same bearing:
    # confidently wrong); explored from (not counted); step 3, with no answer, drives on it
    wrong = [_step(1, true_mm=1000.0, explore=True), _step(2, answerable=False, explore=True),
             _step(3, answerable=False, last_chance=True, remembered_from=1)]
    assert count(HomingRun("p", False, "", steps=wrong)) == 1
    # the same, the remembered answer 50 mm off (within 100 mm): none
    right = [_step(1, true_mm=850.0, explore=True), _step(2, answerable=False, explore=True),
             _step(3, answerable=False, last_chance=True, remembered_from=1)]
    assert count(HomingRun("p", False, "", steps=right)) == 0
    # a last chance that did not move (a bump at once) drives on nothing
    stuck = wrong[:2] + [_step(3, answerable=False, last_chance=True, remembered_from=1, moved=0.0)]
    assert count(HomingRun("p", False, "", steps=stuck)) == 0
    # a step driven on its own wrong answer counts; the same as an exploratory move does not
    assert count(HomingRun("p", False, "", steps=[_step(1, true_mm=1000.0)])) == 1
    assert count(HomingRun("p", False, "", steps=[_step(1, true_mm=1000.0, explore=True)])) == 0
