"""Shared edge-detection vectors: CPython reference == MicroPython bytecode == MicroPython viper.

The vectors live in tests/data/edges_vectors.json; regenerate them with

    .venv/bin/python tests/test_firmware_edges_vectors.py --write

which rebuilds every case from its recipe below (deterministic: seeded xorshift32 noise, the shipped
default world) and records the CPython reference's features as the expected output. The file
carries the same recipe text. A change to the detector that changes any feature must regenerate
the file on purpose (and say why in the commit).
"""

import binascii
import json
import math
import sys
from array import array
from pathlib import Path

import pytest

from omnihoming.fw import edges, sensors, world

from conftest import run_case

REPO = Path(__file__).resolve().parents[1]

VECTORS = REPO / "tests" / "data" / "edges_vectors.json"
RECIPE = ("tests/test_firmware_edges_vectors.py --write: cases built by make_cases() (seeded xorshift32 "
          "noise; the default world scanned by boards.virtual.sensors.simulate_scan with seed 1); "
          "expected = edges.extract() under CPython (the pure-integer reference).")


def _hex(values):
    return binascii.hexlify(array("H", values).tobytes()).decode()


def _unhex(text):
    return array("H", binascii.unhexlify(text))


def _noise(prng, n, amp):
    return [(prng.next() >> 8) % (2 * amp + 1) - amp for _ in range(n)]


def make_cases():
    """The vector cases: (name, intensity, ranges, kwargs for extract)."""
    prng = sensors.Noise(20261213)
    cases = []
    # the shipped default world, seen from both places (what the board really processes)
    w = world.World.load(REPO / "firmware" / "boards" / "virtual" / "worlds" / "default.json")
    for place in ("target", "current"):
        rig = sensors.Rig(w, w.places[place], seed=1)
        intensity, ranges = sensors.simulate_scan(rig)
        cases.append(("default_world_" + place, list(intensity), list(ranges), {}))
    # square wave of 12 steps, 600 counts, with noise; ranges in 4 plateaus
    n = 3600
    noise = _noise(prng, n, 3)
    sq = [2000 + (300 if (i // 300) % 2 else -300) + noise[i] for i in range(n)]
    cases.append(("square_12", sq, [1500 + 700 * ((k // 90) % 2) for k in range(360)], {}))
    # extreme counts: 0 / 4095 blocks (bounds of every sum), with the half width at its maximum
    ext = [4095 if (i // 450) % 2 else 0 for i in range(n)]
    cases.append(("extremes_max_half_width", ext, [10000] * 360,
                  {"half_width": edges.MAX_HALF_WIDTH}))
    # more edges than max_features: 180 steps, only the strongest 64 kept (amplitudes vary)
    many = [2000 + ((i // 20) % 2 * 2 - 1) * (100 + (i // 40) % 9 * 60) + noise[i] for i in range(n)]
    cases.append(("overflow_180_edges", many, [0] * 360, {}))
    # a tiny capacity: candidates replace weaker ones all the time, rising and falling alike
    cases.append(("overflow_capacity_8", many, [0] * 360, {"max_features": 8}))
    # ADC spike codes sprinkled into a smooth profile (must give no feature)
    smooth = [int(2000 + 600 * math.sin(2 * math.pi * i / n)) + noise[i] for i in range(n)]
    spiky = list(smooth)
    for k in range(60):
        spiky[(prng.next() >> 8) % n] = (512, 1536, 2560, 3584)[k % 4]
    cases.append(("spike_codes", spiky, [2500] * 360, {}))
    # a coarser board: 720 samples (0.5 degree), 72 ranges (5 degree), two edges, threshold 128
    coarse = [1000 + (2000 if 100 <= i < 400 else 0) + noise[i] for i in range(720)]
    cases.append(("coarse_720", coarse, [3000 if 20 <= k < 40 else 1200 for k in range(72)],
                  {"threshold_q8": 128, "half_width": 2}))
    # a flat profile: sigma = 0, no features
    cases.append(("flat", [1234] * n, [800] * 360, {}))
    return cases


def build_vectors():
    out = []
    for name, intensity, ranges, kw in make_cases():
        feats = edges.extract(intensity, ranges, **kw)
        out.append({"name": name, "n_samples": len(intensity), "n_ranges": len(ranges),
                    "params": kw, "intensity_hex": _hex(intensity), "ranges_hex": _hex(ranges),
                    "features": [list(f) for f in feats]})
    return {"recipe": RECIPE, "fields": list(edges.FIELDS), "vectors": out}


def _load():
    if not VECTORS.exists():   # only while regenerating (--write)
        return []
    return json.loads(VECTORS.read_text())["vectors"]


@pytest.mark.parametrize("vec", _load(), ids=lambda v: v["name"])
def test_cpython_reference_gives_the_recorded_features(vec):
    got = edges.extract(list(_unhex(vec["intensity_hex"])), list(_unhex(vec["ranges_hex"])),
                        **vec["params"])
    assert [list(f) for f in got] == vec["features"]


def test_vectors_cover_the_cases_that_matter():
    by_name = {v["name"]: v for v in _load()}
    # flat and spike cases are the "no features" checks; the overflow case is capped at max_features
    assert by_name["flat"]["features"] == []
    assert by_name["spike_codes"]["features"] == []
    assert len(by_name["overflow_180_edges"]["features"]) == edges.DEFAULT_MAX_FEATURES
    # the square wave steps between samples 300k-1 and 300k: edges at 30k degrees minus half a
    # sample (0.05 degree), located within 0.01 degree despite the +-3 count noise
    sq = by_name["square_12"]["features"]
    assert len(sq) == 12
    for f, k in zip(sq, range(1, 13)):
        assert abs(f[0] - (3000 * k - 5)) <= 1
    assert 20 <= len(by_name["default_world_target"]["features"]) <= 40


@pytest.mark.slow
def test_vector_file_is_what_its_recipe_builds():
    # the file is reproducible from the recipe in this module (a change to the world's physics or
    # to the detector shows up here first: regenerate with --write and say why in the commit)
    assert build_vectors() == json.loads(VECTORS.read_text())


@pytest.mark.slow
def test_micropython_bytecode_and_viper_give_the_recorded_features():
    # (tests/mpy_lib/cases_edges.py vector_mismatches: [name, viper] of each vector that differs)
    assert run_case("cases_edges", "vector_mismatches", path=str(VECTORS)) == []


if __name__ == "__main__":
    if "--write" in sys.argv:
        VECTORS.parent.mkdir(parents=True, exist_ok=True)
        VECTORS.write_text(json.dumps(build_vectors(), indent=1) + "\n")
        print("wrote", VECTORS)
