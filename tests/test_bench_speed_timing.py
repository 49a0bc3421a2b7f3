"""The bench's side-by-side timer (``bench.interleaved_times``) and the ratio it reports
(``bench.interleaved_ratio``): which calls run when, and the median of the rounds' own ratios."""

import pytest

from omnihoming.bench import interleaved_ratio, interleaved_times


def test_every_round_runs_each_call_in_turn_the_order_rotated():
    log = []
    fns = {name: (lambda name=name: log.append(name)) for name in "abc"}
    got = interleaved_times(fns, rounds=4, min_time_s=0.0)  # 0 s: each call once per round
    # round r starts with the r-th name (mod 3) and runs the others after it in their order
    assert log == list("abc" "bca" "cab" "abc")
    assert set(got) == set("abc")
    for wall, cpu in got.values():
        assert len(wall) == len(cpu) == 4
        assert all(w >= 0 for w in wall) and all(c >= 0 for c in cpu)


def test_the_ratio_is_the_median_of_the_rounds_own_ratios_with_their_quartiles():
    # rounds' ratios 2, 4, 3, 4, 10: sorted 2, 3, 4, 4, 10 → median 4, quartiles (inclusive,
    # linear between neighbours: positions 1 and 3 of 0…4) 3 and 4. The ratio of the medians
    # (6 / 1) would be another figure: a round whose load fell on one of its two calls (the 10)
    # does not move the median of the rounds' ratios.
    ratio, (q1, q3) = interleaved_ratio([2.0, 4.0, 6.0, 8.0, 10.0], [1.0, 1.0, 2.0, 2.0, 1.0])
    assert ratio == 4.0 and (q1, q3) == (3.0, 4.0)


def test_the_ratio_leaves_out_rounds_with_nothing_to_divide_by():
    assert interleaved_ratio([1.0, 2.0], [0.0, 0.0]) == (None, None)
    ratio, quartiles = interleaved_ratio([3.0, 5.0], [0.0, 1.0])
    assert ratio == 5.0 and quartiles == [5.0, 5.0]
    # two rounds: the median is their mean, the quartiles a quarter of the way in from each end
    ratio, (q1, q3) = interleaved_ratio([2.0, 6.0], [1.0, 1.0])
    assert ratio == pytest.approx(4.0) and (q1, q3) == (pytest.approx(3.0), pytest.approx(5.0))


def test_the_speed_section_reports_the_rounds_medians_and_the_median_of_their_ratios(monkeypatch):
    # The section's figures are what its timer measured: canned per-round times in, and out come
    # each call's median (ms) and each ratio as interleaved_ratio of the rounds' two lists — not
    # the ratio of the medians (with these numbers that would be 3 / 1, the rounds' own 2.0).
    import statistics

    from omnihoming.bench import core
    from omnihoming.evaluation import scenes

    sp = scenes.room_pairs(20260, limit=1)[0]
    canned = {"solve": [1.0, 1.0, 2.0], "solve_with_rotation": [2.0, 3.0, 4.0],
              "solve_told": [1.0, 1.5, 2.0], "rotation": [1.0, 2.0, 2.0],
              "robust": [1.0, 2.0, 1.0], "robust_with_rotation": [3.0, 2.0, 4.0]}
    seen = {}

    def timer(fns, rounds):
        seen["names"], seen["rounds"] = sorted(fns), rounds
        for fn in fns.values():
            fn()  # each timed call runs (a broken one would raise here)
        return {k: ([1e-3 * x for x in v], [1e-3 * x / 2 for x in v]) for k, v in canned.items()}

    monkeypatch.setattr(core, "interleaved_times", timer)
    monkeypatch.setattr(core, "median_time_s", lambda fn, repeats=7, clock=None: 1e-3)
    monkeypatch.setattr(core, "_sparse_speed", lambda out, repeats: None)
    out = core._speed(sp, quick=True)
    assert seen == {"names": sorted(canned), "rounds": core.SPEED_ROUNDS_QUICK}
    for name, times in canned.items():
        assert out[name + "_ms"] == pytest.approx(statistics.median(times))
        assert out[name + "_cpu_ms"] == pytest.approx(statistics.median(times) / 2)
    # rounds' ratios 2, 3, 2 → median 2 (the medians' ratio would be 3 / 1)
    assert out["estimated_given_ratio"] == pytest.approx(2.0)
    assert out["estimated_given_cpu_ratio"] == pytest.approx(2.0)
    assert out["estimated_given_ratio_iqr"] == [2.0, 2.5]
    # 2 / 1, 3 / 1.5, 4 / 2: every round 2
    assert out["estimated_told_ratio"] == pytest.approx(2.0)
    # 3 / 1, 2 / 2, 4 / 1 → 3, 1, 4: median 3
    assert out["robust_estimated_given_ratio"] == pytest.approx(3.0)
