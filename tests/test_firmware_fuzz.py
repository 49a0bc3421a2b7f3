"""The board under hostile input (tools/fuzz_board.py): a bounded campaign against the real
firmware on the unix port, the oracle's predictions, and proof that the checks can fail."""

import importlib.util
import json
import os
import struct
import subprocess
import sys

import pytest

from conftest import REPO

from omnihoming.link import Packet, encode_frame
from omnihoming.link.codec import raw_frame
from omnihoming.link.ports import first_contact
from omnihoming.link.schema import FINGERPRINT, PROTO_VERSION
from omnihoming.rig.virtual import VirtualBoard
from omnihoming.fw import wire


@pytest.fixture(scope="module")
def fb():
    spec = importlib.util.spec_from_file_location("fuzz_board", REPO / "tools" / "fuzz_board.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_bounded_campaign_leaves_the_board_alive_and_answering(tmp_path):
    # 1500 hostile writes, seed 1, on pipes: a few seconds
    proc = subprocess.run([sys.executable, str(REPO / "tools" / "fuzz_board.py"), "--inputs",
                           "1500", "--seed", "1", "--json"], capture_output=True, text=True,
                          timeout=240)
    report = json.loads(proc.stdout)
    assert proc.returncode == 0, report
    assert report["ok"] and report["violation"] is None
    assert report["inputs"] == 1500
    assert report["exit"] == 1  # service.EXIT_EOF: still serving when its stdin closed
    assert report["answers"] == report["frames_delivered"] > 1500  # floods deliver many
    assert report["naks"] > 0 and report["last_answer"] == "INFO"
    assert set(report["kinds"]) == {"random", "flipped", "truncated", "oversize",
                                    "oversize_decoded", "mutated", "flood", "glued",
                                    "during_scan"}
    assert report["board_packets"]["ERROR"] >= 1  # scans ran (and were stopped by the noise)


def test_oracle_predicts_the_naks_of_protocol_md(fb):
    stream = b"".join([
        raw_frame(0x01, 1, version=2),  # NAK 7 BAD_VERSION
        raw_frame(0x01, 2, fingerprint=FINGERPRINT ^ 1),  # NAK 8 BAD_FINGERPRINT
        raw_frame(0x7E, 3),  # NAK 3 UNKNOWN_TYPE
        raw_frame(0x01, 4, b"\x00"),  # NAK 1 BAD_LENGTH
        raw_frame(0x05, 5, struct.pack("<HBHH", 1, 2, 0, 1)),  # RAW_REQ kind 2: NAK 2 BAD_FIELD
        encode_frame("STOP", 6),  # valid: 0
        bytearray(encode_frame("STOP", 7))[:-3] + b"\x00",  # truncated: never delivered
    ])
    assert fb.expected_answers(bytes(stream)) == [(1, 1, 7), (1, 2, 8), (0x7E, 3, 3), (1, 4, 1),
                                                  (5, 5, 2), (3, 6, 0)]


@pytest.mark.slow
def test_generator_never_sends_an_intact_repl_or_pose_set(fb):
    gen = fb.Generator(3)
    stream = b"".join(gen.one() for _ in range(3000))
    delivered = fb.expected_answers(stream)
    assert len(delivered) > 3000
    assert not [d for d in delivered if d[0] == 0x06 and d[2] == 0]
    rx_pose_sets = []

    rx = wire.Receiver()
    used = 0
    while used < len(stream):
        used += rx.feed(stream, used, len(stream) - used)
        if rx.status == 0 and rx.type == 0x07:
            code, fields = rx.command()
            if code == 0 and fields[0] in (1, 2):  # set or move
                rx_pose_sets.append(rx.seq)
    assert rx_pose_sets == []


def _ack(ptype, seq):
    return Packet("ACK", 0, {"acked_type": ptype, "acked_seq": seq, "value": 0})


def _nak(ptype, seq, code):
    return Packet("NAK", 0, {"acked_type": ptype, "acked_seq": seq, "code": code})


def test_checker_accepts_the_right_answers(fb):
    expect = [(3, 1, 0), (1, 2, 7), (1, 3, 0)]
    answers = [_ack(3, 1), _nak(1, 2, 7), Packet("INFO", 0, {"status": 0})]
    assert fb.check_batch(expect, answers, False) is None


@pytest.mark.parametrize("answers,words", [
    ([_ack(3, 1), _ack(1, 2), Packet("INFO", 0, {"status": 0})], "expected NAK 7"),
    ([_ack(3, 1), Packet("INFO", 0, {"status": 0})], "expected NAK 7"),
    ([_nak(1, 2, 7), Packet("INFO", 0, {"status": 0})], "got no answer"),
    ([_ack(3, 1), _nak(1, 2, 7), _ack(9, 9), Packet("INFO", 0, {"status": 0})], "never sent"),
    ([_ack(3, 1), _nak(1, 2, 7)], "0 INFO answers"),
    ([_ack(3, 1), _nak(1, 2, 4), Packet("INFO", 0, {"status": 0})], "BUSY"),
])
def test_checker_catches_wrong_missing_and_extra_answers(fb, answers, words):
    expect = [(3, 1, 0), (1, 2, 7), (1, 3, 0)]
    why = fb.check_batch(expect, answers, False)
    assert why is not None and words in why


@pytest.mark.slow
def test_hostile_writes_into_a_virtual_boards_port_leave_it_answering_info(fb):
    # the board campaign's setting in small: hostile writes into the device of `homing board` (its
    # pty relay in front of the unix port), then INFO over the same port

    with VirtualBoard() as board:
        first_contact(board.device).close()
        # an earlier opener's requests answered after it let go (first_contact asks again while a
        # slow board boots): their INFO and ACK arrive once the campaign has the port, and INFO
        # names no request; counted by arrival they were taken for batch 1's (and its last answer
        # for batch 2's: "8 INFO answers for 7 INFO_REQ" under load)
        fd = os.open(board.device, os.O_RDWR | os.O_NOCTTY)
        os.write(fd, encode_frame("INFO_REQ", 1) + encode_frame("INFO_REQ", 2)
                 + encode_frame("STOP", 3))
        os.close(fd)
        report = fb.campaign(300, seed=5, batch=50, port=board.device)
        dev = first_contact(board.device)
        try:
            assert dev.info["proto_version"] == PROTO_VERSION
        finally:
            dev.close()
        assert board.restarts == 0  # the firmware process never died
    assert report["ok"], report["violation"]
    assert report["inputs"] == 300 and report["last_answer"] == "INFO"


@pytest.mark.slow
def test_a_scan_the_detector_cannot_run_is_refused_not_failed(fb):
    # found by the campaign (seed 1): half width 232 passed the codec (u8) and scanner.check, was
    # ACKed and then failed in the detector (ERROR INTERNAL); the board must refuse it with a NAK
    stream = encode_frame("SCAN", 1, flags=0, sonar_step_ddeg=0, edge_threshold_q8=0,
                          lowpass_half_width=232, progress_every_ddeg=0) + encode_frame("INFO_REQ", 2)
    proc = fb.ServiceProcess()
    reader = fb.Reader(proc)
    reader.start()
    try:
        proc.write(stream)
        import time

        deadline = time.monotonic() + 30
        while not any(p.type == "INFO" for p in reader.answers()) and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        reader.done = True
        proc.close()
        reader.join(timeout=2)
    types = [p.type for p in reader.packets]
    assert "ERROR" not in types
    assert [(p.type, p.fields.get("code")) for p in reader.answers()][:1] == [("NAK", 2)]
