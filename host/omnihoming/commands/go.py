"""``homing go NAME [--port DEV] [--db FILE] [--tolerance MM] [--max-steps N] [--drive CMD] [--json]``.

Scan, solve, move, repeat until the estimated distance to NAME is within the tolerance. On a virtual
board the simulated robot moves; on a real robot each move runs ``--drive`` or is printed for a
person to make. Exit 0 when arrived, 3 when the loop stopped without arriving.
"""

from omnihoming.commands import _common
from omnihoming.errors import EXIT_NOT_ARRIVED
from omnihoming.homing import home_to
from omnihoming.report import homing_run
from omnihoming.rig.connect import close_device


def add_arguments(p):
    p.add_argument("name", metavar="NAME", help="a recorded place")
    _common.add_port(p)
    _common.add_db(p)
    _common.add_virtual_start(p)
    _common.add_mode(p)
    _common.add_homing(p)
    p.add_argument("--json", action="store_true", help="print every step as JSON")


def run(args):
    with _common.library(args, create=False) as lib:
        target = _common.target_scan(lib, args.name)
    dev, board = _common.open_board(args)
    try:
        result = home_to(dev, args.name, target, _common.mover_for(args, dev),
                         tolerance_mm=args.tolerance, max_steps=args.max_steps, mode=args.mode,
                         say=_common.say)
    finally:
        close_device(dev, board)
    homing_run(result, args.json)
    return 0 if result.arrived else EXIT_NOT_ARRIVED
