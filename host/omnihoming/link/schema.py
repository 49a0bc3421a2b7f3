"""The host-side definition of the link's byte layout, in ``construct`` (spec: protocol/PROTOCOL.md).

This module is the one description of the wire format. The board's ``firmware/wire.py`` implements
the same layout with literal ``struct`` formats, checked against this module (``struct_format``,
``FINGERPRINT``, the codes) by tests/test_firmware_wire.py; both codecs are checked against
``protocol/vectors/``.

A frame on the wire::

    +------------------------------------------------------------+------+
    | COBS( header 5 B | payload 0..247 B | CRC-32 LE 4 B )       | 0x00 |
    +------------------------------------------------------------+------+
      decoded frame (header + payload + CRC) <= 256 B; encoded <= 258 B + delimiter

    header:  offset 0  version      u8   protocol version (1)
                    1  fingerprint  u8   low byte of CRC-32(schema_text())
                    2  type         u8   packet type: 0x01-0x7F host->board, 0x80-0xFF board->host
                    3  seq          u16  per sender, +1 per frame, wraps
    CRC-32:  binascii.crc32 over header + payload, stored little-endian after the payload

    feature record (18 B): theta_cdeg u16 | r_mm u16 | g_q8 i16 | i_l_q8 i16 | i_r_q8 i16 |
                           wc_ddeg u16 | wm_ddeg i16 | wsl_ddeg u16 | wsr_ddeg u16

``Body`` is header + payload (a ``Switch`` on the type over ``PAYLOADS``), ``Frame`` adds the
checksum (``Checksum`` over ``RawCopy``). Decoding never trusts construct with damaged bytes: the
stream decoder checks COBS and CRC first, then parses the clean body with the compiled parser.

``FINGERPRINT`` is derived here from these construct definitions by a canonical text
(``schema_text()``); the board carries the byte as a literal, checked against it, and every vector
pins it.
"""

import binascii
import enum

import construct as c

PROTO_VERSION = 1
MAX_FRAME = 256
HEADER_SIZE = 5
CRC_SIZE = 4
MAX_PAYLOAD = MAX_FRAME - HEADER_SIZE - CRC_SIZE  # 247
MAX_ENCODED = 258  # + 1 delimiter
FEATURE_SIZE = 18
FEATURES_PER_FRAME = 13
RAW_PER_FRAME = 120
MAX_LOG_TEXT = 240
MAX_RESEND_BITS = 32  # RESEND bitmap bytes: 256 features per request
MAX_COPIES = 16  # RESEND: each answer frame at most this often
RESEND_END = 1  # RESEND flags bit 0: SCAN_END after the records

PacketType = c.Enum(
    c.Int8ul,
    INFO_REQ=0x01, SCAN=0x02, STOP=0x03, RESEND=0x04, RAW_REQ=0x05, REPL=0x06, POSE_REQ=0x07,
    INFO=0x80, ACK=0x81, NAK=0x82, PROGRESS=0x83, FEATURES=0x84, SCAN_END=0x85, RAW=0x86,
    ERROR=0x87, LOG=0x88, POSE=0x89,
)
TYPE_CODES = dict(PacketType.encmapping)  # name -> code
TYPE_NAMES = {code: name for name, code in TYPE_CODES.items()}  # code -> name
COMMAND_TYPES = frozenset(name for name, code in TYPE_CODES.items() if code < 0x80)



class Nak(enum.IntEnum):
    """NAK ``code``: why the board refused a command."""

    BAD_LENGTH = 1
    BAD_FIELD = 2
    UNKNOWN_TYPE = 3
    BUSY = 4
    NO_SUCH_SCAN = 5
    NOT_SUPPORTED = 6
    BAD_VERSION = 7
    BAD_FINGERPRINT = 8


class Error(enum.IntEnum):
    """ERROR ``code``: why a scan failed."""

    SONAR_TIMEOUT = 1
    INDEX_NOT_FOUND = 2
    LOST_STEPS = 3
    STOPPED = 4
    INTERNAL = 5


class BoardKind(enum.IntEnum):
    """INFO ``board_kind`` (the host refuses no kind: a new one is reported as unknown)."""

    VIRTUAL = 0
    RP2040 = 1


class Status(enum.IntFlag):
    """INFO ``status`` bits."""

    SCANNING = 1
    HAS_SCAN = 2


NAK_CODES = {m.value: m.name for m in Nak}  # code -> name
ERROR_CODES = {m.value: m.name for m in Error}
BOARD_KINDS = {m.value: m.name.lower() for m in BoardKind}  # 0 "virtual", 1 "rp2040"

Header = c.Struct(
    "version" / c.Int8ul,
    "fingerprint" / c.Int8ul,
    "type" / PacketType,
    "seq" / c.Int16ul,
)

Feature = c.Struct(
    "theta_cdeg" / c.Int16ul,  # 0.01 deg, 0..35999
    "r_mm" / c.Int16ul,  # mm, 0 = no echo
    "g_q8" / c.Int16sl,  # gradient, Q8 sigma per degree
    "i_l_q8" / c.Int16sl,  # mean normalised intensity left of the edge, Q8 sigma
    "i_r_q8" / c.Int16sl,  # ... right of the edge
    "wc_ddeg" / c.Int16ul,  # 0.1 deg, width of the constant-range region, 0..3600
    "wm_ddeg" / c.Int16sl,  # 0.1 deg, theta minus that region's centre, -1800..1800
    "wsl_ddeg" / c.Int16ul,  # 0.1 deg, gap to the previous edge, 0..3600
    "wsr_ddeg" / c.Int16ul,  # 0.1 deg, gap to the next edge, 0..3600
)

Empty = c.Struct()

PAYLOADS = {
    "INFO_REQ": Empty,
    "SCAN": c.Struct(
        "flags" / c.Int8ul,
        "sonar_step_ddeg" / c.Int16ul,
        "edge_threshold_q8" / c.Int16ul,
        "lowpass_half_width" / c.Int8ul,
        "progress_every_ddeg" / c.Int16ul,
        "frame_records" / c.Default(c.Int8ul, 0),  # records per FEATURES frame, 0 = 13
    ),
    "STOP": Empty,
    # bit j of bits[b] (LSB first) asks for feature first + 8b + j; each answer frame is sent
    # `copies` times (0 = once); flags bit 0 asks for SCAN_END after the records
    "RESEND": c.Struct(
        "scan_id" / c.Int16ul,
        "first" / c.Int16ul,
        "frame_records" / c.Default(c.Int8ul, 0),
        "copies" / c.Default(c.Int8ul, 0),
        "flags" / c.Default(c.Int8ul, 0),
        "count" / c.Rebuild(c.Int8ul, c.len_(c.this.bits)),
        "bits" / c.Array(c.this.count, c.Int8ul),
    ),
    "RAW_REQ": c.Struct("scan_id" / c.Int16ul, "kind" / c.Int8ul, "first" / c.Int16ul,
                        "count" / c.Int16ul),
    "REPL": Empty,
    "POSE_REQ": c.Struct("op" / c.Int8ul, "x_mm" / c.Int32sl, "y_mm" / c.Int32sl,
                         "heading_cdeg" / c.Int16ul),
    "INFO": c.Struct(
        "proto_version" / c.Int8ul,
        "fingerprint" / c.Int8ul,
        "fw_major" / c.Int8ul,
        "fw_minor" / c.Int8ul,
        "fw_patch" / c.Int8ul,
        "board_kind" / c.Int8ul,
        "motor_steps_per_rev" / c.Int32ul,
        "samples_per_rev" / c.Int16ul,
        "intensity_step_cdeg" / c.Int16ul,
        "range_step_cdeg" / c.Int16ul,
        "sonar_max_mm" / c.Int16ul,
        "max_features" / c.Int16ul,
        "max_frame" / c.Int16ul,
        "status" / c.Int8ul,
        "last_scan_id" / c.Int16ul,
        "board_id" / c.Int32ul,
    ),
    "ACK": c.Struct("acked_type" / c.Int8ul, "acked_seq" / c.Int16ul, "value" / c.Int16ul),
    "NAK": c.Struct("acked_type" / c.Int8ul, "acked_seq" / c.Int16ul, "code" / c.Int8ul),
    "PROGRESS": c.Struct("scan_id" / c.Int16ul, "phase" / c.Int8ul, "done" / c.Int16ul,
                         "total" / c.Int16ul),
    "FEATURES": c.Struct(
        "scan_id" / c.Int16ul,
        "first" / c.Int16ul,
        "count" / c.Rebuild(c.Int8ul, c.len_(c.this.records)),
        "records" / c.Array(c.this.count, Feature),
    ),
    "SCAN_END": c.Struct(
        "scan_id" / c.Int16ul,
        "count" / c.Int16ul,
        "set_crc" / c.Int32ul,
        "proc_us" / c.Int32ul,
        "heap_peak" / c.Int32ul,
        "scan_ms" / c.Int32ul,
        "tof_limit_ms" / c.Int32ul,
        "lost_steps" / c.Int16sl,
        "pings_no_echo" / c.Int16ul,
        "pings" / c.Int16ul,
    ),
    "RAW": c.Struct(
        "scan_id" / c.Int16ul,
        "kind" / c.Int8ul,
        "first" / c.Int16ul,
        "count" / c.Rebuild(c.Int8ul, c.len_(c.this.samples)),
        "samples" / c.Array(c.this.count, c.Int16ul),
    ),
    "ERROR": c.Struct("code" / c.Int8ul, "scan_id" / c.Int16ul, "detail" / c.Int32sl),
    "LOG": c.Struct("level" / c.Int8ul, "text" / c.GreedyString("utf8")),
    "POSE": c.Struct("x_mm" / c.Int32sl, "y_mm" / c.Int32sl, "heading_cdeg" / c.Int16ul,
                     "flags" / c.Int8ul),
}

# header + payload, exactly (Terminated: trailing bytes make a frame undecodable).
Body = c.Struct(
    "header" / Header,
    "payload" / c.Switch(c.this.header.type, PAYLOADS),
    c.Terminated,
)

# A whole decoded frame; parse with ``Frame.parse(raw, frame_len=len(raw))`` (the body is what
# the CRC does not take).
Frame = c.Struct(
    "body" / c.RawCopy(c.FixedSized(c.this._params.frame_len - CRC_SIZE, Body)),
    "crc" / c.Checksum(c.Int32ul, lambda data: binascii.crc32(data), c.this.body.data),
    c.Terminated,
)

# Payload parsers compiled per type (construct's code generator; several times faster than the
# interpreted Struct). Only ever given CRC-checked bytes of the exact payload.
COMPILED_PAYLOADS = {name: s.compile() for name, s in PAYLOADS.items()}

# Field value ranges beyond the type's own (PROTOCOL.md); (low, high) inclusive.
FEATURE_RANGES = {"theta_cdeg": (0, 35999), "wc_ddeg": (0, 3600), "wm_ddeg": (-1800, 1800),
                  "wsl_ddeg": (0, 3600), "wsr_ddeg": (0, 3600)}
FIELD_RANGES = {
    "SCAN": {"flags": (0, 0), "sonar_step_ddeg": (0, 3600), "progress_every_ddeg": (0, 3600),
             "frame_records": (0, FEATURES_PER_FRAME)},
    "RESEND": {"frame_records": (0, FEATURES_PER_FRAME), "copies": (0, MAX_COPIES),
               "flags": (0, RESEND_END), "count": (0, MAX_RESEND_BITS)},
    "RAW_REQ": {"kind": (0, 1), "count": (1, 0xFFFF)},
    "POSE_REQ": {"op": (0, 2), "heading_cdeg": (0, 35999)},
    "POSE": {"heading_cdeg": (0, 35999), "flags": (0, 1)},
    "INFO": {"max_frame": (MAX_FRAME, MAX_FRAME)},  # board_kind unchecked: new kinds are fine
    "PROGRESS": {"phase": (0, 1)},
    "FEATURES": {"count": (1, FEATURES_PER_FRAME)},
    "RAW": {"kind": (0, 1), "count": (1, RAW_PER_FRAME)},
    "LOG": {"level": (0, 3)},
}

# ---- the fingerprint, derived from the construct definitions above ----------------------------

_FORMAT_TYPES = {"<B": "u8", "<H": "u16", "<L": "u32", "<b": "i8", "<h": "i16", "<l": "i32",
                 "B": "u8"}


def _type_text(sub):
    """The canonical type name of a construct field (u8 ... i32, feature, utf8)."""
    while isinstance(sub, (c.Renamed, c.Rebuild, c.Default)):
        sub = sub.subcon
    if isinstance(sub, c.Enum):
        sub = sub.subcon
    if isinstance(sub, c.FormatField):
        return _FORMAT_TYPES[sub.fmtstr]
    if sub is Feature:
        return "feature"
    if isinstance(sub, c.StringEncoded):
        return sub.encoding.replace("-", "")
    raise TypeError("no canonical text for %r" % (sub,))


def _struct_text(struct):
    parts = []
    for sub in struct.subcons:
        if isinstance(sub.subcon, c.Array):
            parts.append("%s:%s[count]" % (sub.name, _type_text(sub.subcon.subcon)))
        else:
            parts.append("%s:%s" % (sub.name, _type_text(sub)))
    return " ".join(parts)


_STRUCT_CHARS = {"u8": "B", "u16": "H", "u32": "I", "i8": "b", "i16": "h", "i32": "i"}


def struct_format(struct):
    """The little-endian ``struct`` format of a struct's fixed part: its fields up to the first
    array or text (the board's ``firmware/wire.py`` writes these as literals; a test checks them)."""
    out = "<"
    for sub in struct.subcons:
        if isinstance(sub.subcon, c.Array):
            break
        t = _type_text(sub)
        if t not in _STRUCT_CHARS:  # the text tail
            break
        out += _STRUCT_CHARS[t]
    return out


def schema_text():
    """The canonical schema text whose CRC-32 low byte is the header's fingerprint (PROTOCOL.md,
    "Versioning"), built from the structs here."""
    lines = ["omnihoming-link %d frame %d" % (PROTO_VERSION, MAX_FRAME),
             "header " + _struct_text(Header),
             "feature " + _struct_text(Feature)]
    for name, code in sorted(TYPE_CODES.items(), key=lambda item: item[1]):
        text = _struct_text(PAYLOADS[name])
        lines.append(("%02x %s %s" % (code, name, text)).rstrip())
    return "\n".join(lines) + "\n"


FINGERPRINT = binascii.crc32(schema_text().encode()) & 0xFF
