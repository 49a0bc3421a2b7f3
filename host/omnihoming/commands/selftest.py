"""``homing selftest [--port DEV] [--json]``: the board checks itself, no rig needed.

The board-side test (``firmware/selftest.py``) runs at the board's REPL, reached the way ``homing
flash`` reaches it: INFO over the link, the REPL command, then ``mpremote exec``; the board is reset
afterwards, so it serves the link again. Nothing in the wire protocol is involved, so this works on
any firmware build that has ``selftest`` in its image and needs no schema change.

Prints a report meant to be pasted into an issue (``--json``: one JSON object): each check with
its figure and threshold, WARN and FAIL in capitals, and the count of each on the first line. Exit
status 0 when no check failed (warnings are fine), 1 when one did or the board could not be
reached.
"""

import json

from omnihoming.commands import _common
from omnihoming.errors import DeviceError
from omnihoming.link.session import Device
from omnihoming.rig.flash import RESET_CODE, mpremote

_PREFIX = "SELFTEST "


def add_arguments(p):
    _common.add_port(p)
    _common.add_virtual_start(p)
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")


def board_report(port):
    """Run the board's self-test on ``port``; → the report dict (see firmware/selftest.py)."""
    with Device(port, silence_s=2.0, progress=False) as dev:
        info = dict(dev.info)
        dev.repl()
    lines = mpremote(port, ["exec", "import selftest; selftest.run()"])
    found = [ln[len(_PREFIX):] for ln in lines if ln.startswith(_PREFIX)]
    try:
        if not found:
            raise DeviceError("the board's self-test printed no report (is selftest.mpy flashed? "
                              "homing flash --port %s): %s" % (port, " / ".join(lines[-3:])))
        report = json.loads(found[-1])
    finally:
        mpremote(port, ["exec", "--no-follow", RESET_CODE.get(info["board"], RESET_CODE["rp2040"])])
    report["port"] = port
    report["protocol"] = "version %d, fingerprint 0x%02x" % (info["proto_version"], info["fingerprint"])
    return report


def tally(checks):
    """"N ok, N warn, N fail" of a report's checks."""
    counts = {s: sum(1 for c in checks if c[1] == s) for s in ("ok", "warn", "fail")}
    return "%(ok)d ok, %(warn)d warn, %(fail)d fail" % counts


def format_report(r):
    """The report as text to paste into an issue: a check that warns or fails says so in capitals,
    with the figure and its threshold."""
    out = ["omnihoming selftest: board %s on %s, firmware %s, MicroPython %s (%s), protocol %s: %s"
           % (r["board"], r["port"], r["firmware"], r["micropython"], r["platform"], r["protocol"],
              tally(r["checks"]))]
    for name, status, detail in r["checks"]:
        out.append("  %-7s %-4s %s" % (name, status if status == "ok" else status.upper(), detail))
    out.append("  figures: " + ", ".join("%s=%s" % kv for kv in sorted(r["figures"].items())))
    return "\n".join(out)


def run(args):
    # no session held: the self-test reaches the board's REPL (a fresh virtual board is booted)
    with _common.board(args, session=False) as b:
        report = board_report(b.port)
    if args.json:
        print(json.dumps(report, sort_keys=True))
    else:
        print(format_report(report))
    return 1 if any(c[1] == "fail" for c in report["checks"]) else 0
