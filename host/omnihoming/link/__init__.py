"""The scanner link on the host: schema (construct), frame codec, stream decoder, the session with a
board (``session``: the byte pipe of ``transport``, the request policy of ``policy``, the scan
collector of ``collect``) and finding one (``ports``).

Spec: ``protocol/PROTOCOL.md``; the board's side is ``firmware/wire.py``; both are checked against
``protocol/vectors/*.json``.

    from omnihoming.link import encode_frame, StreamDecoder
    port.write(encode_frame("SCAN", seq, flags=0, sonar_step_ddeg=10, edge_threshold_q8=0,
                            lowpass_half_width=0, progress_every_ddeg=0))
    for packet in decoder.feed(port.read(port.in_waiting or 1)):
        packet.type, packet.seq, packet.fields
"""

from omnihoming.link.codec import (REASONS, FrameError, Packet, decode_frame, encode_frame,
                                   encode_packet)
from omnihoming.link.schema import (FINGERPRINT, MAX_FRAME, NAK_CODES, ERROR_CODES,
                                    PROTO_VERSION, TYPE_CODES, TYPE_NAMES)
from omnihoming.link.stream import StreamDecoder, decode_all

__all__ = ["REASONS", "FrameError", "Packet", "decode_frame", "encode_frame", "encode_packet",
           "FINGERPRINT", "MAX_FRAME", "NAK_CODES", "ERROR_CODES", "PROTO_VERSION", "TYPE_CODES",
           "TYPE_NAMES", "StreamDecoder", "decode_all"]
