"""Bench section ``firmware``: the board's own figures, measured on the MicroPython unix port.

* processing time per scan (edge detection on the board's clock, ``time.ticks_us``), bytecode
  reference vs the viper fast path, same scan, same process — beside the host's CPython run of the
  same module on the same profiles (``median_time_s``);
* the revolution's per-step loop (3600 steps, 360 pings) in wall time on the unix port;
* heap: the board's reported peak during a scan, and (full run) the smallest ``-X heapsize`` that
  boots and completes a scan, found by bisection;
* bytes on the wire per scan: features mode (ACK, PROGRESS, FEATURES, SCAN_END) against fetching
  the raw profiles (RAW frames), same scan;
* the simulated scan duration against the sonar's time-of-flight limit for the configured range.

Everything runs the factory image (firmware compiled by mpy-cross, as ``homing board`` runs it).
"""

import json
import os
import statistics
import subprocess
import tempfile

from omnihoming import fw  # noqa: F401  (registers omnihoming_fw)
from omnihoming.bench import median_time_s
from omnihoming.errors import DeviceError
from omnihoming.link.ports import first_contact
from omnihoming.rig.image import write_factory_image
from omnihoming.rig.virtual import VirtualBoard, default_world, micropython_exe
import omnihoming_fw.edges as edges

SECTION = "firmware"

_TIMING = """
import json, time, main, scanner, wire, config, edges
from boards.virtual import hw
def write(buf, n):
    pass
tx = wire.Sender(write)
def no_stop():
    return False
sc = scanner.Scanner(hw, tx, no_stop, main.detector_factory())
sc.check(0, 0, 0, 0)
out = {"acquire_us": [], "bytecode_us": [], "viper_us": []}
for k in range(%(repeats)d):
    sc.prepare(k + 1)
    t0 = time.ticks_us()
    sc.acquire()
    out["acquire_us"].append(time.ticks_diff(time.ticks_us(), t0))
    sc.process()
dets = ((False, "bytecode_us"), (True, "viper_us"))
for viper, key in dets:
    det = edges.EdgeDetector(sc.samples_per_rev, sc.n_ranges, config.MAX_FEATURES, viper)
    for k in range(%(repeats)d):
        t0 = time.ticks_us()
        n = det.run(sc.intensity, sc.ranges, config.EDGE_THRESHOLD_Q8, config.LOWPASS_HALF_WIDTH)
        out[key].append(time.ticks_diff(time.ticks_us(), t0))
    out[key + "_features"] = [list(det.record(k)) for k in range(n)]
out["intensity"] = list(sc.intensity)
out["ranges"] = list(sc.ranges)
print(json.dumps(out))
"""


# Heap in use (after gc.collect) as the board boots and scans, step by step: what each module's code
# and each part's buffers cost on this port (code lives in the heap on the unix port).
_HEAP = """
import gc, json
out = []
last = [0]
def m(tag):
    gc.collect()
    a = gc.mem_alloc()
    out.append((tag, a - last[0]))
    last[0] = a
m("interpreter")
import wire
m("wire code")
import edges
m("edges code")
import config
m("config code")
import scanner, service
m("scanner+service code")
import main
m("main code")
from boards.virtual import world
m("world code")
from boards.virtual import sensors
m("sensors code")
from boards.virtual import hw
m("rig built and rendered")
svc = service.Service(hw, make_detector=main.detector_factory())
m("service and scan buffers")
sc = svc.scanner
sc.check(0, 0, 0, 0)
sc.prepare(1)
m("detector")
sc.acquire()
sc.process()
m("after a scan")
print(json.dumps(out))
"""


def _heap_breakdown(image_dir):
    env = dict(os.environ, MICROPYPATH=":.frozen",
               OMNIHOMING_RIG=os.path.join(image_dir, "virtual_rig.json"))
    proc = subprocess.run([micropython_exe(), "-c", _HEAP], capture_output=True, text=True,
                          cwd=image_dir, env=env, timeout=120)
    if proc.returncode:
        raise RuntimeError("heap breakdown failed: %s%s" % (proc.stdout[-500:], proc.stderr[-500:]))
    return {tag.replace(" ", "_") + "_bytes": n for tag, n in json.loads(proc.stdout)}


def _image():
    d = tempfile.mkdtemp(prefix="omnihoming-bench-")
    write_factory_image(d)
    return d


def _run_on_board(image_dir, repeats):
    rig = os.path.join(image_dir, "virtual_rig.json")
    with open(rig, "w") as fh:
        json.dump({"world": str(default_world()), "seed": 1}, fh)
    env = dict(os.environ, MICROPYPATH=":.frozen", OMNIHOMING_RIG=rig)
    proc = subprocess.run([micropython_exe(), "-c", _TIMING % {"repeats": repeats}],
                          capture_output=True, text=True, cwd=image_dir, env=env, timeout=300)
    if proc.returncode:
        raise RuntimeError("firmware bench failed: %s%s" % (proc.stdout[-500:], proc.stderr[-500:]))
    return json.loads(proc.stdout)


def _wire(heap=None, boot_s=10.0):
    """One scan on a fresh virtual board: bytes in features mode and for the raw profiles."""
    with VirtualBoard(heap=heap) as board:
        dev = first_contact(board.device, boot_s=boot_s)
        try:
            result = dev.scan()
            result["progress_bytes"] = dev.bytes_by_type.get("PROGRESS", 0)
            before = dev.bytes_in
            dev.raw(result["scan_id"], 0, 3600)
            dev.raw(result["scan_id"], 1, 360)
            raw_bytes = dev.bytes_in - before
        finally:
            dev.close()
    return result, raw_bytes


def _boots_and_scans(heap_k):
    try:
        _wire("%dK" % heap_k, boot_s=3.0)  # a board short of heap fails while importing
        return True
    except DeviceError:
        return False


def _min_heap_k(lo=32, hi=256):
    """Smallest heap (K, within 4K) that boots and completes a scan: lo fails, hi works."""
    if not _boots_and_scans(hi):
        return None
    while hi - lo > 4:
        mid = (lo + hi) // 2
        if _boots_and_scans(mid):
            hi = mid
        else:
            lo = mid
    return hi


def run(quick):
    repeats = 3 if quick else 11
    image = _image()
    try:
        t = _run_on_board(image, repeats)
        breakdown = _heap_breakdown(image)
    finally:
        import shutil

        shutil.rmtree(image, ignore_errors=True)
    bytecode_us = statistics.median(t["bytecode_us"])
    viper_us = statistics.median(t["viper_us"])
    host_s = median_time_s(lambda: edges.extract(t["intensity"], t["ranges"]),
                           repeats=3 if quick else 7)
    result, raw_bytes = _wire()
    end = result["end"]
    out = {
        "processing_per_scan": {
            "bytecode_us": bytecode_us,
            "viper_us": viper_us,
            "viper_speedup": round(bytecode_us / viper_us, 2) if viper_us else None,
            # the three paths must agree record for record (else the timings compare nothing)
            "same_features": t["bytecode_us_features"] == t["viper_us_features"]
            == [list(r) for r in edges.extract(t["intensity"], t["ranges"])],
            "features": len(t["viper_us_features"]),
            "host_cpython_extract_us": round(host_s * 1e6, 1),
            "board_reported_proc_us": end["proc_us"],
        },
        "revolution_loop_wall_us": statistics.median(t["acquire_us"]),
        "heap": {"peak_during_scan_bytes": end["heap_peak"], "breakdown": breakdown},
        "wire_bytes_per_scan": {
            "features_mode": result["wire_bytes"],
            "raw_profiles": raw_bytes,
            "features_over_raw": round(result["wire_bytes"] / raw_bytes, 4),
            # the same without the progress bar's PROGRESS frames (8 at the default 45 degrees)
            "features_mode_without_progress": result["wire_bytes"] - result["progress_bytes"],
        },
        "scan_duration": {
            "simulated_scan_ms": end["scan_ms"],
            "tof_limit_ms": end["tof_limit_ms"],
            "scan_over_tof": round(end["scan_ms"] / end["tof_limit_ms"], 4),
            "pings": end["pings"],
        },
    }
    if not quick:
        out["heap"]["min_heapsize_k_boot_and_scan"] = _min_heap_k()
    return out
