"""The host codec (construct schema, derived parsers, COBS) against protocol/vectors/*.json."""

import binascii
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import REPO, good_vectors, load_vectors

from omnihoming.errors import BadInput
from omnihoming.link import FrameError, Packet, cobs, decode_frame, encode_frame, schema
from omnihoming.link.codec import PARSERS, encode_packet


GOOD = good_vectors()
REJECT = load_vectors("reject")


def test_vectors_cover_every_packet_type():
    assert {v["packet"]["type"] for v in GOOD} == set(schema.TYPE_CODES)
    assert {v["expect_error"] for v in REJECT} >= {"crc", "truncated", "oversize", "version",
                                                   "fingerprint"}


@pytest.mark.slow
def test_vector_files_are_what_make_vectors_writes():
    proc = subprocess.run([sys.executable, str(REPO / "protocol" / "make_vectors.py"), "--check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.parametrize("vec", GOOD, ids=[v["name"] for v in GOOD])
def test_decode_good_vector(vec):
    frame = bytes.fromhex(vec["frame_hex"])
    assert frame.endswith(b"\x00") and frame.count(0) == 1  # one delimiter, COBS removed the rest
    packet = decode_frame(frame)
    assert packet.to_json() == vec["packet"]
    assert packet.size == len(frame)


@pytest.mark.parametrize("vec", GOOD, ids=[v["name"] for v in GOOD])
def test_encode_good_vector(vec):
    p = vec["packet"]
    assert encode_frame(p["type"], p["seq"], **p["fields"]).hex() == vec["frame_hex"]
    assert encode_packet(Packet(p["type"], p["seq"], p["fields"])).hex() == vec["frame_hex"]


@pytest.mark.parametrize("vec", GOOD, ids=[v["name"] for v in GOOD])
def test_payload_parser_is_exact_and_checksum_frame_verifies(vec):
    # the payload parser (construct's compiled one) takes exactly the payload: one byte more or
    # one fewer is a length error; the full Frame construct (RawCopy + Checksum) verifies the CRC
    raw = cobs.decode(bytes.fromhex(vec["frame_hex"])[:-1])
    name = vec["packet"]["type"]
    payload = raw[schema.HEADER_SIZE:-schema.CRC_SIZE]
    assert PARSERS[name](payload) == vec["packet"]["fields"]
    if name != "LOG":  # LOG's text is the rest of the payload, whatever its length
        for wrong in ((payload + b"\x00", payload[:-1]) if payload else (b"\x00",)):
            with pytest.raises(FrameError) as err:
                PARSERS[name](wrong)
            assert err.value.reason == "length"
    parsed = schema.Frame.parse(raw, frame_len=len(raw))
    assert parsed.crc == binascii.crc32(raw[:-4])
    assert str(parsed.body.value.header.type) == name


@pytest.mark.parametrize("vec", REJECT, ids=[v["name"] for v in REJECT])
def test_reject_vector(vec):
    with pytest.raises(FrameError) as info:
        decode_frame(bytes.fromhex(vec["frame_hex"]))
    assert info.value.reason == vec["expect_error"]


def test_stop_frame_by_hand():
    # STOP, seq 3: header 01 <fp> 03 03 00, no payload. CRC-32 LE follows. COBS: the only zero is
    # seq's high byte at offset 4 -> first block code 05 (4 data bytes), then the rest.
    fp = schema.FINGERPRINT
    body = bytes([0x01, fp, 0x03, 0x03, 0x00])
    crc = binascii.crc32(body).to_bytes(4, "little")
    assert 0 not in crc  # true for this CRC; otherwise the block split below would differ
    want = bytes([0x05, 0x01, fp, 0x03, 0x03, 0x05]) + crc + b"\x00"
    assert encode_frame("STOP", 3) == want


def test_cobs_pinned_forms():
    # Wikipedia's COBS examples 1-2, 4-5 and the 254/255-run edges (docs/ENGINEERING-NOTES.md, "Framing").
    assert cobs.encode(b"\x00") == b"\x01\x01"
    assert cobs.encode(b"\x00\x00") == b"\x01\x01\x01"
    assert cobs.encode(bytes(range(1, 255))) == b"\xff" + bytes(range(1, 255))
    assert cobs.encode(bytes(range(0, 255))) == b"\x01\xff" + bytes(range(1, 255))
    assert cobs.encode(bytes(range(1, 256))) == b"\xff" + bytes(range(1, 255)) + b"\x02\xff"
    # the other common form of a final full block (trailing 01) decodes the same
    assert cobs.decode(b"\xff" + bytes(range(1, 255)) + b"\x01") == bytes(range(1, 255))
    with pytest.raises(cobs.CobsError):
        cobs.decode(b"\x05\x01\x02")


def test_encode_frame_refuses_bad_fields():
    with pytest.raises(BadInput, match="sonar_step_ddeg"):
        encode_frame("SCAN", 0, flags=0, sonar_step_ddeg=3601, edge_threshold_q8=0,
                     lowpass_half_width=0, progress_every_ddeg=0)
    with pytest.raises(BadInput, match="needs field"):
        encode_frame("RAW_REQ", 0, scan_id=1, first=0)
    with pytest.raises(BadInput, match="unknown packet type"):
        encode_frame("FLY", 0)
    with pytest.raises(BadInput):
        encode_frame("POSE_REQ", 0, op=1, x_mm=2**31, y_mm=0, heading_cdeg=0)  # beyond i32


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=700))
def test_cobs_round_trip_and_both_decoders_agree(data):
    enc = cobs.encode(data)
    assert 0 not in enc
    assert len(enc) <= len(data) + len(data) // 254 + 1  # overhead bound (one code per block)
    assert cobs.decode(enc) == data
    assert cobs._decode_blocks(enc) == data
