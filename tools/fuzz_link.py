"""Atheris harness for the link: both decoders must survive any bytes, and never accept damage.

    .venv/bin/python tools/fuzz_link.py [libFuzzer options] [CORPUS_DIR ...]
    .venv/bin/python tools/fuzz_run.py --runs 1000000      # what `make fuzz` runs

One input drives, in one go:

* the host ``StreamDecoder`` fed the input in chunks whose sizes come from the input itself;
  no exception may escape, every byte is accounted for (skipped + accepted frames = bytes in),
  the pending buffer stays bounded, and every packet it yields is the input's bytes at its
  ``offset`` / ``size``: one whole frame that ``decode_frame`` decodes to the same packet;
* ``decode_frame`` on the input as one frame: a Packet or FrameError, nothing else;
* the board's ``wire.Receiver`` (the CPython import of firmware/wire.py) fed the same bytes and
  ``command()`` on every frame it delivers: no exception, NAK codes within the table, and a
  delivered command's fields re-encode (host encoder) to a frame the host decodes alike (the
  board accepts nothing the host would refuse).
"""

import sys

import atheris
import construct  # noqa: F401 - imported first so that only our own modules are instrumented

# Coverage guidance comes from the host package (omnihoming.*). The board codec is loaded as
# omnihoming_fw.wire and runs on every input, uninstrumented: its per-byte loop traced by
# atheris would halve the input rate, and the host's coverage already steers inputs to valid
# frames, which are what reach the board's command decoding.
with atheris.instrument_imports(include=["omnihoming"]):
    from omnihoming.fw import wire
    from omnihoming.link import (FrameError, Packet, StreamDecoder, decode_frame,
                                 encode_packet, schema)

_COMMAND_FIELDS = {name: [sub.name for sub in schema.PAYLOADS[name].subcons]
                   for name in schema.COMMAND_TYPES}


def check_host(data):
    dec = StreamDecoder()
    chunk = 1 + (data[0] % 64 if data else 0)
    packets = []
    for i in range(0, len(data), chunk):
        packets += dec.feed(data[i:i + chunk])
        if dec.pending_bytes > schema.MAX_ENCODED:
            raise AssertionError("pending buffer grew to %d" % dec.pending_bytes)
    dec.flush()
    c = dec.counters
    if c["bytes_in"] != len(data):
        raise AssertionError("bytes_in %d != %d" % (c["bytes_in"], len(data)))
    if c["bytes_skipped"] + sum(p.size for p in packets) != len(data):
        raise AssertionError("bytes not accounted: %r" % c)
    end = 0
    for p in packets:
        # the accepted bytes are one whole frame, in order, that decodes alike on its own
        frame = data[p.offset:p.offset + p.size]
        if p.offset < end or len(frame) != p.size or decode_frame(frame) != p:
            raise AssertionError("accepted %r at %d, not an intact frame there" % (p, p.offset))
        end = p.offset + p.size
    try:
        decode_frame(data)
    except FrameError:
        pass


def check_board(data):
    rx = wire.Receiver()
    used = 0
    n = len(data)
    while used < n:
        used += rx.feed(data, used, n - used)
        if rx.status == 0:
            code, fields = rx.command()
            if code:
                if not 1 <= code <= wire.NAK_BAD_FINGERPRINT:
                    raise AssertionError("NAK code %d" % code)
                continue
            name = schema.TYPE_NAMES[rx.type]
            p = Packet(name, rx.seq, dict(zip(_COMMAND_FIELDS[name], fields)))
            if name == "RESEND":  # its bitmap stays in the receiver's buffer, after the fields
                at = wire.HEADER_SIZE + wire.RESEND_FIXED
                p.fields["bits"] = list(rx.buf[at:at + p.fields["count"]])
            if decode_frame(encode_packet(p)) != p:
                raise AssertionError("board accepted %r, host disagrees" % p)
        elif rx.status > 0 and rx.status not in (wire.NAK_BAD_VERSION, wire.NAK_BAD_FINGERPRINT,
                                                 wire.NAK_UNKNOWN_TYPE):
            raise AssertionError("receiver status %d" % rx.status)
    if len(rx.buf) != wire.MAX_FRAME:
        raise AssertionError("receiver buffer resized")


def test_one_input(data):
    check_host(data)
    check_board(data)


def main(argv):
    atheris.Setup(argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv)
