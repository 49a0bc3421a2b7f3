"""Write protocol/vectors/*.json: the golden frames both codecs are checked against.

    .venv/bin/python protocol/make_vectors.py          # rewrite the files
    .venv/bin/python protocol/make_vectors.py --check  # exit 1 if the files differ from this

Each vector is ``{"name", "frame_hex", "packet", "note"}`` (``packet`` = ``{"type", "seq",
"fields"}``); rejection cases carry ``"expect_error": "<reason>"`` (a reason of
``omnihoming.link.codec.REASONS``) and, where the board must answer it, ``"expect_nak"`` (the
NAK code ``firmware/wire.py`` gives). Every note spells out the frame: header bytes, payload, the
CRC-32 value and the COBS code bytes, so each byte of ``frame_hex`` can be re-derived by hand
(``binascii.crc32`` of the header+payload hex gives the CRC).
Once committed the files are the reference: a change to them is a protocol change.
"""

import binascii
import json
import struct
import sys
from pathlib import Path

from omnihoming.link import cobs
from omnihoming.link.codec import encode_body, frame_raw
from omnihoming.link.schema import FINGERPRINT, PROTO_VERSION, TYPE_CODES

VECTORS_DIR = Path(__file__).resolve().parent / "vectors"


def _codes(enc):
    """The COBS code bytes of an encoded frame: (offset, value) pairs."""
    out, i = [], 0
    while i < len(enc):
        out.append((i, enc[i]))
        i += enc[i]
    return out


def derive(body, frame):
    """A note spelling out header, payload, CRC and COBS of a frame built from ``body``."""
    crc = binascii.crc32(body)
    enc = frame[:-1]
    codes = ", ".join("%02x@%d" % (v, o) for o, v in _codes(enc))
    return ("header %s (version %d, fingerprint 0x%02x, type 0x%02x, seq %d LE); payload %d B %s; "
            "CRC-32(header+payload) = 0x%08x -> LE %s; decoded %d B; COBS code bytes "
            "(value@offset) %s; %d B + 00 delimiter"
            % (body[:5].hex(" "), body[0], body[1], body[2], struct.unpack_from("<H", body, 3)[0],
               len(body) - 5, body[5:].hex() or "(empty)", crc, struct.pack("<I", crc).hex(" "),
               len(body) + 4, codes, len(enc)))


def good(name, type_name, seq, fields, why=""):
    body = encode_body(type_name, seq, fields)
    frame = frame_raw(body)
    shown = dict(fields)
    if type_name == "FEATURES":
        shown = {"scan_id": fields["scan_id"], "first": fields["first"],
                 "count": len(fields["records"]), "records": fields["records"]}
    elif type_name == "RESEND":
        shown = {k: fields[k] for k in ("scan_id", "first", "frame_records", "copies", "flags")}
        shown.update(count=len(fields["bits"]), bits=fields["bits"])
    elif type_name == "RAW":
        shown = {"scan_id": fields["scan_id"], "kind": fields["kind"], "first": fields["first"],
                 "count": len(fields["samples"]), "samples": fields["samples"]}
    return {"name": name, "frame_hex": frame.hex(),
            "packet": {"type": type_name, "seq": seq, "fields": shown},
            "note": (why + " " if why else "") + derive(body, frame)}


def feature(theta_cdeg, r_mm, g_q8=0, i_l_q8=0, i_r_q8=0, wc_ddeg=0, wm_ddeg=0, wsl_ddeg=0,
            wsr_ddeg=0):
    return {"theta_cdeg": theta_cdeg, "r_mm": r_mm, "g_q8": g_q8, "i_l_q8": i_l_q8,
            "i_r_q8": i_r_q8, "wc_ddeg": wc_ddeg, "wm_ddeg": wm_ddeg, "wsl_ddeg": wsl_ddeg,
            "wsr_ddeg": wsr_ddeg}


def full_batch():
    """13 features spread round the circle, as a scan would send them (plausible values)."""
    recs = []
    for k in range(13):
        theta = k * 2769  # 27.69 deg apart
        recs.append(feature(theta, 500 + 731 * k, g_q8=(-1) ** k * (40 + 17 * k),
                            i_l_q8=-300 + 47 * k, i_r_q8=280 - 41 * k, wc_ddeg=120 + 9 * k,
                            wm_ddeg=-60 + 11 * k, wsl_ddeg=277, wsr_ddeg=277))
    return recs


def record_bytes(recs):
    return b"".join(struct.pack("<HHhhhHhHH", *r.values()) for r in recs)


def command_vectors():
    v = []
    v.append(good("info_req", "INFO_REQ", 0, {}, "The first thing a host sends."))
    v.append(good("scan_defaults", "SCAN", 1,
                  {"flags": 0, "sonar_step_ddeg": 0, "edge_threshold_q8": 0,
                   "lowpass_half_width": 0, "progress_every_ddeg": 0, "frame_records": 0},
                  "SCAN with every parameter 0 = board default."))
    v.append(good("scan_max_fields_seq_ffff", "SCAN", 0xFFFF,
                  {"flags": 0, "sonar_step_ddeg": 3600, "edge_threshold_q8": 0xFFFF,
                   "lowpass_half_width": 255, "progress_every_ddeg": 3600, "frame_records": 13},
                  "Upper bounds of every SCAN field; seq 65535 (the next frame is seq 0)."))
    v.append(good("scan_typical", "SCAN", 2,
                  {"flags": 0, "sonar_step_ddeg": 10, "edge_threshold_q8": 77,
                   "lowpass_half_width": 3, "progress_every_ddeg": 900, "frame_records": 0},
                  "Sonar every 1.0 deg, threshold 0.30 sigma/deg (77/256), PROGRESS every 90 deg."))
    v.append(good("stop", "STOP", 3, {}, "STOP: always ACKed, even mid-scan."))
    v.append(good("resend", "RESEND", 4, {"scan_id": 7, "first": 13, "frame_records": 0,
                                          "copies": 0, "flags": 1, "bits": [0xFF, 0xFF, 0x03]},
                  "Resend features 13..30 of scan 7 (bitmap ff ff 03: 18 bits from 13; frames of "
                  "up to 13 records, each once), then SCAN_END (flags bit 0)."))
    v.append(good("resend_sparse_small_frames", "RESEND", 9,
                  {"scan_id": 7, "first": 2, "frame_records": 1, "copies": 16, "flags": 0,
                   "bits": [0x05, 0x80]},
                  "Resend features 2, 4 and 17 of scan 7 (bitmap 05 80), one record per FEATURES "
                  "frame, each frame sent 16 times (a line that loses most frames); no SCAN_END."))
    v.append(good("resend_end_only", "RESEND", 10,
                  {"scan_id": 7, "first": 0, "frame_records": 0, "copies": 0, "flags": 1,
                   "bits": []},
                  "No bitmap, flags bit 0: just SCAN_END again (the probe after a lost end)."))
    v.append(good("scan_small_frames", "SCAN", 11,
                  {"flags": 0, "sonar_step_ddeg": 0, "edge_threshold_q8": 0,
                   "lowpass_half_width": 0, "progress_every_ddeg": 450, "frame_records": 2},
                  "SCAN asking for FEATURES frames of 2 records (a damaged line)."))
    v.append(good("raw_req_range", "RAW_REQ", 5,
                  {"scan_id": 7, "kind": 1, "first": 240, "count": 120},
                  "Range samples 240..359 of scan 7 (kind 1 = range)."))
    v.append(good("repl", "REPL", 6, {}, "ACK, then the port is MicroPython's REPL."))
    v.append(good("pose_get", "POSE_REQ", 7, {"op": 0, "x_mm": 0, "y_mm": 0, "heading_cdeg": 0},
                  "Read the pose."))
    v.append(good("pose_set_extremes", "POSE_REQ", 8,
                  {"op": 1, "x_mm": -2**31, "y_mm": 2**31 - 1, "heading_cdeg": 35999},
                  "i32 extremes: x = -2147483648 = 00 00 00 80 LE, y = 2147483647 = ff ff ff 7f; "
                  "heading 359.99 deg = 35999 = 9f 8c."))
    v.append(good("pose_move", "POSE_REQ", 9, {"op": 2, "x_mm": 2306, "y_mm": 2098, "heading_cdeg": 24400},
                  "Drive straight to (2306, 2098), heading 244.00 deg, stopping at an obstacle."))
    return v


def board_vectors():
    v = []
    v.append(good("info_virtual", "INFO", 0, {
        "proto_version": PROTO_VERSION, "fingerprint": FINGERPRINT, "fw_major": 0, "fw_minor": 1,
        "fw_patch": 0, "board_kind": 0, "motor_steps_per_rev": 3600 * 16,
        "samples_per_rev": 3600, "intensity_step_cdeg": 10, "range_step_cdeg": 100,
        "sonar_max_mm": 10000, "max_features": 1000, "max_frame": 256, "status": 2,
        "last_scan_id": 7, "board_id": 0x2A5F01C3},
        "Virtual board: 57600 microsteps/rev, 0.1 deg intensity / 1 deg range steps, 10 m sonar, "
        "status bit1 = has a last scan (7), board id 0x2a5f01c3."))
    v.append(good("ack_scan", "ACK", 1, {"acked_type": 0x02, "acked_seq": 2, "value": 8},
                  "ACK of SCAN seq 2: the new scan id is 8."))
    v.append(good("ack_stop", "ACK", 2, {"acked_type": 0x03, "acked_seq": 3, "value": 0},
                  "ACK of STOP (value 0)."))
    v.append(good("nak_bad_field", "NAK", 3, {"acked_type": 0x02, "acked_seq": 9, "code": 2},
                  "NAK BAD_FIELD of a SCAN."))
    v.append(good("nak_bad_fingerprint", "NAK", 4,
                  {"acked_type": 0x01, "acked_seq": 0, "code": 8},
                  "NAK BAD_FINGERPRINT: a host built from another schema."))
    v.append(good("progress", "PROGRESS", 5, {"scan_id": 8, "phase": 0, "done": 900,
                                              "total": 3600}, "A quarter turn done."))
    v.append(good("features_theta0_no_echo", "FEATURES", 6,
                  {"scan_id": 8, "first": 0, "records": [feature(0, 0, g_q8=256, wc_ddeg=0,
                                                                  wsl_ddeg=3600, wsr_ddeg=3600)]},
                  "Boundary: theta = 0 and r = 0 (no echo), the only edge (gaps 360 deg)."))
    v.append(good("features_theta_max_r_max", "FEATURES", 7,
                  {"scan_id": 8, "first": 1, "records": [
                      feature(35999, 10000, g_q8=-32768, i_l_q8=32767, i_r_q8=-32768,
                              wc_ddeg=3600, wm_ddeg=-1800, wsl_ddeg=0, wsr_ddeg=3600),
                      feature(35999, 10000, g_q8=32767, i_l_q8=-32768, i_r_q8=32767,
                              wc_ddeg=3600, wm_ddeg=1800, wsl_ddeg=3600, wsr_ddeg=0)]},
                  "Boundary: theta = 359.99 deg (35999 = 9f 8c), r = 10000 mm (10 27), i16 and "
                  "width extremes."))
    batch = full_batch()
    v.append(good("features_full_batch", "FEATURES", 8,
                  {"scan_id": 8, "first": 13, "records": batch},
                  "A full batch: 13 records, payload 5 + 13*18 = 239 B."))
    set_crc = binascii.crc32(record_bytes(batch))
    v.append(good("scan_end", "SCAN_END", 9, {
        "scan_id": 8, "count": 13, "set_crc": set_crc, "proc_us": 41250, "heap_peak": 18432,
        "scan_ms": 36000, "tof_limit_ms": 21000, "lost_steps": -1, "pings_no_echo": 12,
        "pings": 360},
        "set_crc = CRC-32 of the 13 records of features_full_batch in index order "
        "(0x%08x); lost_steps -1 = ff ff." % set_crc))
    v.append(good("raw_intensity", "RAW", 10,
                  {"scan_id": 8, "kind": 0, "first": 3480,
                   "samples": [(2048 + 37 * k) % 4096 for k in range(120)]},
                  "The last 120 intensity samples (3480..3599), 12-bit counts."))
    v.append(good("raw_range_short", "RAW", 11,
                  {"scan_id": 8, "kind": 1, "first": 0, "samples": [3417, 0, 10000]},
                  "Three range samples, the middle one no echo."))
    # A 254-byte COBS run: 255 decoded bytes without a zero. The 120 samples are 0x0101.., the
    # head fields are chosen with no zero byte, and the seq is the first >= 0x0101 whose CRC
    # bytes are non-zero too. Encoded: ff + 254 bytes, 02 + 1 byte = 257 B.
    samples = [0x0101 + 0x0101 * (k % 200) for k in range(120)]
    fields = {"scan_id": 0x0101, "kind": 1, "first": 0x0101, "samples": samples}
    seq = 0x0101
    while True:
        body = encode_body("RAW", seq, fields)
        raw = body + struct.pack("<I", binascii.crc32(body))
        if 0 not in raw:
            break
        seq += 1
    v.append(good("raw_cobs_254_run", "RAW", seq, fields,
                  "No zero byte in all 255 decoded bytes: COBS emits a full 0xff block of 254 "
                  "data bytes, then 02 + the last byte; 257 B encoded (no valid frame is longer: the largest payload, RAW with 120 samples, is 246 B)."))
    v.append(good("error_lost_steps", "ERROR", 12, {"code": 3, "scan_id": 8, "detail": -3},
                  "LOST_STEPS, detail -3 steps (fd ff ff ff)."))
    v.append(good("log_ascii", "LOG", 13, {"level": 1, "text": "scan 8: 13 features"},
                  "INFO-level log line."))
    v.append(good("log_utf8", "LOG", 14, {"level": 2, "text": "\u03b8 = 359.99\u00b0"},
                  "UTF-8 text: theta = ce b8, degree sign = c2 b0."))
    v.append(good("log_max_text", "LOG", 15, {"level": 3, "text": "x" * 240},
                  "The longest LOG: 240 bytes of text, payload 241 B."))
    v.append(good("pose", "POSE", 16, {"x_mm": 670, "y_mm": -1234, "heading_cdeg": 9000, "flags": 0},
                  "Virtual robot pose, heading 90.00 deg."))
    v.append(good("pose_blocked", "POSE", 17, {"x_mm": 3050, "y_mm": 2700, "heading_cdeg": 0, "flags": 1},
                  "The set was refused or the move stopped at an obstacle (flags bit 0)."))
    return v


def bad(name, frame, reason, note, nak=None, packet=None):
    out = {"name": name, "frame_hex": bytes(frame).hex(), "expect_error": reason, "note": note}
    if nak is not None:
        out["expect_nak"] = nak
    if packet is not None:
        out["packet"] = packet
    return out


def reject_vectors():
    v = []
    scan = encode_body("SCAN", 2, {"flags": 0, "sonar_step_ddeg": 10, "edge_threshold_q8": 77,
                                   "lowpass_half_width": 3, "progress_every_ddeg": 900,
                                   "frame_records": 0})
    good_scan = frame_raw(scan)
    # bad CRC: the SCAN frame with its sonar_step byte changed 0a -> 0b, CRC kept; re-COBSed so
    # only the CRC can tell.
    damaged = bytearray(scan + struct.pack("<I", binascii.crc32(scan)))
    damaged[6] ^= 0x01
    v.append(bad("bad_crc_payload_bit", cobs.encode(bytes(damaged)) + b"\x00", "crc",
                 "scan_typical with payload byte 1 (sonar_step_ddeg low byte) 0a -> 0b and the "
                 "original CRC: valid COBS, CRC mismatch."))
    flipped = bytearray(good_scan)
    flipped[-2] ^= 0x80
    v.append(bad("bad_crc_bit_flip_on_wire", flipped, "crc",
                 "scan_typical with bit 7 of the last encoded byte (a CRC byte) flipped on the wire."))
    # cut inside a COBS block: 2 bytes before the end of the first block longer than 3 bytes
    enc = good_scan[:-1]
    start = next(o for o, code in _codes(enc) if code > 3)
    cut = start + enc[start] - 2
    v.append(bad("truncated_mid_block", enc[:cut] + b"\x00", "truncated",
                 "scan_typical cut after %d encoded bytes, inside the block whose code %02x@%d "
                 "promises %d data bytes: the delimiter comes early." % (cut, enc[start], start,
                                                                         enc[start] - 1)))
    # cut exactly at a COBS block boundary: valid COBS, decodes short -> CRC fails
    enc = good_scan[:-1]
    first_code = enc[0]
    v.append(bad("truncated_at_block_boundary", enc[:first_code] + b"\x00", "runt",
                 "scan_typical cut right after its first COBS block (%d B): decodes to %d bytes, "
                 "fewer than header + CRC." % (first_code, first_code - 1)))
    v.append(bad("runt_three_bytes", cobs.encode(b"\x01\xb2\x03") + b"\x00", "runt",
                 "3 decoded bytes (04 01 b2 03 00): less than a 5-byte header + 4-byte CRC."))
    v.append(bad("oversize_encoded", b"\x01" * 300 + b"\x00", "oversize",
                 "300 bytes before a delimiter: more than the 258 an encoded frame can have."))
    big = encode_body("LOG", 1, {"level": 1, "text": "y" * 240}) + b"yyyyyyy"
    v.append(bad("oversize_decoded_257", frame_raw(big), "oversize",
                 "a CRC-valid LOG of 257 B decoded (240+7 text bytes): over MAX_FRAME = 256."))
    v.append(bad("wrong_version", frame_raw(encode_body("STOP", 3, {}, version=2)), "version",
                 "STOP with version byte 02, valid CRC: refused; the board NAKs BAD_VERSION (7).",
                 nak=7))
    wrong_fp = (FINGERPRINT + 1) & 0xFF
    v.append(bad("wrong_fingerprint", frame_raw(encode_body("STOP", 3, {}, fingerprint=wrong_fp)),
                 "fingerprint", "STOP with fingerprint 0x%02x (ours is 0x%02x), valid CRC: the "
                 "board NAKs BAD_FINGERPRINT (8)." % (wrong_fp, FINGERPRINT), nak=8))
    unknown = bytes([PROTO_VERSION, FINGERPRINT, 0x7F, 4, 0])
    v.append(bad("unknown_type", frame_raw(unknown), "unknown_type",
                 "type 0x7f (host->board range, undefined), valid CRC: NAK UNKNOWN_TYPE (3).",
                 nak=3))
    stop_body = bytes([PROTO_VERSION, FINGERPRINT, TYPE_CODES["STOP"], 3, 0])
    v.append(bad("stop_with_payload", frame_raw(stop_body + b"\x00"), "length",
                 "STOP with a 1-byte payload (00): NAK BAD_LENGTH (1).", nak=1))
    v.append(bad("scan_short", frame_raw(scan[:-1]), "length",
                 "scan_typical without its last payload byte (8 of 9): NAK BAD_LENGTH (1).", nak=1))
    v.append(bad("scan_flags_reserved", frame_raw(scan[:5] + b"\x01" + scan[6:]), "range",
                 "scan_typical with flags = 1 (reserved, must be 0): NAK BAD_FIELD (2).", nak=2))
    v.append(bad("scan_sonar_step_3601", frame_raw(scan[:6] + struct.pack("<H", 3601) + scan[8:]),
                 "range", "sonar_step_ddeg = 3601 (11 0e), above 3600: NAK BAD_FIELD (2).", nak=2))
    resend = encode_body("RESEND", 4, {"scan_id": 7, "first": 0, "bits": [1]})
    # head: scan_id 07 00, first 00 00, frame_records, copies, flags, count (payload bytes 4..7)
    v.append(bad("resend_asks_nothing", frame_raw(resend[:5 + 7] + b"\x00"), "range",
                 "RESEND with count 0 and flags 0 (no bitmap, no SCAN_END): NAK BAD_FIELD (2).",
                 nak=2))
    v.append(bad("resend_frame_records_14", frame_raw(resend[:5 + 4] + b"\x0e" + resend[5 + 5:]),
                 "range", "RESEND frame_records = 14, above 13: NAK BAD_FIELD (2).", nak=2))
    v.append(bad("resend_copies_17", frame_raw(resend[:5 + 5] + b"\x11" + resend[5 + 6:]),
                 "range", "RESEND copies = 17, above 16: NAK BAD_FIELD (2).", nak=2))
    v.append(bad("resend_count_past_bitmap", frame_raw(resend[:5 + 7] + b"\x02" + resend[5 + 8:]),
                 "length", "RESEND count 2 with a 1-byte bitmap: NAK BAD_LENGTH (1).", nak=1))
    feat = encode_body("FEATURES", 6, {"scan_id": 8, "first": 0, "records": [feature(0, 0)]})
    theta36000 = feat[:10] + struct.pack("<H", 36000) + feat[12:]
    v.append(bad("feature_theta_36000", frame_raw(theta36000), "range",
                 "a FEATURES record with theta_cdeg = 36000 (a0 8c): 360 deg is out of range."))
    count2 = feat[:9] + b"\x02" + feat[10:]
    v.append(bad("features_count_mismatch", frame_raw(count2), "length",
                 "FEATURES saying count 2 with one record: payload 23 B, count 2 needs 41."))
    count0 = feat[:9] + b"\x00"
    v.append(bad("features_count_zero", frame_raw(count0), "range",
                 "FEATURES with count 0 and no records: count must be 1..13."))
    v.append(bad("log_bad_utf8", frame_raw(bytes([PROTO_VERSION, FINGERPRINT, 0x88, 1, 0, 1,
                                                  0xff, 0xfe])), "range",
                 "LOG whose text ff fe is not UTF-8."))
    v.append(bad("garbage_only", b"\x13\x37\x00", "truncated",
                 "2 garbage bytes: code 13 promises 18 more bytes -> truncated block."))
    return v


FILES = {"commands.json": command_vectors, "board.json": board_vectors,
         "reject.json": reject_vectors}


def render():
    return {name: json.dumps(fn(), indent=1, ensure_ascii=False) + "\n"
            for name, fn in FILES.items()}


def main(argv):
    texts = render()
    if "--check" in argv:
        stale = [n for n, t in texts.items()
                 if not (VECTORS_DIR / n).exists() or (VECTORS_DIR / n).read_text() != t]
        if stale:
            print("vectors differ from make_vectors.py: %s" % ", ".join(stale))
            return 1
        return 0
    VECTORS_DIR.mkdir(exist_ok=True)
    for name, text in texts.items():
        (VECTORS_DIR / name).write_text(text)
        print("wrote %s (%d vectors)" % (VECTORS_DIR / name, len(json.loads(text))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
