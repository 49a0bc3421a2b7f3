"""The board codec (firmware/wire.py) against protocol/vectors, under CPython and the real unix port.

Board->host vectors: the Sender must write exactly ``frame_hex`` (under ``micropython.heap_lock()``
on the unix port: no allocation per frame). Host->board vectors: the Receiver must deliver the
command and ``command()`` its fields. Rejection vectors: the Receiver must not deliver them as valid
commands; CRC-valid refusals give the NAK code the vector names.
"""

import binascii
import io
import random
import struct

import pytest

from omnihoming.fw import wire
from conftest import load_vectors, run_micropython

from omnihoming.link import cobs, decode_frame, schema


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


def _send_call(vec):
    """(setup code, send code) reproducing a board vector with the Sender, as Python source that
    both CPython and MicroPython run; the send code allocates nothing."""
    p = vec["packet"]
    f = p["fields"]
    t = p["type"]
    setup = ""
    if t == "INFO":
        call = "tx.info(%d, %d, %d, %d, %d, %d, %d, %d, %d, %d, %d, %d, %d)" % tuple(f[k] for k in (
            "fw_major", "fw_minor", "fw_patch", "board_kind", "motor_steps_per_rev",
            "samples_per_rev", "intensity_step_cdeg", "range_step_cdeg", "sonar_max_mm",
            "max_features", "status", "last_scan_id", "board_id"))
    elif t == "ACK":
        call = "tx.ack(%d, %d, %d)" % (f["acked_type"], f["acked_seq"], f["value"])
    elif t == "NAK":
        call = "tx.nak(%d, %d, %d)" % (f["acked_type"], f["acked_seq"], f["code"])
    elif t == "PROGRESS":
        call = "tx.progress(%d, %d, %d, %d)" % (f["scan_id"], f["phase"], f["done"], f["total"])
    elif t == "FEATURES":
        recs = [tuple(r.values()) for r in f["records"]]
        # records at byte offset 18 of a larger buffer: offset is honoured
        setup = ("recs = bytearray(%d)\nfor i, r in enumerate(%r):\n"
                 "    wire.pack_feature_into(recs, 18 + 18 * i, r)\n") % (18 * (len(recs) + 1), recs)
        call = "tx.features(%d, %d, recs, 18, %d)" % (f["scan_id"], f["first"], len(recs))
    elif t == "SCAN_END":
        full = next(v for v in BOARD if v["name"] == "features_full_batch")
        recs = [tuple(r.values()) for r in full["packet"]["fields"]["records"]]
        setup = ("crec = bytearray(%d)\nfor i, r in enumerate(%r):\n"
                 "    wire.pack_feature_into(crec, 18 * i, r)\ncrc = wire.Crc32()\n"
                 % (18 * len(recs), recs))
        call = ("crc.reset()\ncrc.update(crec, 0, %d)\n"
                "tx.scan_end(%d, %d, crc, %d, %d, %d, %d, %d, %d, %d)" % (
                    18 * len(recs), f["scan_id"], f["count"], f["proc_us"], f["heap_peak"],
                    f["scan_ms"], f["tof_limit_ms"], f["lost_steps"], f["pings_no_echo"],
                    f["pings"]))
    elif t == "RAW":
        setup = "from array import array\nsamples = array('H', %r)\n" % ([0, 0] + f["samples"])
        call = "tx.raw(%d, %d, %d, samples, 2, %d)" % (f["scan_id"], f["kind"], f["first"],
                                                       len(f["samples"]))
    elif t == "ERROR":
        call = "tx.error(%d, %d, %d)" % (f["code"], f["scan_id"], f["detail"])
    elif t == "LOG":
        call = "tx.log(%d, %r)" % (f["level"], f["text"].encode())
    elif t == "POSE":
        call = "tx.pose(%d, %d, %d, %d)" % (f["x_mm"], f["y_mm"], f["heading_cdeg"], f["flags"])
    else:  # pragma: no cover - a new packet type needs a case here
        raise AssertionError("no Sender call for %s" % t)
    return setup, "tx.seq = %d\n%s\n" % (p["seq"], call)


@pytest.mark.parametrize("vec", BOARD, ids=[v["name"] for v in BOARD])
def test_sender_matches_board_vector_cpython(vec):
    out = io.BytesIO()
    tx = wire.Sender(wire.stream_writer(out))  # noqa: F841 - used by the exec'd code
    setup, call = _send_call(vec)
    env = {"wire": wire, "tx": tx}
    exec(setup + call, env)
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


def _mpy_script():
    """One MicroPython program checking every vector; prints one line per vector."""
    lines = [
        "import binascii, micropython, wire",
        "out = bytearray(300)",
        "n_out = [0]",
        "def write(buf, n):",
        "    for i in range(n):",
        "        out[i] = buf[i]",
        "    n_out[0] = n",
        "tx = wire.Sender(write)",
        "rx = wire.Receiver()",
        "def show(name):",
        "    print(name, binascii.hexlify(memoryview(out)[:n_out[0]]).decode())",
        "c = wire.Crc32()",
        "c.update(b'123456789', 0, 9)",
        "print('FP', wire.FINGERPRINT, c.value())",
        "ev_status = bytearray(4)",
        "def feed_all(rx, data):",
        "    # feed in 3-byte pieces, recording each frame the caller must act on (no allocation)",
        "    used = 0",
        "    ev_n = 0",
        "    while used < len(data):",
        "        k = 3 if len(data) - used > 3 else len(data) - used",
        "        used += rx.feed(data, used, k)",
        "        if rx.status >= 0 and ev_n < 4:",
        "            ev_status[ev_n] = rx.status",
        "            ev_n += 1",
        "    return ev_n",
    ]
    for vec in BOARD:
        setup, call = _send_call(vec)
        lines.append(setup)
        lines.append("micropython.heap_lock()")
        lines.append(call)
        lines.append("micropython.heap_unlock()")
        lines.append("show(%r)" % ("B:" + vec["name"]))
    for vec in COMMANDS + REJECT:
        frame = bytes.fromhex(vec["frame_hex"])
        lines.append("rx = wire.Receiver()")
        lines.append("data = %r" % frame)
        # under heap_lock: the receive path; the command decoder (may allocate) runs after
        lines.append("micropython.heap_lock()")
        lines.append("ev_n = feed_all(rx, data)")
        lines.append("micropython.heap_unlock()")
        lines.append("cmd = rx.command() if ev_n and ev_status[0] == 0 else (-1, ())")
        lines.append("print(%r + ';' + ','.join([str(x) for x in ev_status[:ev_n]]) + ';%%d;%%d;%%d;'"
                     " %% (rx.type, rx.seq, cmd[0]) + ','.join([str(x) for x in (cmd[1] or ())])"
                     " + ';%%d,%%d,%%d,%%d' %% (rx.counts[1], rx.counts[4], rx.counts[3],"
                     " rx.counts[2]))"  # crc_errors, cobs_errors, runts, oversize (RX_COUNTS)
                     % ("R:" + vec["name"]))
    return "\n".join(lines) + "\n"


def test_firmware_codec_under_micropython_matches_every_vector():
    proc = run_micropython(_mpy_script(), heap="256k")
    lines = proc.stdout.decode().splitlines()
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
    code = """
import wire, wire_ref
seed = 12345
def rnd():
    global seed
    seed = (seed * 1103515245 + 12345) & 0x7FFFFFFF
    return seed >> 8
ok = 0
for trial in range(60):
    n = rnd() % 300
    nonzero = trial % 3 == 0
    src = bytearray((rnd() % 255 + 1) if nonzero else (rnd() % 256) for _ in range(n))
    if trial % 2:
        src = bytes(src)
    a = bytearray(320)
    b = bytearray(320)
    ka = wire_ref.cobs_encode(src, n, a)
    kb = wire._cobs_encode_v(src, n, b)
    assert ka == kb and a == b, ("cobs", trial)
    off = rnd() % (n + 1)
    sa = wire.array("H", (0xFFFF, 0xFFFF))
    sb = wire.array("H", (0xFFFF, 0xFFFF))
    wire_ref.crc_update(sa, src, off, n - off)
    wire._crc_update_v(sb, src, off, n - off)
    assert sa == sb, ("crc", trial)
    da = bytearray(320)
    db = bytearray(320)
    wire_ref.copy(da, 7, src, off, n - off)
    wire._copy_v(db, 7, src, off, n - off)
    assert da == db, ("copy", trial)
    ok += 1
print(ok, wire._cobs_encode is wire._cobs_encode_v)
"""
    proc = run_micropython(code)
    assert proc.stdout.decode().split() == ["60", "True"]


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
    code = """
import micropython, wire
data = %r
rx = wire.Receiver()
got = bytearray(64)
def run():
    used = 0
    k = 0
    n = len(data)
    while used < n:
        used += rx.feed(data, used, n - used)
        if rx.status == 0 and k < 64:
            got[k] = rx.type
            k += 1
    return k
k = 0  # (a new global under heap_lock would grow the module dict)
micropython.heap_lock()
k = run()
micropython.heap_unlock()
print(list(got[:k]))
print(sum(rx.counts) - rx.counts[0] > 0)  # the counts but frames_ok (RX_COUNTS)
""" % bytes(data)
    proc = run_micropython(code)
    out = proc.stdout.decode().splitlines()
    want = [bytes.fromhex(v["frame_hex"]) for v in COMMANDS] * 3
    assert out[0] == repr([schema.TYPE_CODES[decode_frame(f).type] for f in want])
    assert out[1] == "True"
