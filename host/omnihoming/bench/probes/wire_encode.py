"""The board's link encoder on the unix port: the best of 5 runs of N calls each, in µs per call,
of a FEATURES frame of 13 records, a RAW frame of 120 samples, an ACK, and the CRC-32 of 234 bytes.

``micropython wire_encode.py N`` (the firmware tree on MICROPYPATH) prints one JSON line: the four
figures in that order.
"""

import json
import sys
import time
from array import array

import wire

N = int(sys.argv[1]) if len(sys.argv) > 1 else 1000


def write(buf, n):
    pass


tx = wire.Sender(write)
recs = bytearray(234)
for i in range(13):
    wire.pack_feature_into(recs, 18 * i, (2769 * i, 500 + 731 * i, -40, -300, 280, 120, -60, 277, 277))
samples = array("H", range(2000, 2120))
crc = wire.Crc32()


def bench(fn, n):
    best = 1 << 30
    for _ in range(5):
        t0 = time.ticks_us()
        for _ in range(n):
            fn()
        best = min(best, time.ticks_diff(time.ticks_us(), t0))
    return best / n


print(json.dumps([bench(lambda: tx.features(7, 0, recs, 0, 13), N),
                  bench(lambda: tx.raw(7, 0, 0, samples, 0, 120), N),
                  bench(lambda: tx.ack(2, 0, 7), N),
                  bench(lambda: crc.update(recs, 0, 234), N)]))
