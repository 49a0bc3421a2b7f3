"""``homing scan [--port DEV] -o FILE [--raw] [--json] [--capture FILE]``: one 360-degree scan into
an omniscan/1 file.

The file holds the board's features; ``--raw`` adds the raw profiles (intensity and range samples),
fetched from the board after the scan. ``--json`` prints the board's scan statistics (SCAN_END)
on stdout. Progress goes to stderr. ``--capture`` writes the link's bytes of the exchange (an INFO,
the scan, its repairs, the raw profiles) in both directions, with their times, for ``homing
decode`` (PROTOCOL.md "Captures").
"""

from omnihoming.acquire import take_scan
from omnihoming import plots
from omnihoming.commands import _common
from omnihoming.errors import BadInput
from omnihoming.scanfile import check_output, save_scan


def add_arguments(p):
    _common.add_port(p)
    _common.add_virtual_start(p)
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="omniscan/1 file to write")
    p.add_argument("--raw", action="store_true", help="also store the raw intensity and range profiles")
    p.add_argument("--json", action="store_true", help="print the board's scan statistics as JSON")
    p.add_argument("--capture", metavar="FILE",
                   help="also write the link's bytes, both directions with their times, to FILE "
                        "(omnicap/1; read it with 'homing decode FILE')")
    _common.add_plot(p, "the scan (polar range and intensity, the features; the profiles need --raw)")
    p.add_argument("--sonar-step", type=sonar_step, default=None, metavar="DEG",
                   help="sonar every DEG degrees: whole tenths from 0.5 to %g that divide 360 "
                        "(default: the board's, 1 degree)" % MAX_SONAR_STEP_DEG)


#: The widest sonar step: 36 pings a revolution. Fewer leave most edges without a range near them.
MAX_SONAR_STEP_DEG = 10.0


def sonar_step(text):
    """``--sonar-step`` in tenths of a degree: the board's rule (whole tenths, at least 0.5 degree,
    dividing 360; firmware/scanner.py) and at most MAX_SONAR_STEP_DEG."""
    import argparse

    deg = _common.number("--sonar-step", lo=0.5, hi=MAX_SONAR_STEP_DEG, unit=" deg")(text)
    ddeg = int(round(deg * 10))
    if abs(ddeg - deg * 10) > 1e-6 or 3600 % ddeg:
        raise argparse.ArgumentTypeError("%s: must be a whole number of tenths of a degree that "
                                         "divides 360 (e.g. 0.5, 1, 2, 5)" % text)
    return ddeg


def run(args):
    import json
    import sys

    check_output(args.output, "-o")  # a path that cannot be written wastes no scan
    _common.check_plot(args)
    sonar_step_ddeg = args.sonar_step or 0  # 0: the board's own step
    capture = None
    if args.capture:
        check_output(args.capture, "--capture")
        try:
            capture = open(args.capture, "wb")
        except OSError as exc:
            raise BadInput("--capture %s: %s" % (args.capture, exc.strerror or exc)) from None
    try:
        with _common.board(args) as b:
            if capture is not None:
                b.device.capture_to(capture)
            scan, stats = take_scan(b.device, raw=args.raw, sonar_step_ddeg=sonar_step_ddeg)
    finally:
        if capture is not None:
            capture.close()
    save_scan(args.output, scan, "-o")
    if args.json:
        print(json.dumps(stats, sort_keys=True))
    else:
        print("homing: scan %d: %d features -> %s" % (stats["scan_id"], len(scan.features),
                                                     args.output), file=sys.stderr)
    _common.draw(args, plots.plot_scan, scan, title="scan %d" % stats["scan_id"])
    return 0
