"""The core bench's accuracy machinery on a few generated pairs (the full run is `homing bench`)."""

import dataclasses
import math

import numpy as np
import pytest

from omnihoming.bench import core
from omnihoming.evaluation import scenes
from omnihoming.evaluation.evaluate import evaluate, summarise


@pytest.fixture(scope="module")
def few_pairs():
    return scenes.generate_pairs(3, seed=core.BENCH_SEED)


@pytest.mark.slow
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


@pytest.mark.slow
def test_mismatch_experiment_injects_wrong_pairs(few_pairs):
    mis, injected = core.mismatch_experiment(few_pairs)
    assert injected >= 1
    assert len(mis["one_injected"]["robust"]["pos"]) == injected
    s = summarise(mis["one_injected"])
    # A pair 0.5–1.5 m off: robust fusion's error stays small (it gets weight 0).
    assert s["robust"]["pos_err_median_mm"] < 60.0


def test_range_error_correlation_recovers_a_known_correlation_and_skips_other_echoes():
    # Rows (e_t, σ_t, e_c, σ_c) with corr(e_t/σ_t, e_c/σ_c) = 0.6 by construction; a sample
    # correlation of 20 000 draws has a standard error of (1 − ρ²)/√n ≈ 0.005.
    rng = np.random.default_rng(3)
    n, rho = 20_000, 0.6
    z1, z2 = rng.standard_normal(n), rng.standard_normal(n)
    s_t, s_c = rng.uniform(20, 60, n), rng.uniform(20, 60, n)
    rows = np.stack([s_t * z1, s_t, s_c * (rho * z1 + np.sqrt(1 - rho * rho) * z2), s_c], axis=1)
    got = scenes.range_error_correlation(rows)
    assert abs(got["corr"] - rho) < 0.03 and got["pairs"] == n
    # readings 0.5–2 m off are another surface's echo: left out, whatever their correlation
    other = np.stack([rng.uniform(500, 2000, 500), np.full(500, 40.0), rng.uniform(-2000, -500, 500),
                      np.full(500, 40.0)], axis=1)
    mixed = scenes.range_error_correlation(np.vstack([rows, other]))
    assert mixed["corr"] == got["corr"] and mixed["pairs"] == n


@pytest.mark.slow
def test_pair_range_errors_cast_the_truth_in_each_scans_own_frame():
    # The same pairs with the robot turned by 137° at the current place: the truth must be cast at
    # θ̂ + the scan's heading, or the current readings' errors would be metres, not centimetres.
    pairs = scenes.generate_pairs(2, seed=core.BENCH_SEED, keep_world=True)
    turned = dataclasses.replace(scenes.turned_pair(pairs[0], 137.0), world=pairs[0].world)
    for sp in (pairs[0], turned):
        e = scenes.pair_range_errors([sp])
        assert len(e) >= 5 and (e[:, 1] > 0).all() and (e[:, 3] > 0).all()
        # most readings are within 400 mm of the truth (79 % on the calibration scenes)
        assert np.mean(np.abs(e[:, 2]) < 400.0) > 0.6
