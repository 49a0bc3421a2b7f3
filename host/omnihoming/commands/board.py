"""``homing board``: start a virtual board, print its device path first, serve until interrupted."""

from omnihoming.rig.virtual import VirtualBoard, parse_heap, parse_pose


def add_arguments(p):
    p.add_argument("--world", metavar="FILE", help="world description (JSON); default: the shipped "
                   "world laid out like the paper's experiment")
    p.add_argument("--pose", metavar="X,Y", help="the robot's starting position in mm (default: the "
                   "world's own start)")
    p.add_argument("--replay", metavar="SCAN.json", help="sensors return this recorded scan's raw "
                   "samples instead of looking into the world")
    p.add_argument("--heap", metavar="SIZE", help="MicroPython heap, e.g. 32K (default: the port's)")
    p.add_argument("--realtime", action="store_true", help="a scan takes its physical time (default: "
                   "the simulated clock runs as fast as the code)")
    p.add_argument("--dir", metavar="DIR", help="the board's filesystem; kept between runs, populated "
                   "with the factory image when it holds no firmware (default: a temporary directory)")
    p.add_argument("--factory-reset", action="store_true",
                   help="rewrite the factory image into --dir even if it holds firmware")
    p.add_argument("--seed", type=int, default=1, help="sensor-noise seed (same seed, same first scan)")
    p.add_argument("--firmware", metavar="DIR", help="build the factory image from this firmware "
                   "tree (default: the installed one)")


def run(args):
    import signal
    import sys
    import threading

    if args.heap:
        parse_heap(args.heap)  # refuse a bad size before anything starts
    board = VirtualBoard(board_dir=args.dir, world=args.world,
                         pose_mm=parse_pose(args.pose) if args.pose else None,
                         replay=args.replay, heap=args.heap, realtime=args.realtime,
                         seed=args.seed, factory_reset=args.factory_reset,
                         **({"firmware_dir": args.firmware} if args.firmware else {}))
    done = threading.Event()

    def _on_signal(_signum, _frame):
        done.set()

    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        device = board.start()
        print(device, flush=True)
        print("homing: board: serving on %s (board directory %s; Ctrl-C to stop)"
              % (device, board.board_dir), file=sys.stderr, flush=True)
        warned = False
        waited_s = 0.0
        while not done.wait(0.5):
            waited_s += 0.5
            if not warned and waited_s <= 5.0:
                # a firmware that cannot boot (e.g. a heap too small) drops to the REPL: say so
                text = board.boot_text().split("\nMicroPython ", 1)[0]
                if "Traceback" in text:
                    errors = [ln.strip() for ln in text.splitlines() if "Error" in ln]
                    print("homing: board: the firmware did not start: %s (the port is at the REPL; "
                          "log: %s)" % (errors[-1] if errors else "see the log",
                                        board.board_dir / "firmware.log"),
                          file=sys.stderr, flush=True)
                    warned = True
    finally:
        board.stop()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return 0
