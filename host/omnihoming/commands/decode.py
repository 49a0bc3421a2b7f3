"""``homing decode CAPTURE [--json]``: decode a raw byte capture of the link (either direction).

With ``--json``: one JSON object per valid frame, ``{"type", "seq", "fields"}`` (the ``packet``
format of protocol/vectors), then a final ``{"summary": {...counters...}}`` line. Without it, a
readable table and the counters. Bad bytes and frames are counted, never fatal: exit 0 whatever
the capture holds, 2 only when the file cannot be read. ``-`` reads standard input.
"""

import json
import sys

from omnihoming.errors import BadInput
from omnihoming.link import StreamDecoder

_CHUNK = 1 << 16


def add_arguments(p):
    p.add_argument("capture", metavar="CAPTURE",
                   help="file of raw link bytes, as read from the port ('-' = stdin)")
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
    dec = StreamDecoder()
    out = sys.stdout
    stream = _open(args.capture)  # a file that cannot be opened is refused before any output
    if not args.json:
        print("%-8s %-6s %-9s %s" % ("offset", "seq", "type", "fields"), file=out)
    n = 0
    for data in _chunks(stream, args.capture):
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
        print("-- %d valid frame(s); %d of %d bytes skipped" % (
            n, summary["bytes_skipped"], summary["bytes_in"]), file=out)
        bad = {k: v for k, v in summary.items()
               if v and k not in ("bytes_in", "bytes_skipped", "frames_ok")}
        if bad:
            print("-- refused/irregular: " + ", ".join("%s %d" % kv for kv in bad.items()),
                  file=out)
    return 0
