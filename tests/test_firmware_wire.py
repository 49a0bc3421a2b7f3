"""The board codec (firmware/wire.py) against protocol/vectors, under CPython and the real unix port.

Board->host vectors: the Sender must write exactly ``frame_hex`` (under ``micropython.heap_lock()``
on the unix port: no allocation per frame). Host->board vectors: the Receiver must deliver the
command and ``command()`` its fields. Rejection vectors: the Receiver must not deliver them as valid
commands; CRC-valid refusals give the NAK code the vector names.
"""

import binascii
import importlib.util
import io
import random
import struct

import pytest

from omnihoming.fw import wire
from conftest import MPY_TEST_LIB, load_vectors, run_case

from omnihoming.link import cobs, decode_frame, schema


def _load_wire_send():
    """tests/mpy_lib/wire_send.py: a board vector's Sender call, the same under CPython and the
    unix port (it imports no firmware: it is given ``wire``)."""
    spec = importlib.util.spec_from_file_location("wire_send", MPY_TEST_LIB / "wire_send.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


wire_send = _load_wire_send()

BOARD = load_vectors("board")
COMMANDS = load_vectors("commands")
REJECT = load_vectors("reject")

# wire.Receiver.counts, in the order its docstring gives (RX_COUNTS)
RX_COUNTS = ["frames_ok", "crc_errors", "oversize", "runts", "cobs_errors", "version_mismatch",
             "fingerprint_mismatch", "unknown_type"]


def counters(rx):
    return dict(zip(RX_COUNTS, rx.counts))


# The host decoder's reason -> the board Receiver's counter for frames that never reach a NAK.
RX_COUNTER = {"crc": "crc_errors", "truncated": "cobs_errors", "runt": "runts",
              "oversize": "oversize"}

# Field order of each command's decoded tuple (PROTOCOL.md order).
COMMAND_FIELDS = {
    "INFO_REQ": (), "STOP": (), "REPL": (),
    "SCAN": ("flags", "sonar_step_ddeg", "edge_threshold_q8", "lowpass_half_width",
             "progress_every_ddeg", "frame_records"),
    "RESEND": ("scan_id", "first", "frame_records", "copies", "flags", "count"),
    "RAW_REQ": ("scan_id", "kind", "first", "count"),
    "POSE_REQ": ("op", "x_mm", "y_mm", "heading_cdeg"),
}


def _send_args(vec):
    """A board vector as tests/mpy_lib/wire_send.py reproduces it with the Sender, under CPython and
    MicroPython alike: (type, seq, the call's integers in the Sender's order, what it takes beside
    them)."""
    p = vec["packet"]
    f = p["fields"]
    t = p["type"]
    extra = None
    if t == "INFO":
        args = [f[k] for k in (
            "fw_major", "fw_minor", "fw_patch", "board_kind", "motor_steps_per_rev",
            "samples_per_rev", "intensity_step_cdeg", "range_step_cdeg", "sonar_max_mm",
            "max_features", "status", "last_scan_id", "board_id")]
    elif t in ("ACK", "NAK"):
        args = [f["acked_type"], f["acked_seq"], f["value" if t == "ACK" else "code"]]
    elif t == "PROGRESS":
        args = [f["scan_id"], f["phase"], f["done"], f["total"]]
    elif t == "FEATURES":
        # records at byte offset 18 of a larger buffer: offset is honoured
        extra = [list(r.values()) for r in f["records"]]
        args = [f["scan_id"], f["first"], len(extra)]
    elif t == "SCAN_END":
        full = next(v for v in BOARD if v["name"] == "features_full_batch")
        extra = [list(r.values()) for r in full["packet"]["fields"]["records"]]
        args = [f[k] for k in ("scan_id", "count", "proc_us", "heap_peak", "scan_ms",
                               "tof_limit_ms", "lost_steps", "pings_no_echo", "pings")]
    elif t == "RAW":
        extra = f["samples"]
        args = [f["scan_id"], f["kind"], f["first"], len(extra)]
    elif t == "ERROR":
        args = [f["code"], f["scan_id"], f["detail"]]
    elif t == "LOG":
        extra = f["text"]
        args = [f["level"]]
    elif t == "POSE":
        args = [f["x_mm"], f["y_mm"], f["heading_cdeg"], f["flags"]]
    else:  # pragma: no cover - a new packet type needs a case here and in wire_send
        raise AssertionError("no Sender call for %s" % t)
    return t, p["seq"], args, extra


@pytest.mark.parametrize("vec", BOARD, ids=[v["name"] for v in BOARD])
def test_sender_matches_board_vector_cpython(vec):
    out = io.BytesIO()
    tx = wire.Sender(wire.stream_writer(out))
    t, seq, args, extra = _send_args(vec)
    wire_send.send(wire, tx, t, seq, args, wire_send.prepare(wire, t, extra))
    assert out.getvalue().hex() == vec["frame_hex"]
    assert tx.seq == (vec["packet"]["seq"] + 1) & 0xFFFF


def _feed_all(rx, data, chunk):
    """Feed data in chunks of ``chunk`` bytes; return the list of (status, type, seq, command)."""
    events = []
    pos = 0
    while pos < len(data):
        n = min(chunk, len(data) - pos)
        used = 0
        while used < n:
            used += rx.feed(data, pos + used, n - used)
            if rx.status == 0:
                events.append((0, rx.type, rx.seq, rx.command()))
            elif rx.status > 0:
                events.append((rx.status, rx.type, rx.seq, None))
        pos += n
    return events


@pytest.mark.parametrize("vec", COMMANDS, ids=[v["name"] for v in COMMANDS])
@pytest.mark.parametrize("chunk", [1, 7, 1000])
def test_receiver_decodes_command_vector_cpython(vec, chunk):
    rx = wire.Receiver()
    frame = bytes.fromhex(vec["frame_hex"])
    events = _feed_all(rx, b"\x00" + frame, chunk)  # a leading flush delimiter is harmless
    p = vec["packet"]
    want = tuple(p["fields"][k] for k in COMMAND_FIELDS[p["type"]])
    assert events == [(0, schema.TYPE_CODES[p["type"]], p["seq"], (0, want))]


@pytest.mark.parametrize("vec", REJECT, ids=[v["name"] for v in REJECT])
def test_receiver_refuses_reject_vector_cpython(vec):
    rx = wire.Receiver()
    frame = bytes.fromhex(vec["frame_hex"])
    events = _feed_all(rx, frame, 5)
    reason = vec["expect_error"]
    if reason in RX_COUNTER:
        assert events == []
        assert counters(rx)[RX_COUNTER[reason]] == 1
    elif "expect_nak" in vec:
        # CRC-valid: either refused in the header (status = NAK) or by the command decoder
        assert len(events) == 1
        status, _type, seq, cmd = events[0]
        got = status if status > 0 else cmd[0]
        assert got == vec["expect_nak"]
    else:
        # board->host packets refused by the host (range/length): the board never accepts
        # board->host types, so it answers UNKNOWN_TYPE.
        assert events and events[0][0] == wire.NAK_UNKNOWN_TYPE


# The board's literal layouts (firmware/wire.py): packet -> (struct format, its size), the names in
# wire. SCAN_END is packed in two parts, checked below.
WIRE_LAYOUTS = {
    "SCAN": ("_F_SCAN", "_N_SCAN"), "RESEND": ("_F_RESEND", "RESEND_FIXED"),
    "RAW_REQ": ("_F_RAW_REQ", "_N_RAW_REQ"), "POSE_REQ": ("_F_POSE_REQ", "_N_POSE_REQ"),
    "INFO": ("_F_INFO", "_N_INFO"), "ACK": ("_F_ACK", "_N_ACK"), "NAK": ("_F_NAK", "_N_NAK"),
    "PROGRESS": ("_F_PROGRESS", "_N_PROGRESS"), "FEATURES": ("_F_FEATURES", "_N_FEATURES"),
    "RAW": ("_F_RAW", "_N_RAW"), "ERROR": ("_F_ERROR", "_N_ERROR"), "LOG": ("_F_LOG", "_N_LOG"),
    "POSE": ("_F_POSE", "_N_POSE"),
}


def test_wire_literals_are_the_host_schema():
    # The host's construct schema is the one definition of the format; the board writes its
    # layouts as literals, each checked here against the construct struct it stands for.
    fmt = schema.struct_format
    empty = {name for name, s in schema.PAYLOADS.items() if not s.subcons}
    assert set(WIRE_LAYOUTS) | {"SCAN_END"} | empty == set(schema.PAYLOADS)
    for name, (f, n) in WIRE_LAYOUTS.items():
        assert getattr(wire, f) == fmt(schema.PAYLOADS[name]), name
        assert getattr(wire, n) == struct.calcsize(getattr(wire, f)), name
    end = fmt(schema.PAYLOADS["SCAN_END"])  # head (to set_crc, a u32) + tail
    assert wire._F_END_HEAD + wire._F_END_TAIL[1:] == end
    assert wire._F_END_HEAD.endswith("I") and wire._F_END_HEAD_HALVES == wire._F_END_HEAD[:-1] + "HH"
    assert (wire._N_END_HEAD, wire._N_SCAN_END) == (struct.calcsize(wire._F_END_HEAD),
                                                    struct.calcsize(end))
    assert wire._HEADER_FMT == fmt(schema.Header)
    assert wire._FEATURE_FMT == fmt(schema.Feature)
    assert struct.calcsize(wire._HEADER_FMT) == wire.HEADER_SIZE == schema.HEADER_SIZE
    assert struct.calcsize(wire._FEATURE_FMT) == wire.FEATURE_SIZE == schema.FEATURE_SIZE


def _wire(name):
    """wire's constant ``name``, public or module-private (``_name``: inlined on the board)."""
    return getattr(wire, name) if hasattr(wire, name) else getattr(wire, "_" + name)


def test_wire_codes_and_sizes_are_the_host_schema():
    for name, code in schema.TYPE_CODES.items():
        assert _wire("T_" + name) == code, name
    for m in schema.Nak:
        assert _wire("NAK_" + m.name) == m.value
    for m in schema.Error:
        assert _wire("ERR_" + m.name) == m.value
    for m in schema.Status:
        assert _wire("STATUS_" + m.name) == m.value
    for name in ("PROTO_VERSION", "HEADER_SIZE", "CRC_SIZE", "MAX_FRAME", "MAX_PAYLOAD",
                 "MAX_ENCODED", "FEATURE_SIZE", "FEATURES_PER_FRAME", "RAW_PER_FRAME",
                 "MAX_LOG_TEXT", "MAX_RESEND_BITS", "MAX_COPIES", "RESEND_END"):
        assert _wire(name) == getattr(schema, name), name


def test_fingerprint_is_the_host_schema_s_and_pinned_by_vectors():
    # The board carries the byte the host derives from its schema text; every good vector's
    # header byte 1 is it.
    assert wire.FINGERPRINT == schema.FINGERPRINT == binascii.crc32(
        schema.schema_text().encode()) & 0xFF
    for vec in BOARD + COMMANDS:
        raw = cobs.decode(bytes.fromhex(vec["frame_hex"])[:-1])
        assert raw[1] == wire.FINGERPRINT


def _crc32(data):
    c = wire.Crc32()
    c.update(data, 0, len(data))
    return c.value()


def test_crc32_halves_equal_binascii():
    # The board's table CRC in two 16-bit halves against zlib's, incl. the check value
    # CRC-32("123456789") = 0xCBF43926 (docs/ENGINEERING-NOTES.md, "Framing").
    assert _crc32(b"123456789") == 0xCBF43926
    rng = random.Random(2)
    for n in (0, 1, 5, 255, 256):
        data = bytes(rng.randrange(256) for _ in range(n))
        assert _crc32(data) == binascii.crc32(data)
    c = wire.Crc32()
    c.update(b"1234", 0, 4)
    c.update(b"xx56789", 2, 5)  # incremental over pieces == one pass
    assert c.value() == 0xCBF43926


def test_cobs_254_nonzero_bytes_get_no_trailing_code_byte():
    # 254 non-zero bytes 01..fe: one full block, code ff, and nothing after (Wikipedia's COBS
    # example 4; encoders differ here (docs/ENGINEERING-NOTES.md, "Framing"), so we pin it).
    src = bytes(range(1, 255))
    dst = bytearray(300)
    k = wire.cobs_encode_into(src, len(src), dst)
    assert bytes(dst[:k]) == b"\xff" + src
    # 255 bytes 01..ff: ff block, then 02 ff
    src = bytes(range(1, 256))
    k = wire.cobs_encode_into(src, len(src), dst)
    assert bytes(dst[:k]) == b"\xff" + bytes(range(1, 255)) + b"\x02\xff"


def test_receiver_accepts_both_cobs_forms_of_a_final_full_block():
    # A 256-byte frame 01 00 x*254 ends in a full 254-byte run; encoders differ in whether a
    # trailing 01 code byte follows it, so the receiver must take both. Only a fingerprint of 0
    # puts the zero there: the CRC-valid frame is then refused as BAD_FINGERPRINT, with the
    # whole 247-byte payload decoded.
    seq = 0x0101
    while True:
        body = bytes([wire.PROTO_VERSION, 0, schema.TYPE_CODES["LOG"], seq & 0xFF, seq >> 8]) + b"\x41" * 247
        raw = body + binascii.crc32(body).to_bytes(4, "little")
        if 0 not in raw[2:]:
            break
        seq += 1
    enc = b"\x02\x01\xff" + raw[2:]  # code 02: [01] + implied zero; code ff: 254 bytes
    for tail in (b"", b"\x01"):
        rx = wire.Receiver()
        frame = enc + tail + b"\x00"
        rx.feed(frame, 0, len(frame))
        assert (rx.status, rx.seq, rx.length) == (wire.NAK_BAD_FINGERPRINT, seq, 247)
        assert bytes(rx.buf) == raw


def test_receiver_counts_oversize_and_stays_bounded():
    rx = wire.Receiver()
    junk = bytes([0x55]) * 1000 + b"\x00"
    good = bytes.fromhex(next(v for v in COMMANDS if v["name"] == "stop")["frame_hex"])
    events = _feed_all(rx, junk + good, 64)
    assert counters(rx)["oversize"] == 1
    assert len(rx.buf) == wire.MAX_FRAME
    assert [e[:3] for e in events] == [(0, wire.T_STOP, 3)]


def test_decode_command_never_raises_on_any_length():
    buf = bytes(range(256))
    for ptype in range(256):
        for n in (0, 1, 6, 7, 8, 9, 10, 247):
            code, fields = wire.decode_command(ptype, buf, 5, n)
            assert (code == 0) == (fields is not None)
            assert 0 <= code <= wire.NAK_BAD_FINGERPRINT


def test_log_truncates_at_a_character_boundary():
    out = io.BytesIO()
    tx = wire.Sender(wire.stream_writer(out))
    tx.log(1, "\u03b8" * 200)  # 400 bytes of 2-byte characters -> 240 bytes = 120 characters
    p = decode_frame(out.getvalue())
    assert p.fields["text"] == "\u03b8" * 120
    out = io.BytesIO()
    tx = wire.Sender(wire.stream_writer(out))
    tx.log(1, "a" + "\u20ac" * 100)  # 1 + 3*100 bytes; 240 would split the 80th euro sign
    p = decode_frame(out.getvalue())
    assert p.fields["text"] == "a" + "\u20ac" * 79  # 1 + 237 = 238 bytes


def test_firmware_codec_under_micropython_matches_every_vector():
    # (tests/mpy_lib/cases_wire.py vectors: one line per vector, as its docstring gives them)
    lines = run_case("cases_wire", "vectors", heap="256k",
                     board=[["B:" + v["name"]] + list(_send_args(v)) for v in BOARD],
                     received=[["R:" + v["name"], v["frame_hex"]] for v in COMMANDS + REJECT])
    assert lines[0] == "FP %d %d" % (wire.FINGERPRINT, 0xCBF43926)
    got = {}
    for line in lines[1:]:
        if line.startswith("B:"):
            name, rest = line.split(" ", 1)
            got[name] = rest
        else:
            name, statuses, ptype, seq, code, fields, counters = line.split(";")
            got[name] = (statuses, int(ptype), int(seq), int(code), fields,
                         [int(x) for x in counters.split(",")])
    for vec in BOARD:
        assert got["B:" + vec["name"]] == vec["frame_hex"], vec["name"]
    for vec in COMMANDS:
        p = vec["packet"]
        want = ",".join(str(p["fields"][k]) for k in COMMAND_FIELDS[p["type"]])
        statuses, ptype, seq, code, fields, _counters = got["R:" + vec["name"]]
        assert (statuses, seq, code, fields) == ("0", p["seq"], 0, want), vec["name"]
    counter_names = ["crc_errors", "cobs_errors", "runts", "oversize"]
    for vec in REJECT:
        statuses, _ptype, _seq, code, _fields, counters = got["R:" + vec["name"]]
        reason = vec["expect_error"]
        if reason in RX_COUNTER:
            assert statuses == "", vec["name"]
            want = [int(name == RX_COUNTER[reason]) for name in counter_names]
            assert counters == want, vec["name"]
        elif "expect_nak" in vec:
            nak = vec["expect_nak"]
            assert statuses == str(nak) or (statuses == "0" and code == nak), vec["name"]
        else:  # board->host types reaching the board: UNKNOWN_TYPE
            assert statuses == str(wire.NAK_UNKNOWN_TYPE), vec["name"]


def test_viper_twins_equal_the_reference_loops_under_micropython():
    # Random buffers (bytearray and bytes sources, odd offsets, runs of non-zero bytes for the
    # 254-byte COBS edge): CRC, COBS and copy of the viper twins == the plain-Python reference.
    # (tests/mpy_lib/cases_wire.py viper_twins: [trials that agree, the viper COBS in use])
    assert run_case("cases_wire", "viper_twins", trials=60, seed=12345) == [60, True]


def test_receiver_under_heap_lock_survives_random_garbage_on_the_unix_port():
    # 16 KiB of pseudo-random bytes (zeros included) with every command vector embedded, each
    # behind a 0x00 flush: under heap_lock the receiver must deliver exactly those commands, in
    # order, and allocate nothing whatever the garbage does (long runs, runts, bad CRCs).
    frames = [bytes.fromhex(v["frame_hex"]) for v in COMMANDS]
    rng = random.Random(9)
    data = bytearray()
    for frame in frames * 3:
        data += bytes(rng.randrange(256) if rng.random() < 0.9 else 0
                      for _ in range(rng.randrange(0, 600)))
        data += b"\x00" + frame
    # (tests/mpy_lib/cases_wire.py receive_garbage: [types delivered, a count but frames_ok rose])
    out = run_case("cases_wire", "receive_garbage", data_hex=bytes(data).hex())
    want = [bytes.fromhex(v["frame_hex"]) for v in COMMANDS] * 3
    assert out[0] == [schema.TYPE_CODES[decode_frame(f).type] for f in want]
    assert out[1] is True
