"""Timings of the virtual board on the unix port: each scan's revolution (``Scanner.acquire``, the
service's own per-step poll on an idle line, frames written nowhere) and the edge detector's
bytecode and viper paths on the last scan's profiles.

``micropython virtual_timing.py REPEATS`` (the image's directory on MICROPYPATH, the rig in
``OMNIHOMING_RIG``) prints one JSON line: ``acquire_us``, ``bytecode_us``, ``viper_us`` (one per
repeat), each path's feature records, and the profiles.
"""

import json
import sys
import time

import edges
import main
from boards.virtual import hw

REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 3


class Null:
    """The link's output: frames written nowhere."""

    def write(self, buf):
        return len(buf)


svc = main.make_service(hw, sys.stdin.buffer, Null())  # stdin: an idle line the host keeps open
sc = svc.scanner
cfg = main.settings(hw)
sc.check(0, 0, 0, 0)
out = {"acquire_us": [], "bytecode_us": [], "viper_us": []}
for k in range(REPEATS):
    sc.prepare(k + 1)
    t0 = time.ticks_us()
    sc.acquire()
    out["acquire_us"].append(time.ticks_diff(time.ticks_us(), t0))
    sc.process()
for viper, key in ((False, "bytecode_us"), (True, "viper_us")):
    det = edges.EdgeDetector(len(sc.intensity), len(sc.ranges), cfg.MAX_FEATURES, viper)
    for k in range(REPEATS):
        t0 = time.ticks_us()
        n = det.run(sc.intensity, sc.ranges, cfg.EDGE_THRESHOLD_Q8, cfg.LOWPASS_HALF_WIDTH)
        out[key].append(time.ticks_diff(time.ticks_us(), t0))
    out[key + "_features"] = [list(det.record(k)) for k in range(n)]
out["intensity"] = list(sc.intensity)
out["ranges"] = list(sc.ranges)
print(json.dumps(out))
