"""``homing scan [--port DEV] -o FILE [--raw] [--json]``: one 360-degree scan into an omniscan/1 file.

The file holds the board's features; ``--raw`` adds the raw profiles (intensity and range samples),
fetched from the board after the scan. ``--json`` prints the board's scan statistics (SCAN_END)
on stdout. Progress goes to stderr.
"""

from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.errors import BadInput
from omnihoming.rig.connect import close_device, open_device
from omnihoming.scanfile import save_scan


def add_arguments(p):
    _common.add_port(p)
    p.add_argument("-o", "--output", metavar="FILE", required=True, help="omniscan/1 file to write")
    p.add_argument("--raw", action="store_true", help="also store the raw intensity and range profiles")
    p.add_argument("--json", action="store_true", help="print the board's scan statistics as JSON")
    p.add_argument("--sonar-step", type=float, default=0.0, metavar="DEG",
                   help="sonar every DEG degrees (default: the board's, 1 degree)")


def run(args):
    import json
    import sys

    sonar_step_ddeg = int(round(args.sonar_step * 10))
    # the board's rule (firmware/scanner.py check): whole tenths, >= 0.5 degree, dividing 360
    if args.sonar_step and (abs(sonar_step_ddeg - args.sonar_step * 10) > 1e-6
                            or not 5 <= sonar_step_ddeg <= 3600 or 3600 % sonar_step_ddeg):
        raise BadInput("--sonar-step %s: must be a whole number of tenths of a degree, at least "
                       "0.5, that divides 360 (e.g. 0.5, 1, 2, 5)" % args.sonar_step)
    dev, board = open_device(args.port)
    try:
        scan, stats = take_scan(dev, raw=args.raw, sonar_step_ddeg=sonar_step_ddeg)
    finally:
        close_device(dev, board)
    save_scan(args.output, scan)
    if args.json:
        print(json.dumps(stats, sort_keys=True))
    else:
        print("homing: scan %d: %d features -> %s" % (stats["scan_id"], len(scan.features),
                                                     args.output), file=sys.stderr)
    return 0
