"""tools/go_misses.py compare: two captures of the same trials, the trials whose fate changed.
The captures are written by hand in go_trials' form (trials_detail rows and home_to's runs), so each
expected value is read off them: trial 1 home in both (not listed), trial 2 home only in the
second, trial 3 refused as not near in both."""

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# (go_misses puts tools/ on sys.path itself, for go_trials)
spec = importlib.util.spec_from_file_location("go_misses", REPO / "tools" / "go_misses.py")
go_misses = importlib.util.module_from_spec(spec)
spec.loader.exec_module(go_misses)


def _row(start, arrived, scans, final_mm, reason="", not_near=False):
    return {"world": "sparse-all", "start": start, "start_mm": 1500, "not_near": not_near,
            "arrived": arrived, "lost": False, "scans": scans, "final_mm": final_mm,
            "answered_any": False, "reason": reason}


def _step(answerable, moved_mm=0.0, explore=False):
    return {"step": 1, "answerable": answerable, "l_mm": 900.0 if answerable else None,
            "alpha_deg": 10.0 if answerable else None, "uncertainty": {"pairs_used": 5},
            "explore": explore, "turn_deg": 30.0 if moved_mm else None, "moved_mm": moved_mm,
            "true_distance_mm": 905.0, "true_alpha_deg": 10.0, "explore_towards": None,
            "pose": {"x_mm": 0, "y_mm": 0, "heading_deg": 0.0}}


def _capture(second_home):
    target = {"meta": {"pose": {"x_mm": 1000, "y_mm": 0, "heading_deg": 0.0}}}
    home = {"steps": [_step(True, 900.0), _step(True)], "target": target}
    never = {"steps": [_step(False, 700.0, True), _step(False)], "target": target}
    rows = [_row([0, 0, 0.0], True, 2, 5.0),
            _row([10, 0, 0.0], True, 3, 4.0) if second_home
            else _row([10, 0, 0.0], False, 2, 1500.0, reason="no answer: nothing in common"),
            _row([20, 0, 0.0], False, 0, 0.0, not_near=True)]
    return {"within_mm": 50.0, "max_scans": 4, "trials_detail": rows,
            "runs": [home, home if second_home else never, None]}


def test_compare_lists_the_trial_whose_outcome_changed():
    got = go_misses.compare(_capture(False), _capture(True))
    assert got["home"] == [1, 2]
    assert [c["trial"] for c in got["changed"]] == [2]
    change = got["changed"][0]
    assert change["a"].startswith("never answered") and change["b"] == "home"
    assert change["steps"][0][0].startswith("no answer") and "explored 700 mm" in change["steps"][0][0]
    assert change["steps"][0][1].startswith("says 900 mm") and "drove 900 mm" in change["steps"][0][1]


def test_compare_refuses_captures_of_other_trials():
    other = _capture(True)
    other["trials_detail"][1]["start"] = [11, 0, 0.0]
    with pytest.raises(go_misses.BadCapture):
        go_misses.compare(_capture(False), other)
