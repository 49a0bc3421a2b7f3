"""``homing decode CAPTURE [--json]``: decode a capture of the link.

A capture is either the raw bytes of one direction (as read from a port), or an ``omnicap/1``
file of both directions with their times, as ``homing scan --capture FILE`` writes it
(PROTOCOL.md "Captures"); the first bytes tell which. With ``--json``: one JSON object per valid
frame, ``{"type", "seq", "fields"}`` (the ``packet`` format of protocol/vectors; from an omnicap/1
file also ``"dir"``, ``"host"`` or ``"board"`` for the sender, and ``"t_s"``, seconds since the
capture began), then a final ``{"summary": {...counters...}}`` line (per direction for omnicap/1).
Without it, a readable table and the counters. Bad bytes and frames are counted, never fatal:
exit 0 whatever the capture holds, 2 only when the file cannot be read. ``-`` reads standard input.
"""

import json
import sys

from omnihoming.errors import BadInput
from omnihoming.link import StreamDecoder
from omnihoming.link.transport import CAPTURE_MAGIC, TO_BOARD, read_capture

_CHUNK = 1 << 16


def add_arguments(p):
    p.add_argument("capture", metavar="CAPTURE",
                   help="an omnicap/1 capture (homing scan --capture), or a file of raw link "
                        "bytes as read from the port ('-' = stdin)")
    p.add_argument("--json", action="store_true",
                   help="one JSON object per valid frame, then a summary line")


def _open(path):
    try:
        return sys.stdin.buffer if path == "-" else open(path, "rb")
    except OSError as exc:
        raise BadInput("cannot read capture %s: %s" % (path, exc.strerror or exc)) from None


def _chunks(stream, path):
    try:
        while True:
            try:
                data = stream.read(_CHUNK)
            except OSError as exc:
                raise BadInput("cannot read capture %s: %s" % (path, exc.strerror or exc)) \
                    from None
            if not data:
                return
            yield data
    finally:
        if stream is not sys.stdin.buffer:
            stream.close()


def _brief(fields, width=96):
    if "records" in fields:
        shown = {k: v for k, v in fields.items() if k != "records"}
        thetas = " ".join("%.2f" % (r["theta_cdeg"] / 100) for r in fields["records"])
        text = "%s theta_deg=[%s]" % (json.dumps(shown), thetas)
    elif "samples" in fields:
        shown = {k: v for k, v in fields.items() if k != "samples"}
        s = fields["samples"]
        text = "%s samples=[%s%s]" % (json.dumps(shown), " ".join(map(str, s[:8])),
                                      " ..." if len(s) > 8 else "")
    else:
        text = json.dumps(fields, ensure_ascii=False)
    return text if len(text) <= width else text[:width - 3] + "..."


def run(args):
    stream = _open(args.capture)  # a file that cannot be opened is refused before any output
    chunks = _chunks(stream, args.capture)
    first = next(chunks, b"")
    if first.startswith(CAPTURE_MAGIC[:len(first)]) and len(first) >= len(CAPTURE_MAGIC):
        return _run_omnicap(args, first + b"".join(chunks))
    return _run_raw(args, [first] if first else [], chunks)


def _run_raw(args, head, chunks):
    dec = StreamDecoder()
    out = sys.stdout
    if not args.json:
        print("%-8s %-6s %-9s %s" % ("offset", "seq", "type", "fields"), file=out)
    n = 0
    for data in (d for part in (head, chunks) for d in part):
        for packet in dec.feed(data):
            n += 1
            if args.json:
                out.write(json.dumps(packet.to_json()) + "\n")
            else:
                print("%-8d %-6d %-9s %s" % (packet.offset, packet.seq, packet.type,
                                             _brief(packet.fields)), file=out)
    dec.flush()
    summary = dict(dec.counters)
    if args.json:
        out.write(json.dumps({"summary": summary}) + "\n")
    else:
        _say_counters(out, n, summary)
    return 0


def _say_counters(out, n, summary, who=""):
    print("-- %s%d valid frame(s); %d of %d bytes skipped" % (
        who, n, summary["bytes_skipped"], summary["bytes_in"]), file=out)
    bad = {k: v for k, v in summary.items()
           if v and k not in ("bytes_in", "bytes_skipped", "frames_ok")}
    if bad:
        print("-- %srefused/irregular: " % who + ", ".join("%s %d" % kv for kv in bad.items()),
              file=out)


def _run_omnicap(args, data):
    """Both directions of an omnicap/1 capture, each through its own decoder, in time order."""
    out = sys.stdout
    try:
        records = read_capture(data)
    except ValueError as exc:
        raise BadInput("capture %s: %s" % (args.capture, exc)) from None
    decoders = {"host": StreamDecoder(), "board": StreamDecoder()}
    counts = {"host": 0, "board": 0}
    if not args.json:
        print("%-10s %-5s %-6s %-9s %s" % ("t_s", "from", "seq", "type", "fields"), file=out)
    for direction, t_us, chunk in records:
        who = "host" if direction == TO_BOARD else "board"
        for packet in decoders[who].feed(chunk):
            counts[who] += 1
            if args.json:
                doc = packet.to_json()
                doc.update({"dir": who, "t_s": round(t_us / 1e6, 6)})
                out.write(json.dumps(doc) + "\n")
            else:
                print("%-10.6f %-5s %-6d %-9s %s" % (t_us / 1e6, who, packet.seq, packet.type,
                                                      _brief(packet.fields)), file=out)
    summaries = {}
    for who, dec in decoders.items():
        dec.flush()
        summaries[who] = dict(dec.counters)
    if args.json:
        out.write(json.dumps({"summary": summaries}) + "\n")
    else:
        for who in ("host", "board"):
            _say_counters(out, counts[who], summaries[who], "from the %s: " % who)
    return 0
