"""``homing board``: start a virtual board, print its device path first, serve until interrupted."""

import signal
import sys
import threading

from omnihoming.commands import _common
from omnihoming.errors import EXIT_INTERRUPTED
from omnihoming.rig import connect
from omnihoming.rig.virtual import parse_heap


def add_arguments(p):
    p.add_argument("--world", metavar="FILE", help="world description (JSON); default: the shipped "
                   "world laid out like the paper's experiment")
    p.add_argument("--pose", metavar="X,Y[,HEADING]", type=_common.pose("--pose"),
                   help="the robot's starting position in mm and heading in degrees ccw (default: "
                   "the world's own start, heading 0); refused inside an obstacle or outside the room")
    p.add_argument("--replay", metavar="SCAN.json", help="sensors return this recorded scan's raw "
                   "samples instead of looking into the world")
    p.add_argument("--heap", metavar="SIZE", help="MicroPython heap, e.g. 32K (default: the port's)")
    p.add_argument("--realtime", action="store_true", help="a scan takes its physical time (default: "
                   "the simulated clock runs as fast as the code)")
    p.add_argument("--dir", metavar="DIR", help="the board's filesystem; kept between runs, populated "
                   "with the factory image when it holds no firmware (default: a temporary directory)")
    p.add_argument("--factory-reset", action="store_true",
                   help="rewrite the factory image into --dir even if it holds firmware")
    p.add_argument("--seed", type=_common.number("--seed", lo=0, hi=2**31 - 1, integer=True),
                   default=1, help="sensor-noise seed (same seed, same first scan)")
    p.add_argument("--firmware", metavar="DIR", help="build the factory image from this firmware "
                   "tree (default: the installed one)")


def run(args):
    if args.heap:
        parse_heap(args.heap)  # refuse a bad size before anything starts
    options = dict(board_dir=args.dir, replay=args.replay, heap=args.heap, realtime=args.realtime,
                   seed=args.seed, factory_reset=args.factory_reset,
                   **({"firmware_dir": args.firmware} if args.firmware else {}))
    done = threading.Event()

    def _on_signal(_signum, _frame):
        done.set()

    # SIGHUP: the terminal was closed; like Ctrl-C and SIGTERM, stop cleanly (the temporary board
    # directory is removed).
    signals = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    previous = {s: signal.signal(s, _on_signal) for s in signals}
    try:
        # The path is printed only once the firmware answers: a board that cannot start says why
        # and exits instead.
        with connect.board("virtual", world=args.world, pose_mm=args.pose, session=False,
                           **options) as b:
            if done.is_set():
                return EXIT_INTERRUPTED
            print(b.port, flush=True)
            print("homing: board: serving on %s (board directory %s; Ctrl-C to stop)"
                  % (b.port, b.virtual.board_dir), file=sys.stderr, flush=True)
            while not done.wait(0.5):
                pass
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    return 0
