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
