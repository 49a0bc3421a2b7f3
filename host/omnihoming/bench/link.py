"""Bench section ``link``: host decoder throughput, board encode time, bytes on the wire.

The "recorded scan stream" is what a board sends for one scan of the default virtual world
(target place): ACK, 8 PROGRESS, the FEATURES of the firmware's own edge detector, SCAN_END, then
the raw profiles as RAW frames (3600 intensity + 360 range samples) - produced by the board codec
``firmware/wire.py`` itself, so the bytes are the board's. Throughput is that stream repeated to
~0.6 MB, decoded to packets (COBS, CRC, header and range checks, fields as dicts), in MB/s; peers in
the same run: construct's compiled parser for the payloads (instead of the struct formats derived
from it) and a 115200-baud line. Corruption: 1% of frames with one byte changed, and 1% of all
bytes changed (most frames then die; every intact frame still comes out). The board's encode
time per frame is measured under the MicroPython unix port (``time.ticks_us``), CPython beside it.
Every throughput is the median of 5 repeats, each at least 0.1 s of decoding.
"""

import random

from omnihoming.bench import median_time_s
from omnihoming.bench.firmware import PROBES, run_probe
from omnihoming.evaluation import scenes
from omnihoming.fw import FIRMWARE_DIR, edges, wire
from omnihoming.link import cobs, decode_all, schema

SECTION = "link"

_LINE_BYTES_PER_S = 115200 / 10  # 8N1: 10 bits per byte


def typical_scan():
    """(intensity, ranges_mm, records) of the default world's target scan, or a synthetic
    stand-in (28 features) if the virtual world is unavailable."""
    try:
        scan = scenes.default_world_pair().target
        records = edges.extract(scan.intensity, scan.ranges_mm)
        return list(scan.intensity), list(scan.ranges_mm), records, "default world, target place"
    except Exception:  # noqa: BLE001 - the bench must not die with a peer's module
        rng = random.Random(7)
        intensity = [2048 + int(900 * rng.random()) for _ in range(3600)]
        ranges = [500 + int(3000 * rng.random()) for _ in range(360)]
        records = [(k * 1285, 1500 + 37 * k, 90 - 7 * k, -200 + 15 * k, 180 - 13 * k, 150, -20,
                    128, 128) for k in range(28)]
        return intensity, ranges, records, "synthetic (virtual world unavailable)"


def scan_stream():
    """The board's bytes for one scan: (features part, raw part, frame counts, source)."""
    import io
    from array import array

    intensity, ranges, records, source = typical_scan()
    out = io.BytesIO()
    tx = wire.Sender(wire.stream_writer(out))
    scan_id = 7
    tx.ack(wire.T_SCAN, 0, scan_id)
    for k in range(8):
        tx.progress(scan_id, wire.PHASE_TURNING, 450 * (k + 1), 3600)
    recs = bytearray(wire.FEATURE_SIZE * max(1, len(records)))
    crc = wire.Crc32()
    for i, r in enumerate(records):
        wire.pack_feature_into(recs, wire.FEATURE_SIZE * i, r)
    crc.update(recs, 0, wire.FEATURE_SIZE * len(records))
    n_feat_frames = 0
    for first in range(0, len(records), wire.FEATURES_PER_FRAME):
        count = min(wire.FEATURES_PER_FRAME, len(records) - first)
        tx.features(scan_id, first, recs, first * wire.FEATURE_SIZE, count)
        n_feat_frames += 1
    tx.scan_end(scan_id, len(records), crc, 40000, 20000, 36000, 20000, 0, 3, 360)
    features_part = out.getvalue()
    out.seek(0)
    out.truncate()
    n_raw_frames = 0
    for kind, samples in ((wire.RAW_INTENSITY, intensity), (wire.RAW_RANGE, ranges)):
        arr = array("H", samples)
        for first in range(0, len(arr), wire.RAW_PER_FRAME):
            count = min(wire.RAW_PER_FRAME, len(arr) - first)
            tx.raw(scan_id, kind, first, arr, first, count)
            n_raw_frames += 1
    raw_part = out.getvalue()
    return features_part, raw_part, {"features": len(records), "feature_frames": n_feat_frames,
                                     "raw_frames": n_raw_frames}, source


def _corrupt_frames(frames, rate, rng):
    """(stream, frames damaged): each frame gets one byte changed with probability ``rate``."""
    out = []
    damaged = 0
    for f in frames:
        if rng.random() < rate:
            f = bytearray(f)
            i = rng.randrange(len(f) - 1)
            f[i] = (f[i] + rng.randrange(1, 256)) & 0xFF
            f = bytes(f)
            damaged += 1
        out.append(f)
    return b"".join(out), damaged


def _corrupt_bytes(data, rate, rng):
    data = bytearray(data)
    for _ in range(int(len(data) * rate)):
        i = rng.randrange(len(data))
        data[i] = (data[i] + rng.randrange(1, 256)) & 0xFF
    return bytes(data)


def _construct_peer(stream):
    """Decode with construct's compiled payload parsers instead of the derived struct ones."""
    import binascii
    import struct

    parsers = schema.COMPILED_PAYLOADS
    names = schema.TYPE_NAMES
    out = []
    for chunk in stream.split(b"\x00")[:-1]:
        raw = cobs.decode(chunk)
        if binascii.crc32(raw[:-4]) != struct.unpack_from("<I", raw, len(raw) - 4)[0]:
            continue
        out.append(parsers[names[raw[2]]].parse(raw[5:-4]))
    return out


def _mpy_encode_us(n):
    import shutil
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name("micropython")
    exe = str(exe) if exe.exists() else shutil.which("micropython")
    if not exe:
        return None
    try:
        feat, raw, ack, crc = run_probe(PROBES / "wire_encode.py", [n], [FIRMWARE_DIR], 300,
                                        "wire encode", exe=exe)
    except RuntimeError as e:
        return {"error": str(e)[-200:]}
    return {"features_frame_13_us": round(feat, 1), "raw_frame_120_us": round(raw, 1),
            "ack_frame_us": round(ack, 1), "crc32_234_bytes_us": round(crc, 1)}


def _cpython_encode_us(wire):
    tx = wire.Sender(lambda buf, n: None)
    recs = bytearray(234)
    for i in range(13):
        wire.pack_feature_into(recs, 18 * i, (2769 * i, 500 + 731 * i, -40, -300, 280, 120,
                                              -60, 277, 277))
    t = median_time_s(lambda: tx.features(7, 0, recs, 0, 13), repeats=5, min_time_s=0.05)
    return round(t * 1e6, 1)


def run(quick):
    features_part, raw_part, counts, source = scan_stream()
    one_scan = features_part + raw_part
    frames = [f + b"\x00" for f in one_scan.split(b"\x00")[:-1]]
    target_bytes = 300_000 if quick else 600_000
    reps = max(1, target_bytes // len(one_scan))
    clean = one_scan * reps
    repeats = 3 if quick else 5
    n_frames = len(frames) * reps

    def rate(data):
        t = median_time_s(lambda: decode_all(data), repeats=repeats, min_time_s=0.1)
        return len(data) / t / 1e6

    clean_mbps = rate(clean)
    packets, counters = decode_all(clean)
    if counters["frames_ok"] != n_frames:  # the figure is only worth quoting if all came out
        raise RuntimeError("link bench: %d of %d frames decoded" % (counters["frames_ok"],
                                                                   n_frames))
    feat_only = features_part * max(1, target_bytes // len(features_part))
    feat_mbps = rate(feat_only)

    rng = random.Random(1)
    frames_1pct, n_damaged = _corrupt_frames(frames * reps, 0.01, rng)
    frames_1pct_mbps = rate(frames_1pct)
    _, c_frames = decode_all(frames_1pct)
    bytes_1pct = _corrupt_bytes(clean, 0.01, rng)
    bytes_1pct_mbps = rate(bytes_1pct)
    _, c_bytes = decode_all(bytes_1pct)

    peer_data = one_scan * max(1, reps // 4)
    t_peer = median_time_s(lambda: _construct_peer(peer_data), repeats=repeats, min_time_s=0.1)
    construct_mbps = len(peer_data) / t_peer / 1e6

    mpy = _mpy_encode_us(50 if quick else 300)
    feat_bytes = len(features_part)
    raw_bytes = len(raw_part)
    return {
        "stream": {"source": source, "bytes_per_scan": len(one_scan), "frames_per_scan":
                   len(frames), **counts, "repeats": reps, "bytes": len(clean)},
        "decode_clean_MBps": round(clean_mbps, 2),
        "decode_clean_x_115200_baud": round(clean_mbps * 1e6 / _LINE_BYTES_PER_S),
        "decode_features_part_only_MBps": round(feat_mbps, 2),
        "decode_1pct_frames_corrupted_MBps": round(frames_1pct_mbps, 2),
        "decode_1pct_frames_corrupted_damaged": n_damaged,
        "decode_1pct_frames_corrupted_ok": c_frames["frames_ok"],
        "decode_1pct_frames_corrupted_all_intact_out": c_frames["frames_ok"] == n_frames - n_damaged,
        "decode_1pct_bytes_corrupted_MBps": round(bytes_1pct_mbps, 2),
        "decode_1pct_bytes_corrupted_frames_ok": c_bytes["frames_ok"],
        "decode_1pct_bytes_corrupted_recovered": c_bytes["recovered"],
        "peer_construct_compiled_MBps": round(construct_mbps, 2),
        "speedup_vs_construct_compiled": round(clean_mbps / construct_mbps, 2),
        "board_encode_unix_port": mpy,
        "board_encode_cpython_features_frame_us": _cpython_encode_us(wire),
        "wire_bytes_typical_scan": {
            "features": counts["features"],
            "features_stream_bytes": feat_bytes,
            "feature_record_bytes": 18 * counts["features"],
            "raw_profiles_bytes": raw_bytes,
            "raw_over_features": round(raw_bytes / feat_bytes, 1),
            "features_s_at_115200": round(feat_bytes / _LINE_BYTES_PER_S, 3),
            "raw_s_at_115200": round(raw_bytes / _LINE_BYTES_PER_S, 3),
        },
    }
