"""``homing flash [--port DEV] [--board virtual|rp2040] [--json]``."""

import json
import sys

from omnihoming.link.ports import default_port
from omnihoming.rig.flash import flash
from omnihoming.rig.virtual import VirtualBoard


def add_arguments(p):
    p.add_argument("--port", metavar="DEV",
                   help="the board's serial device (default: $HOMING_PORT, else the one MicroPython board "
                        "plugged in, else a fresh virtual board, flashed and stopped)")
    p.add_argument("--board", choices=("virtual", "rp2040"),
                   help="board kind, when the board cannot say (it runs only MicroPython's REPL)")
    p.add_argument("--json", action="store_true", help="print the flash report as JSON")


def run(args):
    def say(msg):
        print("flash: %s" % msg, file=sys.stderr)

    board = None
    port = args.port
    if port is None:
        port = default_port()  # $HOMING_PORT, else the one board plugged in
    if port == "virtual":
        port = None
    if port is None:
        board = VirtualBoard()
        port = board.start()
        say("no --port: flashing a fresh virtual board on %s" % port)
    try:
        report = flash(port, board=args.board, say=say)
    finally:
        if board is not None:
            board.stop()
    if args.json:
        print(json.dumps(report.as_dict(), sort_keys=True))
    else:
        info = report.info
        print("%s: %d updated, %d up to date, verified; board %s firmware %s protocol %d"
              % (port, len(report.updated), len(report.up_to_date), info.get("board"),
                 info.get("firmware"), info.get("proto_version", -1)))
    return 0
