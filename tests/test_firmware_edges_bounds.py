"""Every integer the detector computes stays a small int of a 32-bit board (|v| < 2**30).

On the RP2040, MicroPython's small ints hold 31 bits: anything larger becomes a heap-allocated long
int in bytecode and wraps in viper (docs/ENGINEERING-NOTES.md, "MicroPython on the host"); the unix port (62-bit small ints)
cannot show either. So the reference path runs here under CPython on ints that check the magnitude
of every arithmetic result, on the vectors that push the bounds: full-scale 0/4095 blocks at the
largest half width, the default world, a tiny capacity (constant replacement) and the largest
threshold.
"""

import json
from array import array
from pathlib import Path

import pytest

from omnihoming.fw import edges

REPO = Path(__file__).resolve().parents[1]

LIMIT = 1 << 30
_seen = [0]


class Checked(int):
    """An int whose arithmetic results are checked against the 32-bit board's small-int range."""

    def _wrap(self, r):
        r = int(r)
        if abs(r) > _seen[0]:
            _seen[0] = abs(r)
        if not -LIMIT <= r < LIMIT:
            raise OverflowError("intermediate %d leaves the 31-bit small-int range" % r)
        return Checked(r)


def _binop(name):
    op = getattr(int, name)

    def f(self, other):
        r = op(self, other)
        return NotImplemented if r is NotImplemented else self._wrap(r)
    return f


for _name in ("__add__", "__radd__", "__sub__", "__rsub__", "__mul__", "__rmul__", "__floordiv__",
              "__rfloordiv__", "__mod__", "__rmod__", "__lshift__", "__rshift__", "__and__",
              "__rand__", "__or__", "__ror__", "__xor__", "__rxor__"):
    setattr(Checked, _name, _binop(_name))
Checked.__neg__ = lambda self: self._wrap(-int(self))
Checked.__abs__ = lambda self: self._wrap(abs(int(self)))


def _vector(name):
    import binascii
    vecs = json.loads((REPO / "tests" / "data" / "edges_vectors.json").read_text())["vectors"]
    v = [v for v in vecs if v["name"] == name][0]
    return (array("H", binascii.unhexlify(v["intensity_hex"])),
            array("H", binascii.unhexlify(v["ranges_hex"])), v)


def _run_checked(intensity, ranges, max_features=64, **kw):
    det = edges.EdgeDetector(len(intensity), len(ranges), max_features, viper=False)
    # every buffer the passes read back becomes a list of checked ints
    det._prm = [Checked(0)] * len(det._prm)
    det._ring = [Checked(0)] * len(det._ring)
    det._cand = [Checked(0)] * len(det._cand)
    det._gap_q8 = [Checked(0)] * len(det._gap_q8)
    cnt = det.run([Checked(v) for v in intensity], [Checked(v) for v in ranges], **kw)
    return [det.record(k) for k in range(cnt)]


@pytest.mark.parametrize("name, kw", [
    ("extremes_max_half_width", {"half_width": edges.MAX_HALF_WIDTH}),
    ("default_world_target", {}),
    ("overflow_capacity_8", {"max_features": 8}),
    ("square_12", {"threshold_q8": 4095}),
    ("spike_codes", {}),
])
def test_reference_stays_in_31_bit_small_ints(name, kw, monkeypatch):
    # isqrt builds its result from constants: make sigma a checked int too, so the scale and
    # threshold arithmetic that follows it is checked
    isqrt = edges.isqrt
    monkeypatch.setattr(edges, "isqrt", lambda x: Checked(isqrt(x)))
    intensity, ranges, v = _vector(name)
    _seen[0] = 0
    feats = _run_checked(intensity, ranges, **kw)
    assert _seen[0] > 1 << 16  # the check saw real arithmetic (2**29 on the extremes vector)
    if kw == v["params"]:      # same parameters as the vector: same answer with checked ints
        assert [list(f) for f in feats] == v["features"]


def test_the_check_catches_an_overflow():
    with pytest.raises(OverflowError):
        Checked(1 << 29) * 2
