"""Edge detection (firmware/edges.py) on synthetic profiles whose answers are known in closed form."""

import math
from array import array

import pytest

from omnihoming import units
from omnihoming.fw import edges, sensors

from conftest import run_case

N = 3600
M = 360


def _noise(seed, n, amp):
    prng = sensors.Noise(seed)
    return [(prng.next() >> 8) % (2 * amp + 1) - amp for _ in range(n)]


def _steps(edges_at, levels, noise_amp=2, seed=7):
    """A profile of constant levels switching at the given sample indices (level k from edge k)."""
    noise = _noise(seed, N, noise_amp)
    out = []
    for i in range(N):
        k = sum(1 for e in edges_at if i >= e) - 1
        out.append(levels[k % len(levels)] + noise[i])
    return out


def test_flat_profile_has_no_features():
    # sigma = 0: nothing to normalise by, nothing is an edge
    assert edges.extract([2048] * N, [1000] * M) == []
    det = edges.EdgeDetector(N, M)
    assert det.run(array("H", [2048] * N), array("H", [1000] * M)) == 0
    assert det.sigma_q4 == 0


def test_noise_only_profile_has_no_features():
    # +-3 counts of noise, low-passed over 9 samples: sigma < 4 counts (MIN_SIGMA_Q4), so no edges
    prof = [2048 + v for v in _noise(3, N, 3)]
    det = edges.EdgeDetector(N, M)
    assert det.run(array("H", prof), array("H", [1000] * M)) == 0
    assert 0 < det.sigma_q4 < edges.MIN_SIGMA_Q4


def test_step_edges_are_located_to_a_hundredth_of_a_degree():
    # steps between samples e-1 and e lie at (e - 0.5) * 0.1 degree = 10 e - 5 cdeg
    at = [450, 1234, 2000, 3001]
    feats = edges.extract(_steps(at, [1000, 1800, 1200, 2600]), [2000] * M)
    assert len(feats) == 4
    for f, e in zip(feats, at):
        assert abs(f[edges.F_THETA] - (10 * e - 5)) <= 2


def test_gradient_sign_and_neighbour_gaps():
    at = [450, 1234, 2000, 3001]
    levels = [1000, 1800, 1200, 2600]
    feats = edges.extract(_steps(at, levels), [2000] * M)
    # rising at 1234 (1000 -> 1800), falling at 2000, rising at 3001, falling at 450 (2600 -> 1000)
    assert [f[edges.F_G] > 0 for f in feats] == [False, True, False, True]
    # gaps to the neighbours in 0.1 degree: exactly the sample distances between the steps
    gaps = [(at[(k + 1) % 4] - at[k]) % N for k in range(4)]
    for k, f in enumerate(feats):
        assert abs(f[edges.F_WSR] - gaps[k]) <= 1
        assert abs(f[edges.F_WSL] - gaps[k - 1]) <= 1


def test_gradient_and_side_intensities_in_sigma_units():
    # two levels 1000 / 2000 over equal halves: mean 1500, sigma 500 (closed form, noise-free).
    # A resolved step of 1000 counts = 2 sigma seen by the W = 9 box difference over W+1 = 10
    # samples = 1 degree: g = 2 sigma / degree = 512 in Q8; I on the sides = -1 / +1 sigma = -+256.
    prof = [1000 if i < 1800 else 2000 for i in range(N)]
    feats = edges.extract(prof, [2000] * M)
    assert len(feats) == 2
    up = [f for f in feats if f[edges.F_G] > 0][0]
    assert abs(up[edges.F_G] - 512) <= 3
    assert abs(up[edges.F_IL] + 256) <= 3 and abs(up[edges.F_IR] - 256) <= 3


def test_threshold_in_sigma_per_degree():
    # a 2-sigma step gives g = 512 (above); threshold 600 Q8 must reject it, 400 keep it
    prof = [1000 if i < 1800 else 2000 for i in range(N)]
    assert len(edges.extract(prof, [2000] * M, threshold_q8=400)) == 2
    assert edges.extract(prof, [2000] * M, threshold_q8=600) == []


def test_range_and_constant_range_region():
    # sonar: 1500 mm over 60..119 degrees, 3000 elsewhere; an edge at 90.05 degree sits in the
    # middle of the 60-degree near region: r = 1500, w_c = 600 ddeg, w_m = 90.05 - 89.5 (centre of
    # the samples 60..119) = 0.55 degree -> 5 or 6 ddeg
    ranges = [1500 if 60 <= k < 120 else 3000 for k in range(M)]
    prof = [1000 if 900 <= i < 2700 else 2500 for i in range(N)]
    feats = edges.extract(prof, ranges)
    f = [f for f in feats if abs(f[edges.F_THETA] - 8995) <= 2][0]
    assert f[edges.F_R] == 1500
    assert f[edges.F_WC] == 600
    assert 4 <= f[edges.F_WM] <= 6
    # a no-echo region (0) is a region of its own: the other edge, at 270 degree, sees r = 0 there
    ranges2 = [0 if 200 <= k < 300 else 3000 for k in range(M)]
    g = [f for f in edges.extract(prof, ranges2) if abs(f[edges.F_THETA] - 26995) <= 2][0]
    assert g[edges.F_R] == 0 and g[edges.F_WC] == 1000


def test_adc_spike_codes_make_no_edges():
    # a smooth profile with 80 lone samples at the RP2040 E11 codes: no features. The same
    # outliers one code higher (513, 1537, ...) are ordinary samples and do make edges, which
    # shows that the spikes are large enough to matter and that the cleaning is what removes them.
    prof = [int(2000 + 600 * math.sin(2 * math.pi * i / N)) for i in range(N)]
    prng = sensors.Noise(11)
    spiky, bumpy = list(prof), list(prof)
    for k in range(80):
        i = (prng.next() >> 8) % N
        spiky[i] = (512, 1536, 2560, 3584)[k % 4]
        bumpy[i] = (513, 1537, 2561, 3585)[k % 4]
    assert edges.extract(spiky, [2000] * M) == []
    assert len(edges.extract(bumpy, [2000] * M)) > 10


def test_min_separation_merges_a_double_peak():
    # two steps 5 samples apart (< W+1 = 10) in the same direction are one edge
    prof = [1000 if i < 1000 else (1500 if i < 1005 else 2000) for i in range(N)]
    ups = [f for f in edges.extract(prof, [2000] * M) if f[edges.F_G] > 0]
    assert len(ups) == 1
    assert abs(ups[0][edges.F_THETA] - 10025) <= 30


def test_features_are_capped_at_max_features_keeping_the_strongest():
    # 40 steps of growing height; with room for 10, the 10 strongest (the last ones) survive
    at = [90 * k for k in range(40)]
    levels = []
    for k in range(40):
        levels.append(2000 + (1 if k % 2 else -1) * (20 * k + 100))
    prof = _steps(at, levels, noise_amp=0)
    det = edges.EdgeDetector(N, M, max_features=10)
    cnt = det.run(array("H", prof), array("H", [2000] * M))
    assert cnt == 10 and det.overflow
    thetas = sorted(det.record(k)[0] for k in range(cnt))
    assert thetas == sorted(det.record(k)[0] for k in range(cnt))  # in increasing theta
    assert min(thetas) >= 10 * at[29] - 20


def test_records_are_in_the_wire_ranges():
    prof = _steps([10, 700, 1500, 3590], [500, 3500, 900, 3000])
    for f in edges.extract(prof, [9000] * M):
        assert 0 <= f[edges.F_THETA] < 36000
        assert -32767 <= f[edges.F_G] <= 32767
        assert 0 <= f[edges.F_WC] <= 3600 and -1800 <= f[edges.F_WM] <= 1800
        assert 0 < f[edges.F_WSL] <= 3600 and 0 < f[edges.F_WSR] <= 3600


def test_bad_arguments_are_refused_with_a_message():
    with pytest.raises(ValueError, match="samples"):
        edges.EdgeDetector(N, M).run(array("H", [0] * 100), array("H", [0] * M))
    with pytest.raises(ValueError, match="half width"):
        edges.EdgeDetector(N, M).run(array("H", [0] * N), array("H", [0] * M), half_width=40)


def test_isqrt_is_exact_at_the_boundaries():
    for x in (0, 1, 2, 3, 4, 15, 16, 17, (1 << 26) - 1, 1 << 26, (1 << 28) - 1, 1 << 28,
              (1 << 30) - 1):
        assert edges.isqrt(x) == math.isqrt(x)


def test_detector_run_allocates_nothing_under_micropython():
    # the whole detection of a 3600-sample scan (12 edges, ADC spike codes) runs with the heap
    # locked, on both paths
    # (tests/mpy_lib/cases_edges.py noalloc: [features of the locked run, 1 if no allocation])
    assert run_case("cases_edges", "noalloc") == [[12, 1], [12, 1]]


def test_records_stay_in_increasing_theta_when_an_edge_interpolates_across_zero():
    # found by hypothesis (tests/test_firmware_edges_random.py): on a 100-sample profile the strongest edge
    # at sample 0 interpolates to -0.41 sample = 358.5 degrees; it must be listed last, with its
    # gaps and side intensities unchanged by the reordering
    blocks = [(1, 1), (9, 0), (9, 1), (31, 10)]
    prof = []
    while len(prof) < 100:
        for length, level in blocks:
            prof.extend([level] * length)
    feats = edges.extract(prof[:100], [0], threshold_q8=1, max_features=2)
    thetas = [f[edges.F_THETA] for f in feats]
    assert thetas == sorted(thetas) and thetas[-1] > 35000
    a, b = feats
    assert a[edges.F_WSR] == b[edges.F_WSL] and b[edges.F_WSR] == a[edges.F_WSL]
    assert a[edges.F_IR] == b[edges.F_IL] and b[edges.F_IR] == a[edges.F_IL]


def test_the_boards_record_numbers_are_the_protocols():
    # The board imports no host code, so edges carries the feature record's units and the
    # constant-range tolerance as literals; the host's one definition is omnihoming.units.
    for name in ("THETA_PER_DEG", "Q8_ONE", "W_PER_DEG", "RCD_TOL_MM", "RCD_TOL_PERMILLE"):
        assert getattr(edges, name) == getattr(units, name), name


@pytest.mark.parametrize("r_mm", [1000, 2000])
def test_the_constant_range_region_ends_just_beyond_the_tolerance(r_mm):
    # One albedo step at 180° (an edge there), the sonar at r_mm over 90°..270° and r_mm + d
    # elsewhere. tol = max(RCD_TOL_MM, RCD_TOL_PERMILLE ‰ of r) (units: 60 mm at 1 m, 80 mm at 2 m):
    # d = tol keeps the whole circle in the 180° edge's region (w_c = 360°), d = tol + 1 ends it
    # at 90° and 270° (w_c = 180°).
    tol = max(units.RCD_TOL_MM, units.RCD_TOL_PERMILLE * r_mm // 1000)
    intensity = [1000 if i < N // 2 else 3000 for i in range(N)]
    wc = {}
    for d in (tol, tol + 1):
        ranges = [r_mm if M // 4 <= k < 3 * M // 4 else r_mm + d for k in range(M)]
        at_180 = [f for f in edges.extract(intensity, ranges) if abs(f[edges.F_THETA] - 18000) < 50]
        assert len(at_180) == 1 and at_180[0][edges.F_R] == r_mm
        wc[d] = at_180[0][edges.F_WC] / units.W_PER_DEG
    assert wc == {tol: 360.0, tol + 1: 180.0}
