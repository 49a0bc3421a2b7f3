"""The board's runtime (scanner.py, service.py, main.py, boards/virtual/hw.py) under the real
MicroPython unix port: allocation in the per-step loop, 32-bit fidelity, the command loop against
hostile input, STOP mid-scan, sensor faults, RESEND / RAW_REQ.

The board runs its link service on stdin/stdout exactly as on the pty (tests/mpy_lib/serve_virtual.py,
with the faults a test injects given as JSON); the host side of each test builds command frames with
the host codec and decodes the board's answers with the host decoder. The other programs are the
cases of tests/mpy_lib/cases_firmware_runtime.py.
"""

import json
import random
import struct
import zlib

import pytest

from conftest import FIRMWARE_DIR, micropython_command, run_case, run_micropython

from omnihoming.link import StreamDecoder, codec, decode_all, encode_frame
from omnihoming.link.codec import raw_frame, resend_fields
from omnihoming.link.schema import FINGERPRINT

DEFAULT_WORLD = FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json"

# Sonar cycle of the virtual rig (boards/virtual/sensors.py): the flight time to 10 m,
# 10000 mm x 5831 us/m / 1000 = 58310 us, plus 2000 us settling.
CYCLE_US = 10000 * 5831 // 1000 + 2000
# Time-of-flight limit of 360 pings at 10 m with c = 343 m/s (firmware/config.py):
# round(2 x 10000 mm / 343000 mm/s) = 58309 us per ping; 360 x 58309 us = 20991 ms.
TOF_LIMIT_MS = 360 * round(2 * 10000 * 1e6 / 343000) // 1000

SERVE = "serve_virtual"  # the link service; its argument: the rig's faults (JSON)
PROBE = "cases_firmware_runtime"


@pytest.fixture
def rig(tmp_path, monkeypatch):
    """A rig file for the virtual board's wiring module (what the launcher writes)."""
    path = tmp_path / "virtual_rig.json"
    path.write_text(json.dumps({"world": str(DEFAULT_WORLD), "seed": 1}))
    monkeypatch.setenv("OMNIHOMING_RIG", str(path))
    return path


def serve(stdin, faults=None, heap=None):
    """Run the link service (the rig's ``faults``: see serve_virtual.py) on ``stdin`` (bytes)
    until EOF; returns (packets, counters, rc)."""
    proc = run_micropython(SERVE, stdin=stdin, heap=heap, check=False, args=[json.dumps(faults or {})])
    packets, counters = decode_all(proc.stdout)
    assert proc.returncode in (0, 1), proc.stderr.decode(errors="replace")
    return packets, counters, proc


class Session:
    """The link service under the unix port, driven one exchange at a time over pipes."""

    def __init__(self, faults=None, heap=None):
        import subprocess

        cmd, env = micropython_command(SERVE, heap, [json.dumps(faults or {})])
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        self.decoder = StreamDecoder()
        self.packets = []

    def send(self, frame):
        self.proc.stdin.write(frame)
        self.proc.stdin.flush()

    def until(self, type_name, safety_s=60):
        """Packets up to and including the next one of ``type_name``."""
        import os
        import select
        import time

        out = []
        deadline = time.monotonic() + safety_s
        fd = self.proc.stdout.fileno()
        while True:
            while self.packets:
                p = self.packets.pop(0)
                out.append(p)
                if p.type == type_name:
                    return out
            if time.monotonic() > deadline or self.proc.poll() is not None and not select.select([fd], [], [], 0)[0]:
                pytest.fail("no %s from the board; got %r" % (type_name, out))
            if select.select([fd], [], [], 0.5)[0]:
                data = os.read(fd, 65536)
                self.packets.extend(self.decoder.feed(data))

    def close(self):
        self.proc.stdin.close()
        rc = self.proc.wait(timeout=30)
        self.proc.stdout.close()
        return rc


@pytest.fixture
def session(rig):
    sessions = []

    def start(faults=None, heap=None):
        s = Session(faults, heap)
        sessions.append(s)
        return s

    yield start
    for s in sessions:
        if s.proc.poll() is None:
            s.proc.kill()
            s.proc.wait()


def scan_cmd(seq, sonar_step_ddeg=0, progress=0):
    return encode_frame("SCAN", seq, flags=0, sonar_step_ddeg=sonar_step_ddeg,
                        edge_threshold_q8=0, lowpass_half_width=0, progress_every_ddeg=progress)


def of(packets, type_name):
    return [p for p in packets if p.type == type_name]


def feature_bytes(records):
    """Records packed in the schema's layout (the bytes SCAN_END's set_crc covers)."""
    return b"".join(struct.pack(codec.FEATURE_FORMAT, *(r[k] for k in codec.FEATURE_FIELDS))
                    for r in records)


# --- the per-step loop ------------------------------------------------------------------------

@pytest.mark.slow
def test_per_step_loop_allocates_nothing(rig):
    # heap_lock makes any allocation raise MemoryError: the whole revolution (3600 steps, 360
    # pings, a PROGRESS frame every degree) must run without one.
    # (cases_firmware_runtime.acquire_locked: [check, locked, done, pings, frames sent])
    out = run_case(PROBE, "acquire_locked")
    assert out[0] == 0  # SCAN parameters accepted
    assert out[1] == "no-alloc"
    # 3600 samples; a ping every 10 samples; PROGRESS at the start (done 0) and every 10 ddeg
    # = 1 + 360 frames
    assert out[2:] == [3600, 360, 361]


# --- 32-bit fidelity ---------------------------------------------------------------------------

@pytest.mark.slow
def test_scan_duration_is_the_same_across_a_ticks_wrap(rig):
    # The virtual clock's ticks wrap at 2**30 us (like MicroPython's). The same board (same seed,
    # same noise) once from t = 0 and once starting 10 s before the wrap, so that the scan crosses
    # it: ticks_diff must give the same duration (a wrong difference is ~ -1.07e6 ms). Each degree
    # is paced by the sonar cycle: 359 full cycles, then the last echo and ten 0.5 ms steps, so
    # 359 x 60.31 ms <= scan_ms <= that + 58.31 + 5 + 1 ms.
    ends = []
    for faults in ({}, {"clock_now_us": (1 << 30) - 10000000}):
        packets, _, _ = serve(scan_cmd(1), faults)
        ends.append(of(packets, "SCAN_END")[0].fields)
    lo = 359 * CYCLE_US // 1000
    hi = (359 * CYCLE_US + 58310 + 5000 + 1000) // 1000
    for e in ends:
        assert lo <= e["scan_ms"] <= hi
        assert e["tof_limit_ms"] == TOF_LIMIT_MS
        assert e["lost_steps"] == 0 and e["pings"] == 360
    assert ends[0]["scan_ms"] == ends[1]["scan_ms"]
    assert ends[0]["set_crc"] == ends[1]["set_crc"]  # same noise: the same scan


@pytest.mark.slow
def test_set_crc_above_2_31_matches_zlib(session):
    # SCAN_END.set_crc is built from two 16-bit halves on the board (no big ints on a 32-bit
    # port); whatever its value (half of all CRCs are >= 2**31), it must equal zlib's CRC-32 of
    # the records as received. Three scans of fresh noise give three different sets.
    board = session()
    crcs = []
    for k in range(3):
        board.send(scan_cmd(k))
        packets = board.until("SCAN_END")
        end = packets[-1].fields
        recs = [r for p in of(packets, "FEATURES") for r in p.fields["records"]]
        assert len(recs) == end["count"] > 0
        assert zlib.crc32(feature_bytes(recs)) == end["set_crc"]
        crcs.append(end["set_crc"])
    assert len(set(crcs)) == 3
    assert board.close() == 1  # EOF: service.EXIT_EOF


def test_tof_limit_stays_a_small_int_for_the_largest_configuration():
    # A 32-bit board's small ints end at 2**30. The largest product in the statistics is
    # pings x tof_us: at most 720 pings (0.5 degree, SONAR_MIN_STEP_DDEG) x the flight time to
    # 65535 mm (u16): round(2 x 65535 / 343000 s) = 382128 us -> 2.75e8 < 2**30.
    tof, pings = run_case(PROBE, "largest_tof")
    assert tof == round(2 * 65535 * 1e6 / 343000)
    assert pings == 720
    assert pings * tof < 2**30


# --- the command loop ----------------------------------------------------------------------------

@pytest.mark.slow
def test_info_scan_resend_raw_pose(session):
    board = session()
    board.send(encode_frame("INFO_REQ", 0))
    info = board.until("INFO")[-1].fields
    assert (info["samples_per_rev"], info["intensity_step_cdeg"], info["range_step_cdeg"]) == (3600, 10, 100)
    assert info["status"] == 0 and info["board_kind"] == 0 and info["last_scan_id"] == 0

    board.send(scan_cmd(1, progress=900))
    packets = board.until("SCAN_END")
    assert (packets[0].type, packets[0].fields["acked_type"], packets[0].fields["value"]) == ("ACK", 2, 1)
    # progress when the homed table starts turning, every 90 degrees while turning (4), then
    # processing start and end
    prog = [(p.fields["phase"], p.fields["done"]) for p in of(packets, "PROGRESS")]
    assert prog == [(0, 0), (0, 900), (0, 1800), (0, 2700), (0, 3600), (1, 0), (1, 1)]
    end = packets[-1].fields
    by_index = {p.fields["first"] + k: r for p in of(packets, "FEATURES")
                for k, r in enumerate(p.fields["records"])}
    assert sorted(by_index) == list(range(end["count"]))
    assert end["count"] >= 10  # the default world has 20-40 edges (edges.py)

    board.send(encode_frame("RESEND", 2, **resend_fields(1, range(3, 7), end=True)))
    packets = board.until("SCAN_END")
    assert packets[0].type == "ACK" and packets[0].fields["acked_seq"] == 2
    resent = {p.fields["first"] + k: r for p in of(packets, "FEATURES")
              for k, r in enumerate(p.fields["records"])}
    assert resent == {i: by_index[i] for i in (3, 4, 5, 6)}
    assert packets[-1].fields == end

    # RESEND beyond the end: the intersection with [0, count), i.e. nothing but SCAN_END
    board.send(encode_frame("RESEND", 3, **resend_fields(1, range(end["count"], end["count"] + 5),
                                                         end=True)))
    packets = board.until("SCAN_END")
    assert [p.type for p in packets] == ["ACK", "SCAN_END"]

    # a sparse bitmap (0, 2, 3, 4), at most 2 records per frame, each frame twice, no SCAN_END;
    # then its copy (same seq: ACK only) and an INFO_REQ to end the exchange
    sparse = encode_frame("RESEND", 20, **resend_fields(1, [0, 2, 3, 4], frame_records=2, copies=2))
    board.send(sparse + sparse + encode_frame("INFO_REQ", 21))
    packets = board.until("INFO")
    assert [(p.type, p.fields.get("first"), p.fields.get("count")) for p in packets[:-1]] == \
        [("ACK", None, None)] + [("FEATURES", 0, 1)] * 2 + [("FEATURES", 2, 2)] * 2 \
        + [("FEATURES", 4, 1)] * 2 + [("ACK", None, None)]
    assert [r for p in packets[1:-2:2] for r in p.fields["records"]] == \
        [by_index[i] for i in (0, 2, 3, 4)]

    board.send(encode_frame("RAW_REQ", 4, scan_id=1, kind=1, first=0, count=360))
    board.send(encode_frame("RAW_REQ", 5, scan_id=1, kind=0, first=3500, count=100))
    board.send(encode_frame("RESEND", 6, **resend_fields(9, [0])))
    board.send(encode_frame("RAW_REQ", 7, scan_id=1, kind=1, first=300, count=61))
    board.send(encode_frame("POSE_REQ", 8, op=1, x_mm=1200, y_mm=2300, heading_cdeg=9000))
    board.send(encode_frame("POSE_REQ", 9, op=0, x_mm=0, y_mm=0, heading_cdeg=0))
    board.send(encode_frame("INFO_REQ", 10))
    packets = board.until("INFO")
    raws = of(packets, "RAW")
    ranges = [v for p in raws if p.fields["kind"] == 1 for v in p.fields["samples"]]
    assert len(ranges) == 360 and all(0 <= v <= 10000 for v in ranges)
    # the range profile holds the feature ranges: r of each feature is the sample at its bearing
    for rec in by_index.values():
        assert rec["r_mm"] == ranges[(rec["theta_cdeg"] + 50) // 100 % 360]
    intens = [p for p in raws if p.fields["kind"] == 0]
    assert [(p.fields["first"], p.fields["count"]) for p in intens] == [(3500, 100)]
    naks = {p.fields["acked_seq"]: p.fields["code"] for p in of(packets, "NAK")}
    assert naks == {6: 5, 7: 2}  # NO_SUCH_SCAN; 300 + 61 > 360 samples: BAD_FIELD
    poses = [(p.fields["x_mm"], p.fields["y_mm"], p.fields["heading_cdeg"], p.fields["flags"])
             for p in of(packets, "POSE")]
    assert poses == [(1200, 2300, 9000, 0), (1200, 2300, 9000, 0)]
    info = packets[-1].fields
    assert info["status"] == 2 and info["last_scan_id"] == 1  # idle, holds scan 1
    assert board.close() == 1


@pytest.mark.slow
def test_stop_mid_scan_is_acknowledged_and_the_next_scan_works(session):
    # SCAN and STOP arrive together: the board reads STOP during the first steps of scan 1.
    board = session()
    board.send(scan_cmd(1, progress=100) + encode_frame("STOP", 2))
    packets = board.until("ERROR")
    kinds = [(p.type, p.fields.get("acked_type"), p.fields.get("code")) for p in packets
             if p.type != "PROGRESS"]
    assert kinds == [("ACK", 2, None), ("ACK", 3, None), ("ERROR", None, 4)]
    err = packets[-1].fields
    assert err["scan_id"] == 1
    assert err["detail"] < 100  # ended within the first 10 degrees: at once, not at the end
    assert not of(packets, "PROGRESS")
    board.send(scan_cmd(3))
    packets = board.until("SCAN_END")
    assert packets[0].fields["value"] == 2  # the next scan id
    end = packets[-1].fields
    assert end["scan_id"] == 2 and end["count"] > 0 and end["pings"] == 360
    assert board.close() == 1


@pytest.mark.slow
def test_a_retransmitted_scan_is_acked_again_not_scanned_twice(session):
    # The host's retry of a SCAN whose ACK was lost carries the same seq: same scan id, one scan.
    board = session()
    board.send(scan_cmd(7))
    first = board.until("SCAN_END")
    board.send(scan_cmd(7))
    again = board.until("ACK")
    assert again[-1].fields["value"] == first[0].fields["value"] == 1
    board.send(encode_frame("INFO_REQ", 8))
    packets = board.until("INFO")
    assert not of(packets, "PROGRESS") and not of(packets, "FEATURES")  # no second revolution
    assert packets[-1].fields["last_scan_id"] == 1
    # the same seq after another command is a new SCAN (a new host may reuse a seq)
    board.send(scan_cmd(7))
    assert board.until("SCAN_END")[-1].fields["scan_id"] == 2
    assert board.close() == 1


@pytest.mark.slow
def test_stop_during_the_index_search_ends_it_at_once(session):
    # No index mark: the search would run INDEX_SEARCH_REVS revolutions (ERROR INDEX_NOT_FOUND,
    # detail 7200). A STOP arriving with the SCAN must end it as STOPPED instead.
    board = session({"index_present": False})
    board.send(scan_cmd(1) + encode_frame("STOP", 2))
    packets = board.until("ERROR")
    assert (packets[-1].fields["code"], packets[-1].fields["detail"]) == (4, 0)
    assert [p.type for p in packets[:2]] == ["ACK", "ACK"]
    assert board.close() == 1


@pytest.mark.slow
@pytest.mark.parametrize("faults, code, detail", [
    # the sonar never answers: the first ping (sample 0) fails
    ({"sonar_dead": True}, 1, 0),
    # the index sensor never fires: homing gives up after INDEX_SEARCH_REVS x 3600 steps
    ({"index_present": False}, 2, 7200),
    # every 200th step is lost: 3600 / 200 = 18 lost steps in the revolution, beyond tolerance 1
    ({"lose_every": 200}, 3, 18),
], ids=["sonar_dead", "no_index", "lose_every_200"])
def test_sensor_faults_end_the_scan_with_an_error(session, faults, code, detail):
    board = session(faults)
    board.send(scan_cmd(1))
    packets = board.until("ERROR")
    assert (packets[-1].fields["code"], packets[-1].fields["detail"]) == (code, detail)
    assert not of(packets, "SCAN_END")
    board.send(encode_frame("INFO_REQ", 2))
    assert board.until("INFO")[-1].fields["status"] == 0  # idle, no scan kept
    assert board.close() == 1


@pytest.mark.slow
def test_bad_commands_get_naks_and_the_board_keeps_serving(rig):
    stdin = b"".join([
        raw_frame(0x02, 1, struct.pack("<BHHBHB", 1, 0, 0, 0, 0, 0)),  # SCAN flags != 0
        raw_frame(0x02, 2, struct.pack("<BHHBHB", 0, 3, 0, 0, 0, 0)),  # 0.3 degree: finer than 0.5
        raw_frame(0x02, 3, struct.pack("<BHHBHB", 0, 70, 0, 0, 0, 0)),  # 7 degrees does not divide 360
        raw_frame(0x02, 4, b"\x00"),  # SCAN too short
        raw_frame(0x01, 5, b"\x00"),  # INFO_REQ with a payload
        raw_frame(0x7E, 6),  # a type nobody defined
        raw_frame(0x01, 7, version=2),
        raw_frame(0x01, 8, fingerprint=FINGERPRINT ^ 0xFF),
        raw_frame(0x04, 9, struct.pack("<HHBBBBB", 1, 0, 0, 0, 0, 1, 1)),  # RESEND before any scan
        encode_frame("STOP", 10),  # idle STOP: still ACK
        encode_frame("INFO_REQ", 11),
    ])
    packets, _, proc = serve(stdin)
    naks = [(p.fields["acked_seq"], p.fields["code"]) for p in of(packets, "NAK")]
    # BAD_FIELD x3, BAD_LENGTH x2, UNKNOWN_TYPE, BAD_VERSION, BAD_FINGERPRINT, NO_SUCH_SCAN
    assert naks == [(1, 2), (2, 2), (3, 2), (4, 1), (5, 1), (6, 3), (7, 7), (8, 8), (9, 5)]
    assert [(p.fields["acked_type"], p.fields["acked_seq"]) for p in of(packets, "ACK")] == [(3, 10)]
    assert of(packets, "INFO")[-1].seq == len(packets) - 1
    assert proc.returncode == 1  # service.EXIT_EOF: it served until the stream ended


def _hostile_stream(rng, n_info):
    good = [encode_frame("INFO_REQ", 0), encode_frame("STOP", 1),
            encode_frame("RESEND", 2, **resend_fields(1, range(3))),
            encode_frame("POSE_REQ", 3, op=0, x_mm=0, y_mm=0, heading_cdeg=0),
            encode_frame("RAW_REQ", 4, scan_id=7, kind=0, first=0, count=5)]
    out = bytearray()
    for k in range(n_info):
        for _ in range(rng.randrange(1, 6)):
            choice = rng.randrange(5)
            if choice == 0:  # random bytes (0x03 included: Ctrl-C must not stop the board)
                out += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
            elif choice == 1:  # a frame with bit flips
                f = bytearray(rng.choice(good))
                for _ in range(rng.randrange(1, 4)):
                    f[rng.randrange(len(f))] ^= 1 << rng.randrange(8)
                out += f
            elif choice == 2:  # a truncated frame
                f = rng.choice(good)
                out += f[:rng.randrange(1, len(f))]
            elif choice == 3:  # an oversize run without a delimiter
                out += bytes(rng.randrange(1, 256) for _ in range(rng.randrange(257, 600)))
            else:  # a valid command, repeated
                out += rng.choice(good) * rng.randrange(1, 3)
        # a delimiter ends whatever garbage came before, then the probe
        out += b"\x00" + encode_frame("INFO_REQ", 40000 + k)
    return bytes(out)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_hostile_streams_leave_the_board_answering_info(rig, seed):
    n = 25
    packets, counters, proc = serve(_hostile_stream(random.Random(seed), n))
    infos = of(packets, "INFO")
    assert len(infos) >= n  # every probe answered (and any intact INFO_REQ of the noise)
    assert packets[-1].type == "INFO"  # the last probe, after all the noise
    assert proc.returncode == 1  # still serving when the stream ended: no crash, no REPL
    assert counters["crc"] == 0 and counters["truncated"] == 0  # the board's own frames are clean
    assert not of(packets, "ERROR")
    assert all(p.fields["status"] == 0 for p in infos)


@pytest.mark.slow
def test_repl_command_acks_then_leaves_the_service(rig):
    stdin = encode_frame("REPL", 5) + encode_frame("INFO_REQ", 6)
    packets, _, proc = serve(stdin)
    assert [(p.type, p.fields.get("acked_seq")) for p in packets] == [("ACK", 5)]
    assert proc.returncode == 0  # service.EXIT_REPL; the INFO_REQ after it is not served


@pytest.mark.slow
def test_noise_and_commands_during_a_scan_do_not_disturb_it(rig):
    # Everything arrives while scan 1 turns: noise (0x03 included), a RESEND (BUSY), an INFO_REQ
    # (answered, status "scanning"); the scan still completes, with all its features.
    rng = random.Random(7)
    noise = bytes(rng.randrange(256) for _ in range(400)) + b"\x03\x03\x00"
    stdin = (scan_cmd(1) + noise + encode_frame("RESEND", 2, **resend_fields(1, [0]))
             + encode_frame("INFO_REQ", 3))
    packets, counters, proc = serve(stdin)
    naks = [(p.fields["acked_type"], p.fields["code"]) for p in of(packets, "NAK")]
    assert (4, 4) in naks  # RESEND: BUSY
    info = [p.fields for p in of(packets, "INFO")]
    assert info and info[-1]["status"] & 1  # answered mid-scan, bit0 "scanning"
    end = of(packets, "SCAN_END")[0].fields
    recs = [r for p in of(packets, "FEATURES") for r in p.fields["records"]]
    assert len(recs) == end["count"] > 0
    assert zlib.crc32(feature_bytes(recs)) == end["set_crc"]
    assert proc.returncode == 1


@pytest.mark.slow
def test_per_step_loop_allocates_nothing_while_answering_the_host(rig):
    # The service's per-step poll reads the stream, answers INFO_REQ (INFO, "scanning") and NAKs
    # other commands BUSY - all inside the revolution, under heap_lock, on top of the noise.
    rng = random.Random(11)
    stdin = (bytes(rng.randrange(256) for _ in range(300)) + b"\x00" + encode_frame("INFO_REQ", 1)
             + encode_frame("RESEND", 2, **resend_fields(1, [0])) + b"\x03\x03")
    proc = run_micropython("serve_virtual_locked", stdin=stdin)  # tests/mpy_lib
    assert proc.stderr.decode().split() == ["no-alloc", "3600"]
    packets, counters = decode_all(proc.stdout)
    assert counters["crc"] == 0
    assert [p.fields["status"] for p in of(packets, "INFO")] == [1]
    assert [(p.fields["acked_type"], p.fields["code"]) for p in of(packets, "NAK")] == [(4, 4)]
    assert len(of(packets, "PROGRESS")) == 1 + 360  # the start, then every 10 ddeg


@pytest.mark.slow
def test_an_internal_error_is_reported_and_the_board_serves_on(session):
    # the line sensor's 100th read raises ValueError("adc gone"); flat at 1000 counts otherwise
    board = session({"line_fails_at": 100})
    board.send(scan_cmd(1))
    packets = board.until("ERROR")
    assert packets[-1].fields["code"] == 5  # INTERNAL
    board.send(encode_frame("INFO_REQ", 2))
    packets = board.until("INFO")
    logs = [p.fields for p in of(packets, "LOG")]
    assert logs and logs[0]["level"] == 3 and "adc gone" in logs[0]["text"]
    assert packets[-1].fields["status"] == 0
    # the next scan runs (re-homed) and a flat profile gives a scan with no features
    board.send(scan_cmd(3))
    packets = board.until("SCAN_END")
    end = packets[-1].fields
    assert end["count"] == 0 and not of(packets, "FEATURES")
    assert end["set_crc"] == 0  # CRC-32 of nothing
    assert board.close() == 1


@pytest.mark.slow
def test_ping_cadence_is_bounded_by_the_time_of_flight_even_if_the_driver_says_less(session):
    # A sonar driver claiming a 1 ms cycle: the sequencer still spaces pings by the flight time to
    # 10 m (58309 us at config.sound_mm_per_s(20)), so 360 pings take at least 359 x 58.309 ms.
    board = session({"sonar_cycle_us": 1000})
    board.send(scan_cmd(1))
    end = board.until("SCAN_END")[-1].fields
    assert end["scan_ms"] >= 359 * 58309 // 1000
    assert end["scan_ms"] <= 1.1 * end["tof_limit_ms"]
    assert board.close() == 1


def test_a_table_that_trails_its_steps_meets_the_mark_at_the_same_lag_homing_and_scanning():
    # homing and the revolution both look at the index right after advancing (after waiting for
    # the step before): the trailing table is seen at the mark one revolution after homing found
    # it, so no step is reported lost. (Looking after the wait in one and before it in the other
    # sees the mark at different lags: a scan reported a lost step, or, with this one-sample mark,
    # missed its edge: INDEX_NOT_FOUND.) acquire() raising would fail the run here.
    # (cases_firmware_runtime.lagging_table: the table trails each step until its time has passed)
    r = run_case(PROBE, "lagging_table")
    assert r["lost"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("period, read_us, status", [(100_000, 0, "ok"), (20, 40, "fail")])
def test_selftest_timing_fails_when_a_steps_work_outlasts_the_step(rig, period, read_us, status):
    # the virtual board's read + step + index cost a few µs of CPU on the unix port (1-2 µs on a
    # fast machine, tens under load): far inside a 100 ms step (its simulated clock makes the long
    # steps instant). The failing case makes each read sleep 40 µs of the port's real clock, which
    # the check reads, so a step's work is at least 40 µs against a 20 µs period whatever the
    # machine's speed (the schedule could not keep up: a fail, not "ok")
    r = run_case(PROBE, "selftest_timing", period_us=period, read_us=read_us)
    timing = [c for c in r["checks"] if c[0] == "timing"][0]
    assert timing[1] == status, timing
    f = r["figures"]
    assert f["step_period_us"] == period
    assert (f["step_work_us"] >= period) == (status == "fail")
    assert f["step_work_us"] >= read_us
    assert "fail at 100 %" in timing[2]
