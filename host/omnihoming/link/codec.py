"""Frames to packets and back, on the host: ``encode_frame`` for commands, ``decode_frame`` for one
frame. The layout comes from ``schema`` only: payloads are parsed by construct's compiled parsers
of its Structs (made exact: a payload with bytes left over or missing is refused), and built by
construct too. Only the feature record's ``struct`` format is read off the schema, for code that
packs records itself (SCAN_END's set checksum).
"""

import binascii
import struct

import construct as c

from omnihoming.errors import BadInput
from omnihoming.link import cobs, schema
from omnihoming.link.schema import (CRC_SIZE, FINGERPRINT, HEADER_SIZE, MAX_ENCODED, MAX_FRAME,
                                    MAX_PAYLOAD, PROTO_VERSION, TYPE_CODES, TYPE_NAMES)

_HEADER = struct.Struct("<BBBH")
_CRC = struct.Struct("<I")

#: Why a frame was refused (FrameError.reason and the stream decoder's counters).
REASONS = (
    "truncated",  # a COBS block runs past the delimiter (a frame cut short)
    "runt",  # decoded frame shorter than header + CRC (9 bytes)
    "oversize",  # longer than MAX_FRAME decoded / MAX_ENCODED encoded
    "crc",  # CRC-32 mismatch: damaged
    "version",  # CRC-valid, another protocol version
    "fingerprint",  # CRC-valid, same version, another schema build
    "unknown_type",  # CRC-valid, a type code this schema does not define
    "length",  # CRC-valid, payload length wrong for its type
    "range",  # CRC-valid, a field outside its documented range
)


class FrameError(ValueError):
    """One frame refused; ``reason`` is one of REASONS."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


class Packet:
    """A decoded, valid frame: ``type`` (name), ``seq``, ``fields`` (a plain dict)."""

    __slots__ = ("type", "seq", "fields", "size", "offset")

    def __init__(self, type_name, seq, fields, size=0, offset=None):
        self.type = type_name
        self.seq = seq
        self.fields = fields
        self.size = size  # bytes on the wire, delimiter included (0 when not from a stream)
        self.offset = offset  # where the frame starts in the stream (StreamDecoder), else None

    @property
    def code(self):
        return TYPE_CODES[self.type]

    def to_json(self):
        return {"type": self.type, "seq": self.seq, "fields": self.fields}

    def __eq__(self, other):
        return (isinstance(other, Packet) and self.type == other.type and self.seq == other.seq
                and self.fields == other.fields)

    def __repr__(self):
        return "Packet(%s, seq=%d, %r)" % (self.type, self.seq, self.fields)


# ---- payload parsers: construct's own, compiled ---------------------------------------------------

_FMT_CHARS = {"<B": "B", "<H": "H", "<L": "I", "<b": "b", "<h": "h", "<l": "i"}


def _field_format(sub):
    while isinstance(sub, (c.Renamed, c.Rebuild, c.Default)):
        sub = sub.subcon
    if isinstance(sub, c.FormatField):
        return _FMT_CHARS[sub.fmtstr]
    return None


def _fixed_format(struct_con):
    """(format, names) if every field of the Struct is a plain integer FormatField, else None."""
    chars, names = [], []
    for sub in struct_con.subcons:
        ch = _field_format(sub)
        if ch is None:
            return None
        chars.append(ch)
        names.append(sub.name)
    return "<" + "".join(chars), tuple(names)


def _compiled_parser(name):
    """``parse(bytes) -> dict`` for one payload by construct's compiled parser of the schema's
    Struct, made exact (Terminated); raises FrameError("length") / ("range") for bad text."""
    compiled = c.Struct(*schema.PAYLOADS[name].subcons, c.Terminated).compile()
    try:
        size = schema.PAYLOADS[name].sizeof()  # fixed-size payloads (Terminated skips empty ones)
    except c.SizeofError:
        size = None

    def plain(obj):  # construct's Container (a dict with "_io") as a plain dict, lists inside
        return {k: ([{j: w for j, w in x.items() if j[0] != "_"} for x in v]
                    if isinstance(v, list) and v and isinstance(v[0], dict)
                    else list(v) if isinstance(v, list) else v)
                for k, v in obj.items() if k[0] != "_"}

    def parse(data):
        if size is not None and len(data) != size:
            raise FrameError("length", "payload is %d bytes, %s has %d" % (len(data), name, size))
        try:
            return plain(compiled.parse(data))
        except (UnicodeDecodeError, c.StringError) as exc:
            raise FrameError("range", "text is not utf8: %s" % exc) from None
        except (c.ConstructError, struct.error) as exc:
            raise FrameError("length", "payload of %d bytes does not fit %s: %s"
                             % (len(data), name, exc)) from None
    return parse


# construct's compiled parsers: 6.3 MB/s (fig: link.decode_clean_MBps) of recorded scan stream with
# COBS, CRC and range checks included (`homing bench`, section `link`; the run of docs/figures.json),
# 550x (fig: link.decode_clean_x_115200_baud) what a 115200-baud line carries: no second,
# hand-derived parser is needed.
PARSERS = {name: _compiled_parser(name) for name in schema.PAYLOADS}


_FEATURE_RANGES = tuple((name, lo, hi) for name, (lo, hi) in schema.FEATURE_RANGES.items())


def check_ranges(type_name, fields):
    """Raise FrameError("range") if a field is outside PROTOCOL.md's range for it."""
    for name, (lo, hi) in schema.FIELD_RANGES.get(type_name, {}).items():
        v = fields[name]
        if not lo <= v <= hi:
            raise FrameError("range", "%s.%s = %d outside %d..%d" % (type_name, name, v, lo, hi))
    if type_name == "FEATURES":
        ranges = _FEATURE_RANGES
        for rec in fields["records"]:
            for name, lo, hi in ranges:
                v = rec[name]
                if v < lo or v > hi:
                    raise FrameError("range", "feature %s = %d outside %d..%d" % (name, v, lo, hi))
    elif type_name == "RAW_REQ":
        if fields["first"] + fields["count"] > 0x10000:
            raise FrameError("range", "RAW_REQ first + count > 65536")
    elif type_name == "RESEND":
        if fields["first"] + 8 * fields["count"] > 0x10000:
            raise FrameError("range", "RESEND first + 8 * count > 65536")
        if not fields["count"] and not fields["flags"] & schema.RESEND_END:
            raise FrameError("range", "RESEND asks for nothing (no bits, no SCAN_END)")
    elif type_name == "LOG":
        if len(fields["text"].encode()) > schema.MAX_LOG_TEXT:
            raise FrameError("range", "LOG text longer than %d bytes" % schema.MAX_LOG_TEXT)


def frame_fault(raw):
    """Why a decoded frame (header + payload + CRC, no COBS) cannot be a frame at all: "oversize",
    "runt" or "crc"; None when its size and CRC are right (whatever build sent it). The one frame
    check: the codec, the stream decoder and flashing (which talks to other builds) use it."""
    n = len(raw)
    if n > MAX_FRAME:
        return "oversize"
    if n < HEADER_SIZE + CRC_SIZE:
        return "runt"
    if binascii.crc32(raw[:-CRC_SIZE]) != _CRC.unpack_from(raw, n - CRC_SIZE)[0]:
        return "crc"
    return None


def parse_raw(raw):
    """A decoded frame (header + payload + CRC, no COBS) -> Packet; raises FrameError."""
    fault = frame_fault(raw)
    if fault == "oversize":
        raise FrameError("oversize", "frame is %d bytes decoded, more than %d" % (len(raw), MAX_FRAME))
    if fault == "runt":
        raise FrameError("runt", "frame is %d bytes, shorter than header + CRC" % len(raw))
    if fault == "crc":
        raise FrameError("crc", "CRC-32 mismatch")
    return parse_checked(raw)


def parse_checked(raw, ranges=True):
    """A frame whose size and CRC are known good -> Packet: version, fingerprint, type, payload
    layout and (with ``ranges``) field ranges checked; raises FrameError naming what is wrong."""
    version, fingerprint, code, seq = _HEADER.unpack_from(raw)
    if version != PROTO_VERSION:
        raise FrameError("version", "protocol version %d, this host speaks %d"
                         % (version, PROTO_VERSION))
    if fingerprint != FINGERPRINT:
        raise FrameError("fingerprint", "schema fingerprint 0x%02x, this host's is 0x%02x"
                         % (fingerprint, FINGERPRINT))
    name = TYPE_NAMES.get(code)
    if name is None:
        raise FrameError("unknown_type", "unknown packet type 0x%02x" % code)
    fields = PARSERS[name](raw[HEADER_SIZE:-CRC_SIZE])
    if ranges:
        check_ranges(name, fields)
    return Packet(name, seq, fields)


def decode_frame(frame):
    """One on-wire frame (COBS bytes, with or without its trailing 0x00) -> Packet.

    Raises FrameError with a reason from REASONS.
    """
    frame = bytes(frame)
    if frame.endswith(b"\x00"):
        frame = frame[:-1]
    if len(frame) > MAX_ENCODED:
        raise FrameError("oversize", "encoded frame is %d bytes, more than %d"
                         % (len(frame), MAX_ENCODED))
    try:
        raw = cobs.decode(frame)
    except cobs.CobsError as exc:
        raise FrameError("truncated", str(exc)) from None
    packet = parse_raw(raw)
    packet.size = len(frame) + 1
    return packet


def frame_raw(body):
    """header + payload bytes -> the on-wire frame (CRC appended, COBS, 0x00 delimiter)."""
    body = bytes(body)
    return cobs.encode(body + _CRC.pack(binascii.crc32(body))) + b"\x00"


def raw_frame(type_code, seq=0, payload=b"", version=PROTO_VERSION, fingerprint=FINGERPRINT):
    """The on-wire frame of a header and payload given byte by byte — any version, fingerprint,
    type code or payload, also those this build's encoder refuses: for talking to a board of
    another build (flashing) and for tests and fuzzers that send what a host never would."""
    return frame_raw(_HEADER.pack(version, fingerprint, type_code, seq & 0xFFFF) + bytes(payload))


def encode_body(type_name, seq, fields, version=PROTO_VERSION, fingerprint=FINGERPRINT):
    """header + payload bytes for a packet, built by the construct schema; raises BadInput."""
    if type_name not in TYPE_CODES:
        raise BadInput("unknown packet type %r" % (type_name,))
    fields = dict(fields)
    try:
        check_ranges(type_name, _with_counts(type_name, fields))
    except FrameError as exc:
        raise BadInput(str(exc)) from None
    except KeyError as exc:
        raise BadInput("%s needs field %s" % (type_name, exc)) from None
    try:
        body = schema.Body.build({
            "header": {"version": version, "fingerprint": fingerprint, "type": type_name,
                       "seq": seq & 0xFFFF},
            "payload": fields,
        })
    except (c.ConstructError, KeyError, TypeError, ValueError, struct.error) as exc:
        raise BadInput("cannot encode %s %r: %s" % (type_name, fields, exc)) from None
    if len(body) > HEADER_SIZE + MAX_PAYLOAD:
        raise BadInput("%s payload is %d bytes, more than %d"
                       % (type_name, len(body) - HEADER_SIZE, MAX_PAYLOAD))
    return body


def _with_counts(type_name, fields):
    # count is rebuilt from the list by construct; range checks want it too.
    if type_name == "FEATURES":
        return dict(fields, count=len(fields.get("records", ())))
    if type_name == "RAW":
        return dict(fields, count=len(fields.get("samples", ())))
    if type_name == "RESEND":
        return dict({"frame_records": 0, "copies": 0, "flags": 0}, **dict(
            fields, count=len(fields.get("bits", ()))))
    if type_name == "SCAN":
        return dict({"frame_records": 0}, **fields)
    return fields


def encode_frame(type_name, seq, **fields):
    """The complete on-wire frame (COBS + 0x00) for packet ``type_name`` with sequence ``seq``.

    ``fields`` are the payload's fields by PROTOCOL.md name (FEATURES takes ``records``, a list of
    feature dicts; RAW ``samples``; ``count`` is derived). Raises BadInput on a missing or
    out-of-range field.
    """
    return frame_raw(encode_body(type_name, seq, fields))


def encode_packet(packet):
    """The on-wire frame for a Packet (round trip of decode_frame)."""
    return frame_raw(encode_body(packet.type, packet.seq, packet.fields))


def resend_fields(scan_id, indices, end=False, frame_records=0, copies=0):
    """RESEND's fields asking for the feature ``indices`` (an iterable of ints, each within 256
    of the smallest) and, with ``end``, SCAN_END: the bitmap from the smallest index."""
    indices = sorted(set(indices))
    first = indices[0] if indices else 0
    bits = [0] * (((indices[-1] - first) // 8 + 1) if indices else 0)
    for i in indices:
        bits[(i - first) >> 3] |= 1 << ((i - first) & 7)
    if len(bits) > schema.MAX_RESEND_BITS:
        raise BadInput("RESEND covers at most %d indices from its first"
                       % (8 * schema.MAX_RESEND_BITS))
    return {"scan_id": scan_id, "first": first, "frame_records": frame_records, "copies": copies,
            "flags": schema.RESEND_END if end else 0, "bits": bits}


#: The feature record as a ``struct`` format and its field names, derived from ``schema.Feature``
#: (for code that packs records itself, e.g. SCAN_END's set checksum).
FEATURE_FORMAT, FEATURE_FIELDS = _fixed_format(schema.Feature)
