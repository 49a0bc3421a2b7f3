"""The core bench's accuracy machinery on a few generated pairs (the full run is `homing bench`)."""

import math

import pytest

from omnihoming.bench import core
from omnihoming.evaluation import scenes
from omnihoming.evaluation.evaluate import evaluate, summarise


@pytest.fixture(scope="module")
def few_pairs():
    return scenes.generate_pairs(3, seed=core.BENCH_SEED)


def test_evaluate_reports_every_mode_and_both_baselines(few_pairs):
    errs = evaluate(few_pairs)
    assert set(errs) == {"fuzzy", "singleton", "measured", "robust", "alv", "icp"}
    for m, e in errs.items():
        assert len(e["alpha"]) == len(few_pairs)
    assert all(math.isnan(x) for x in errs["alv"]["l"])  # ALV is bearing-only
    s = summarise(errs)
    assert s["alv"]["l_err_mm"] == "no distance (bearing-only)"
    # On these generated rooms the fuzzy answer is close (bench goal: median ≤ 15 mm, 1°).
    assert s["fuzzy"]["pos_err_median_mm"] < 60.0
    assert s["fuzzy"]["alpha_err_median_deg"] < 3.0
    assert s["fuzzy"]["answered"] == len(few_pairs)


def test_summarise_counts_no_answer_as_infinite_error():
    errs = {"x": {"l": [1.0, math.inf], "alpha": [0.5, math.inf], "pos": [2.0, math.inf],
                  "l_z": [], "alpha_z": []}}
    s = summarise(errs)["x"]
    assert s["l_err_median_mm"] is None  # median of [1, inf] is inf: reported as no figure
    assert s["answered"] == 1


def test_mismatch_experiment_injects_wrong_pairs(few_pairs):
    mis, injected = core.mismatch_experiment(few_pairs)
    assert injected >= 1
    assert len(mis["one_injected"]["robust"]["pos"]) == injected
    s = summarise(mis["one_injected"])
    # A pair 0.5–1.5 m off: robust fusion's error stays small (it gets weight 0).
    assert s["robust"]["pos_err_median_mm"] < 60.0
