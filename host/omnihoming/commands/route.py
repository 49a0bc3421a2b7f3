"""``homing route A B … [--port DEV] [--db FILE] [...]``: home through places A, B, … in order.

The route starts from wherever the robot is: a first scan locates it (``locate``), and the route is
refused (exit 3, naming the place the robot is near) unless A is near.
"""

from omnihoming import plots, progress
from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.errors import EXIT_NOT_ARRIVED
from omnihoming.homing import home_to
from omnihoming.locate import require_near
from omnihoming.report import homing_run


def add_arguments(p):
    p.add_argument("names", metavar="NAME", nargs="+", help="recorded places, in order")
    _common.add_board_and_library(p)
    _common.add_mode(p)
    _common.add_homing(p)
    p.add_argument("--json", action="store_true", help="print every leg as JSON")
    _common.add_plot(p, "the route (every leg's path, each step's estimate, the truth on a "
                        "virtual board)")


def run(args):
    import json

    with _common.library(args, create=False) as lib:
        targets = [(name, _common.target_scan(lib, name)) for name in args.names]
    drive = _common.drive_mover(args)  # a bad --drive template is refused before any scan
    _common.check_plot(args)
    legs = []
    with _common.board(args) as b:
        dev = b.device
        with progress.stage("leg 1/%d: step 1" % len(targets)):
            first = take_scan(dev, raw=True)[0]
        with _common.library(args, create=False) as lib:
            start = require_near(lib, first, args.names[0])
        _common.say("starting near %r" % start["near"] if start["near"] else
                    "no recorded place is recognised as near (%s): trying anyway" % start["reason"])
        mover = _common.mover_for(args, dev, drive)
        for name, target in targets:
            _common.say("leg %d/%d: to %s" % (len(legs) + 1, len(targets), name))
            with progress.stage("leg %d/%d" % (len(legs) + 1, len(targets))):
                leg = home_to(dev, name, target, mover, tolerance_mm=args.tolerance,
                              max_steps=args.max_steps, mode=args.mode, say=_common.say,
                              first_scan=None if legs else first, explore_moves=args.explore,
                              explore_mm=args.explore_mm)
            legs.append(leg)
            if not args.json:
                homing_run(leg, False)
            if not leg.arrived:
                break
        world = plots.board_world(b)
    arrived = len(legs) == len(targets) and all(leg.arrived for leg in legs)
    if args.json:
        print(json.dumps({"arrived": arrived, "legs": [leg.as_dict() for leg in legs]}, sort_keys=True))
    _common.draw(args, plots.plot_homing, [(t, leg) for (_n, t), leg in zip(targets, legs)],
                 world=world, title="homing route %s" % " ".join(args.names))
    return 0 if arrived else EXIT_NOT_ARRIVED
