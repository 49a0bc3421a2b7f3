"""``homing flash [--port DEV] [--board virtual|rp2040] [--json]``."""

import json
import sys

from omnihoming.commands import _common
from omnihoming.rig.flash import flash


def add_arguments(p):
    _common.add_port(p)
    _common.add_virtual_start(p)
    p.add_argument("--board", choices=("virtual", "rp2040"),
                   help="board kind, when the board cannot say (it runs only MicroPython's REPL)")
    p.add_argument("--json", action="store_true", help="print the flash report as JSON")


def run(args):
    def say(msg):
        print("flash: %s" % msg, file=sys.stderr)

    # the board is not opened for the link: flash reaches it however it is (the firmware, its
    # REPL, another build's link)
    with _common.board(args, session=False) as b:
        port = b.port
        report = flash(port, board=args.board, say=say)
    if args.json:
        print(json.dumps(report.as_dict(), sort_keys=True))
    else:
        info = report.info
        print("%s: %d updated, %d up to date, verified; board %s firmware %s protocol %d"
              % (port, len(report.updated), len(report.up_to_date), info.get("board"),
                 info.get("firmware"), info.get("proto_version", -1)))
    return 0
