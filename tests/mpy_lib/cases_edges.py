"""Cases of the board's edge detector (firmware/edges.py) under the unix port, where the viper
path runs: tests/test_firmware_edges_detect.py, _random.py and _vectors.py."""

import binascii
import json
from array import array

import micropython

import cases
import edges


def noalloc():
    """A 3600-sample profile of 300-sample blocks (1000 / 2600 counts) with an ADC spike code every
    37 samples, detected on each path (viper, then bytecode) once, then again with the heap
    locked: [(features of the locked run, or -1), 1 when it allocated nothing] per path."""
    raw = array('H', [1000 if (i // 300) % 2 else 2600 for i in range(3600)])
    for i in range(0, 3600, 37):
        raw[i] = 1536   # spike codes take the cleaning path (a viper call per spike)
    rng = array('H', [1500] * 360)
    res = []
    for viper in (True, False):
        det = edges.EdgeDetector(3600, 360, 64, viper)
        det.run(raw, rng)
        micropython.heap_lock()
        try:
            c = det.run(raw, rng)
            ok = 1
        except MemoryError:
            c = -1
            ok = 0
        micropython.heap_unlock()
        res.append((c, ok))
    return res


_seed = [2463534242]


def _next():
    """xorshift32 (13, 17, 5)."""
    s = _seed[0]
    s ^= (s << 13) & 0xFFFFFFFF
    s ^= s >> 17
    s ^= (s << 5) & 0xFFFFFFFF
    _seed[0] = s
    return s


def random_agreement(n_cases=48, seed=2463534242):
    """Pseudo-random blocky profiles (noise, spike codes, saturated samples; random thresholds,
    half widths, capacities) detected on both paths: [profiles run, profiles where they differ]."""
    _seed[0] = seed
    nxt = _next
    bad = 0
    runs = 0
    for case in range(n_cases):
        n = (360, 720, 3600)[case % 3]
        m = (36, 72, 360)[case % 3]
        raw = array('H', bytes(2 * n))
        level = nxt() % 4096
        for i in range(n):
            r = nxt()
            if r % 97 == 0:
                level = nxt() % 4096
            v = level + (r >> 20) % 9 - 4
            if r % 211 == 0:
                v = (512, 1536, 2560, 3584, 65535)[r % 5]
            raw[i] = 0 if v < 0 else (65535 if v > 65535 else v)
        rng = array('H', [nxt() % 4000 if nxt() % 7 else 0 for _ in range(m)])
        thr = nxt() % 400
        hw = 1 + nxt() % 6
        cap = 1 + nxt() % 40
        out = []
        for viper in (False, True):
            det = edges.EdgeDetector(n, m, cap, viper)
            c = det.run(raw, rng, thr, hw)
            out.append((c, det.overflow, det.sigma_q4, list(det.records[:9 * c])))
        runs += 1
        if out[0] != out[1]:
            bad += 1
    return [runs, bad]


def _unhex(t):
    return array('H', binascii.unhexlify(t))


def vector_mismatches(path):
    """Every vector of the file at ``path`` (tests/data/edges_vectors.json) detected on both paths:
    the [name, viper] of each whose records differ from the recorded features."""
    with open(path) as f:
        vecs = json.load(f)['vectors']
    bad = []
    for v in vecs:
        raw = _unhex(v['intensity_hex'])
        rng = _unhex(v['ranges_hex'])
        p = v['params']
        for viper in (False, True):
            det = edges.EdgeDetector(v['n_samples'], v['n_ranges'], p.get('max_features', 64), viper)
            c = det.run(raw, rng, p.get('threshold_q8', 0), p.get('half_width', 0))
            got = [list(det.records[9 * k:9 * k + 9]) for k in range(c)]
            if got != v['features']:
                bad.append((v['name'], viper))
    return bad


if __name__ == "__main__":
    cases.main(globals())
