"""The host stream decoder: any chunking, garbage, bit flips, truncations, duplicates, overflow.

The property throughout: every intact frame comes out (in order), no damaged frame is accepted,
no exception escapes, and the counters account for every byte.
"""

import binascii
import io
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from omnihoming.fw import wire
from conftest import good_vectors
from omnihoming.link import (StreamDecoder, cobs, decode_all, decode_frame, encode_frame,
                             schema)
from omnihoming.link.codec import raw_frame

GOOD = good_vectors()
FRAMES = [bytes.fromhex(v["frame_hex"]) for v in GOOD]
PACKETS = [decode_frame(f) for f in FRAMES]

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _feed_chunks(data, cuts):
    dec = StreamDecoder()
    out = []
    prev = 0
    for cut in sorted(set(cuts)) + [len(data)]:
        out += dec.feed(data[prev:cut])
        prev = cut
    dec.flush()
    return out, dec.counters


@SETTINGS
@given(st.lists(st.integers(0, len(FRAMES) - 1), min_size=1, max_size=30),
       st.lists(st.integers(0, 10_000), max_size=40))
def test_split_anywhere_gives_the_same_packets(order, cuts):
    data = b"".join(FRAMES[i] for i in order)
    got, counters = _feed_chunks(data, [c % (len(data) + 1) for c in cuts])
    assert got == [PACKETS[i] for i in order]
    assert counters["bytes_skipped"] == 0
    assert counters["frames_ok"] == len(order)
    assert counters["bytes_in"] == len(data)


def _damage(frame, rng):
    """A copy of a frame damaged so that it must not decode: (bytes, how)."""
    how = rng.choice(["flip", "truncate", "drop", "insert"])
    body = bytearray(frame[:-1])
    if how == "flip":
        i = rng.randrange(len(body))
        body[i] ^= 1 << rng.randrange(8)  # a flip to 0x00 splits it: both halves damaged
    elif how == "truncate":
        body = body[:rng.randrange(1, len(body))]
    elif how == "drop":
        del body[rng.randrange(len(body))]
    else:
        body.insert(rng.randrange(len(body) + 1), rng.randrange(1, 256))
    return bytes(body) + b"\x00", how


@pytest.mark.slow
@SETTINGS
@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 10_000), max_size=20))
def test_intact_frames_survive_garbage_damage_and_duplicates(seed, cuts):
    rng = random.Random(seed)
    parts, want = [], []
    for _ in range(rng.randrange(5, 25)):
        k = rng.randrange(len(FRAMES))
        roll = rng.random()
        if roll < 0.25:  # garbage burst, delimiter-terminated so it cannot swallow a frame
            parts.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 400))) + b"\x00")
        elif roll < 0.5:
            damaged, _how = _damage(FRAMES[k], rng)
            parts.append(damaged)
            if damaged.endswith(FRAMES[k]):  # e.g. 05 inserted after a leading 05: the intact
                want.append(PACKETS[k])      # frame is on the wire behind one glued byte
        elif roll < 0.6:  # a duplicate: an intact frame twice is two intact frames
            parts += [FRAMES[k], FRAMES[k]]
            want += [PACKETS[k], PACKETS[k]]
        else:
            parts.append(FRAMES[k])
            want.append(PACKETS[k])
    data = b"".join(parts)
    got, counters = _feed_chunks(data, [c % (len(data) + 1) for c in cuts])
    # A damaged or random candidate passes COBS, the 32-bit CRC *and* the header/length/range
    # checks with probability < 2**-32 each; the intact ones must all be there, in order.
    assert got == want
    assert counters["frames_ok"] == len(want)
    assert counters["bytes_skipped"] == len(data) - sum(p.size for p in got)


@SETTINGS
@given(st.integers(0, len(FRAMES) - 1), st.binary(max_size=600), st.integers(0, 2))
def test_glued_garbage_before_an_intact_frame_is_recovered(k, garbage, kind):
    # garbage / a truncated copy / a long noise run directly in front of a frame, no delimiter
    # between: the frame still comes out, the bytes in front are skipped.
    if kind == 1:
        garbage = FRAMES[(k + 1) % len(FRAMES)][:len(garbage) % 40 + 1]
    elif kind == 2:
        garbage = bytes([0x5A]) * (300 + len(garbage))
    garbage = garbage.replace(b"\x00", b"\x01")
    got, counters = decode_all(garbage + FRAMES[k] + FRAMES[0])
    assert got == [PACKETS[k], PACKETS[0]]
    assert counters["bytes_skipped"] == len(garbage)
    assert counters["recovered"] == (1 if garbage else 0)


@pytest.mark.slow
def test_every_single_bit_flip_of_every_vector_is_refused():
    # CRC-32 detects all 1-bit errors (any burst <= 32 bits), whatever COBS makes of them.
    for frame in FRAMES:
        body = frame[:-1]
        for i in range(len(body)):
            for bit in range(8):
                damaged = bytearray(body)
                damaged[i] ^= 1 << bit
                got, counters = decode_all(bytes(damaged) + b"\x00")
                assert got == [], (frame.hex(), i, bit)
                assert counters["frames_ok"] == 0


def test_every_truncation_is_refused_and_the_next_frame_survives():
    nxt = FRAMES[0]
    for frame in FRAMES:
        for cut in range(1, len(frame) - 1):
            got, counters = decode_all(frame[:cut] + b"\x00" + nxt)
            assert got == [PACKETS[0]], (frame.hex(), cut)


def test_overflow_is_bounded_and_counted_once():
    dec = StreamDecoder()
    junk = bytes([0x42]) * 10_000
    for i in range(0, len(junk), 100):
        assert dec.feed(junk[i:i + 100]) == []
        assert dec.pending_bytes <= schema.MAX_ENCODED
    assert dec.feed(b"\x00" + FRAMES[0]) == [PACKETS[0]]
    assert dec.counters["oversize"] == 1
    assert dec.counters["bytes_skipped"] == 10_001
    assert dec.last_error[0] == "oversize"


def test_sequence_gaps_and_repeats_are_counted_per_direction():
    def feats(seq):
        return encode_frame("ACK", seq, acked_type=3, acked_seq=0, value=0)
    stream = (feats(10) + encode_frame("STOP", 500) + feats(11) + feats(14) + feats(14)
              + encode_frame("STOP", 501) + feats(20000) + feats(5))
    packets, c = decode_all(stream)
    assert [p.seq for p in packets] == [10, 500, 11, 14, 14, 501, 20000, 5]
    # board->host: 10->11 ok; 11->14 a gap, 2 missing; 14->14 a repeat; 14->20000 a gap, 19985
    # missing; 20000->5 is 19995 back (more than half the u16 circle forward): a repeat/reset.
    # host->board: 500->501 ok.
    assert (c["seq_gaps"], c["seq_missing"], c["seq_repeats"]) == (2, 2 + 19985, 2)
    # the u16 wraps cleanly: 65534, 65535, 0, 1 has no gap
    _, c = decode_all(b"".join(feats(s) for s in (65534, 65535, 0, 1)))
    assert (c["seq_gaps"], c["seq_missing"], c["seq_repeats"]) == (0, 0, 0)


def test_mismatched_build_is_counted_loudly():
    # an ACK (code 0x81, seq 0, payload 3 0 0 0 0) from a build whose fingerprint differs by one
    frame = raw_frame(schema.TYPE_CODES["ACK"], 0, bytes([3, 0, 0, 0, 0]),
                      fingerprint=(schema.FINGERPRINT + 1) & 0xFF)
    packets, c = decode_all(frame + FRAMES[0])
    assert packets == [PACKETS[0]]
    assert c["fingerprint"] == 1
    dec = StreamDecoder()
    dec.feed(frame)
    assert dec.last_error[0] == "fingerprint" and "0x%02x" % schema.FINGERPRINT in dec.last_error[1]


# ---- round trips ---------------------------------------------------------------------------

u8 = st.integers(0, 0xFF)
u16 = st.integers(0, 0xFFFF)
u32 = st.integers(0, 0xFFFFFFFF)
i16 = st.integers(-0x8000, 0x7FFF)
i32 = st.integers(-0x80000000, 0x7FFFFFFF)
feature = st.fixed_dictionaries({
    "theta_cdeg": st.integers(0, 35999), "r_mm": u16, "g_q8": i16, "i_l_q8": i16, "i_r_q8": i16,
    "wc_ddeg": st.integers(0, 3600), "wm_ddeg": st.integers(-1800, 1800),
    "wsl_ddeg": st.integers(0, 3600), "wsr_ddeg": st.integers(0, 3600)})

FEATURE_KEYS = [sub.name for sub in schema.Feature.subcons]

BOARD_PACKETS = {
    "ACK": st.fixed_dictionaries({"acked_type": u8, "acked_seq": u16, "value": u16}),
    "NAK": st.fixed_dictionaries({"acked_type": u8, "acked_seq": u16, "code": u8}),
    "PROGRESS": st.fixed_dictionaries({"scan_id": u16, "phase": st.integers(0, 1), "done": u16,
                                       "total": u16}),
    "FEATURES": st.fixed_dictionaries({"scan_id": u16, "first": u16,
                                       "records": st.lists(feature, min_size=1, max_size=13)}),
    "SCAN_END": st.fixed_dictionaries({
        "scan_id": u16, "count": u16, "set_crc": u32, "proc_us": u32, "heap_peak": u32,
        "scan_ms": u32, "tof_limit_ms": u32, "lost_steps": i16, "pings_no_echo": u16,
        "pings": u16}),
    "RAW": st.fixed_dictionaries({"scan_id": u16, "kind": st.integers(0, 1), "first": u16,
                                  "samples": st.lists(u16, min_size=1, max_size=120)}),
    "ERROR": st.fixed_dictionaries({"code": u8, "scan_id": u16, "detail": i32}),
    "LOG": st.fixed_dictionaries({"level": st.integers(0, 3),
                                  "text": st.text(max_size=60)}),
    "POSE": st.fixed_dictionaries({"x_mm": i32, "y_mm": i32, "heading_cdeg": st.integers(0, 35999),
                                    "flags": st.integers(0, 1)}),
}


@pytest.mark.slow
@SETTINGS
@given(st.sampled_from(sorted(BOARD_PACKETS)).flatmap(
    lambda t: st.tuples(st.just(t), u16, BOARD_PACKETS[t])))
def test_firmware_sender_to_host_decoder_round_trip(case):
    ptype, seq, f = case
    out = io.BytesIO()
    tx = wire.Sender(wire.stream_writer(out))
    tx.seq = seq
    if ptype == "ACK":
        tx.ack(f["acked_type"], f["acked_seq"], f["value"])
    elif ptype == "NAK":
        tx.nak(f["acked_type"], f["acked_seq"], f["code"])
    elif ptype == "PROGRESS":
        tx.progress(f["scan_id"], f["phase"], f["done"], f["total"])
    elif ptype == "FEATURES":
        buf = bytearray(18 * len(f["records"]))
        for i, r in enumerate(f["records"]):
            wire.pack_feature_into(buf, 18 * i, tuple(r[k] for k in FEATURE_KEYS))
        tx.features(f["scan_id"], f["first"], buf, 0, len(f["records"]))
        f = dict(f, count=len(f["records"]))
    elif ptype == "SCAN_END":
        tx.scan_end(*(f[k] for k in ("scan_id", "count", "set_crc", "proc_us", "heap_peak",
                                     "scan_ms", "tof_limit_ms", "lost_steps", "pings_no_echo",
                                     "pings")))
    elif ptype == "RAW":
        tx.raw(f["scan_id"], f["kind"], f["first"], f["samples"], 0, len(f["samples"]))
        f = {"scan_id": f["scan_id"], "kind": f["kind"], "first": f["first"],
             "count": len(f["samples"]), "samples": f["samples"]}
    elif ptype == "ERROR":
        tx.error(f["code"], f["scan_id"], f["detail"])
    elif ptype == "LOG":
        tx.log(f["level"], f["text"])
    elif ptype == "POSE":
        tx.pose(f["x_mm"], f["y_mm"], f["heading_cdeg"], f["flags"])
    frame = out.getvalue()
    packet = decode_frame(frame)
    assert (packet.type, packet.seq, packet.fields) == (ptype, seq, f)
    # and the host encoder writes the same bytes
    assert encode_frame(ptype, seq, **f) == frame


COMMAND_PACKETS = {
    "INFO_REQ": st.just({}), "STOP": st.just({}), "REPL": st.just({}),
    "SCAN": st.fixed_dictionaries({"flags": st.just(0), "sonar_step_ddeg": st.integers(0, 3600),
                                   "edge_threshold_q8": u16, "lowpass_half_width": u8,
                                   "progress_every_ddeg": st.integers(0, 3600),
                                   "frame_records": st.integers(0, 13)}),
    "RESEND": st.fixed_dictionaries({"scan_id": u16, "first": st.integers(0, 1000),
                                     "frame_records": st.integers(0, 13),
                                     "copies": st.integers(0, 16), "flags": st.just(1),
                                     "bits": st.lists(u8, max_size=32)}).map(
        lambda f: dict(f, count=len(f["bits"]))),
    "RAW_REQ": st.fixed_dictionaries({"scan_id": u16, "kind": st.integers(0, 1),
                                      "first": st.integers(0, 3600),
                                      "count": st.integers(1, 3600)}),
    "POSE_REQ": st.fixed_dictionaries({"op": st.integers(0, 2), "x_mm": i32, "y_mm": i32,
                                        "heading_cdeg": st.integers(0, 35999)}),
}


@SETTINGS
@given(st.sampled_from(sorted(COMMAND_PACKETS)).flatmap(
    lambda t: st.tuples(st.just(t), u16, COMMAND_PACKETS[t])),
    st.binary(max_size=50))
def test_host_command_to_firmware_receiver_round_trip(case, garbage):
    ptype, seq, f = case
    frame = encode_frame(ptype, seq, **f)
    assert decode_frame(frame).fields == f
    rx = wire.Receiver()
    data = garbage + b"\x00" + frame
    used = 0
    events = []
    while used < len(data):
        used += rx.feed(data, used, len(data) - used)
        if rx.status >= 0:
            events.append((rx.status, rx.type, rx.seq, rx.command()))
    # the fixed fields (RESEND's bitmap stays in the receiver's buffer, after them)
    want = tuple(f[sub.name] for sub in schema.PAYLOADS[ptype].subcons if sub.name != "bits")
    assert events[-1] == (0, schema.TYPE_CODES[ptype], seq, (0, want))


def test_crc_of_decoded_frames_matches_zlib():
    for frame in FRAMES:
        raw = cobs.decode(frame[:-1])
        assert binascii.crc32(raw[:-4]) == int.from_bytes(raw[-4:], "little")


@pytest.mark.parametrize("chunk", [1, 2, 3, 255, 256, 257, 4096])
def test_fixed_chunk_sizes(chunk):
    data = b"".join(FRAMES) * 3
    got, counters = _feed_chunks(data, list(range(chunk, len(data), chunk)))
    assert got == PACKETS * 3
    assert counters["bytes_skipped"] == 0
