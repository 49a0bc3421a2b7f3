"""Edge detection on arbitrary profiles: never a crash, always wire-valid records, viper == reference."""

from hypothesis import given, settings, strategies as st
import pytest

from omnihoming.fw import edges

from conftest import run_case

# blocky profiles (runs of a level) make edges; raw lists of any 16-bit value make chaos
_blocks = st.lists(st.tuples(st.integers(1, 80), st.integers(0, 65535)), min_size=1, max_size=40)


def _expand(blocks, n):
    out = []
    while len(out) < n:
        for length, level in blocks:
            out.extend([level] * length)
    return out[:n]


def _check_records(feats, max_features):
    assert len(feats) <= max_features
    thetas = [f[edges.F_THETA] for f in feats]
    assert thetas == sorted(thetas) and len(set(thetas)) == len(thetas)
    for f in feats:
        assert len(f) == edges.RECORD_LEN
        assert 0 <= f[edges.F_THETA] < 36000 and 0 <= f[edges.F_R] <= 65535
        for k in (edges.F_G, edges.F_IL, edges.F_IR):
            assert -32767 <= f[k] <= 32767
        assert 0 <= f[edges.F_WC] <= 3600 and -1800 <= f[edges.F_WM] <= 1800
        assert 0 <= f[edges.F_WSL] <= 3600 and 0 <= f[edges.F_WSR] <= 3600


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(blocks=_blocks, n=st.sampled_from([16, 100, 360, 720, 1000]),
       ranges=st.lists(st.integers(0, 65535), min_size=1, max_size=90),
       threshold_q8=st.integers(0, 10000), half_width=st.integers(0, 6),
       max_features=st.integers(1, 20))
def test_any_blocky_profile_gives_wire_valid_records(blocks, n, ranges, threshold_q8, half_width,
                                                     max_features):
    if 4 * (half_width or edges.DEFAULT_HALF_WIDTH) + 4 > n:   # 0 = the default half width
        half_width = 1
    feats = edges.extract(_expand(blocks, n), ranges, threshold_q8=threshold_q8,
                          half_width=half_width, max_features=max_features)
    _check_records(feats, max_features)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(raw=st.lists(st.integers(-100, 70000), min_size=64, max_size=400),
       ranges=st.lists(st.integers(0, 12000), min_size=1, max_size=40))
def test_any_raw_list_gives_wire_valid_records(raw, ranges):
    _check_records(edges.extract(raw, ranges, max_features=16), 16)


@pytest.mark.slow
def test_viper_equals_reference_on_random_profiles_under_micropython():
    # 48 pseudo-random blocky profiles with noise, spike codes and saturated samples, random
    # thresholds, half widths and capacities: the viper and bytecode paths agree on every record
    # (tests/mpy_lib/cases_edges.py random_agreement: [profiles run, profiles that differ])
    assert run_case("cases_edges", "random_agreement", n_cases=48, seed=2463534242) == [48, 0]
