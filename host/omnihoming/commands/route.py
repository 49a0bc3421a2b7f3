"""``homing route A B … [--port DEV] [--db FILE] [...]``: home through places A, B, … in order."""

from omnihoming.commands import _common
from omnihoming.errors import EXIT_NOT_ARRIVED
from omnihoming.homing import home_to
from omnihoming.report import homing_run
from omnihoming.rig.connect import close_device


def add_arguments(p):
    p.add_argument("names", metavar="NAME", nargs="+", help="recorded places, in order")
    _common.add_port(p)
    _common.add_db(p)
    _common.add_virtual_start(p)
    _common.add_mode(p)
    _common.add_homing(p)
    p.add_argument("--json", action="store_true", help="print every leg as JSON")


def run(args):
    import json

    with _common.library(args, create=False) as lib:
        targets = [(name, _common.target_scan(lib, name)) for name in args.names]
    dev, board = _common.open_board(args)
    legs = []
    try:
        mover = _common.mover_for(args, dev)
        for name, target in targets:
            _common.say("leg %d/%d: to %s" % (len(legs) + 1, len(targets), name))
            leg = home_to(dev, name, target, mover, tolerance_mm=args.tolerance,
                          max_steps=args.max_steps, mode=args.mode, say=_common.say)
            legs.append(leg)
            if not args.json:
                homing_run(leg, False)
            if not leg.arrived:
                break
    finally:
        close_device(dev, board)
    arrived = len(legs) == len(targets) and all(leg.arrived for leg in legs)
    if args.json:
        print(json.dumps({"arrived": arrived, "legs": [leg.as_dict() for leg in legs]}, sort_keys=True))
    return 0 if arrived else EXIT_NOT_ARRIVED
