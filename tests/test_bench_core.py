"""The core bench's accuracy figures come out the same from worker processes as from one serial
evaluation of each set (the full-size run is `homing bench`)."""

import argparse
import json
import os
import types

import numpy as np
import pytest

from omnihoming.bench import Pool, core
from omnihoming.commands import bench as bench_cmd
from omnihoming.evaluation import oracle, scenes
from omnihoming.evaluation.evaluate import evaluate, summarise

# 5 pairs: a whole room of 4 and one pair of the next (two accuracy tasks of core.CHUNK = 4 pairs,
# the second one cut short); 2 of them turned, 1 rolled; 1 short-baseline pair; 1 oracle box; the
# baselines on the first 3 pairs.
SIZES = (5, 2, 1, 1, 1)
N_BASE = 3


@pytest.fixture(scope="module")
def parallel():
    return core.accuracy_figures(*SIZES, workers=2, n_base=N_BASE)


@pytest.mark.slow
def test_parallel_figures_equal_one_serial_evaluation_per_set(parallel):
    report, pairs = parallel
    n_pairs, n_turned, n_rolled, n_short, n_exact = SIZES
    serial = scenes.generate_pairs(n_pairs, seed=core.BENCH_SEED)
    assert [(p.room_seed, p.truth_l_mm) for p in pairs] == [(p.room_seed, p.truth_l_mm) for p in serial]
    assert [p.room_seed for p in pairs] == [core.BENCH_SEED] * 4 + [core.BENCH_SEED + 1]

    acc = dict(report["accuracy"])
    assert (acc.pop("pairs"), acc.pop("seed"), acc.pop("baseline_pairs")) == (n_pairs, core.BENCH_SEED, N_BASE)
    want = summarise(evaluate(serial, compass=True, baselines=False))
    want.update(summarise(evaluate(serial[:N_BASE], modes=(), baselines=True)))
    assert acc == want and acc["icp"]["pairs"] == N_BASE

    mis, injected = core.mismatch_experiment(serial)
    want = {name: summarise(e) for name, e in mis.items()}
    want["pairs_with_injected_mismatch"] = injected
    assert report["mismatch"] == want

    turned = dict(report["turned"])
    aligned, rolled = turned.pop("aligned_same_pairs"), turned.pop("rolled_arrays")
    assert turned.pop("pairs") == n_turned
    assert turned == summarise(evaluate(scenes.turned_pairs(n_turned, seed=core.BENCH_SEED),
                                        baselines=False, compass=True))
    assert aligned == summarise(evaluate(serial[:n_turned], modes=("fuzzy", "robust"), baselines=False,
                                         known=True))
    # told the turn (0 for these aligned pairs), the solver holds it: no rotation error at all
    assert aligned["known_robust"]["rotation_err_p90_deg"] == 0.0
    k = int(np.random.default_rng(core.BENCH_SEED).integers(0, 360))
    sp = serial[0]
    one_rolled = scenes.ScenePair(sp.target, scenes.rolled_scan(sp.current, k), sp.truth_l_mm,
                                  sp.truth_alpha_deg, sp.room_seed, None, float(k))
    assert rolled == dict(summarise(evaluate([one_rolled], modes=("fuzzy", "robust"), baselines=False)),
                          pairs=n_rolled)

    short = scenes.generate_pairs(n_short, seed=core.SHORT_SEED, min_baseline_mm=30.0,
                                  max_baseline_mm=300.0)
    assert report["short_baselines"] == dict(summarise(evaluate(short, baselines=False)),
                                             pairs=n_short)
    assert report["exactness"] == oracle.exactness_report(n_exact, np.random.default_rng(4))
    # 2 scans per pair, short ones too, and the turned pairs' current scans again
    assert report["work"]["workers"] == 2
    assert report["work"]["scans_rendered"] == 2 * (n_pairs + n_short) + n_turned


def _square(x):
    return x * x


def test_pool_returns_results_in_call_order_with_any_number_of_workers():
    items = list(range(7))
    for workers in (1, 2):
        with Pool(workers) as pool:
            assert pool.map(_square, items) == [x * x for x in items]
            assert pool.submit(_square, 9).result() == 81


def _prepare_in_a_worker(quick, full):
    return {"pid": os.getpid(), "quick": quick, "full": full}


_RAN = []  # what ran in this process, in order


def _prepare_over_the_pool(quick, full, pool):
    _RAN.append("prepare c")
    return {"squares": pool.map(_square, [1, 2, 3]), "workers": pool.workers}


def test_homing_bench_runs_every_prepare_before_any_section_and_hands_its_result_over(monkeypatch, capsys):
    ran = _RAN

    def section(name, prepare=None):
        def run(quick, prepared=None):
            ran.append(name)
            return {"prepared": prepared}
        mod = types.SimpleNamespace(SECTION=name, run=run)
        if prepare is not None:
            mod.prepare = prepare
        return name, mod
    fake = [section("a", _prepare_in_a_worker), section("b"), section("c", _prepare_over_the_pool)]
    monkeypatch.setattr(bench_cmd, "sections", lambda: fake)
    for workers in (1, 2):
        ran.clear()
        args = argparse.Namespace(json=True, only=None, quick=True, full=False, workers=workers)
        assert bench_cmd.run(args) == 0
        report = json.loads(capsys.readouterr().out)
        assert ran == ["prepare c", "a", "b", "c"]  # the untimed work first, then each section
        a = report["a"]["prepared"]
        assert (a["quick"], a["full"]) == (True, False)
        # one call in a worker process (in this one when there is one worker)
        assert (a["pid"] == os.getpid()) == (workers == 1)
        assert report["b"] == {"prepared": None}
        # the pool: one process per worker, a one-call prepare (a's) one of its calls
        assert report["c"]["prepared"] == {"squares": [1, 4, 9], "workers": workers}
