"""``homing pose [--port DEV] [--set X,Y] [--json]``: the virtual robot's position, in mm."""

from omnihoming.commands import _common
from omnihoming.errors import BadInput
from omnihoming.rig.connect import close_device
from omnihoming.rig.virtual import parse_pose


def add_arguments(p):
    _common.add_port(p)
    p.add_argument("--set", metavar="X,Y", help="move the virtual robot to X,Y (mm) first")
    p.add_argument("--json", action="store_true", help='print {"x_mm": ..., "y_mm": ...}')


def run(args):
    import json

    target = parse_pose(args.set) if args.set else None
    dev, board = _common.open_board(args)
    try:
        if dev.info.get("board") != "virtual":
            raise BadInput("%s is a %s board: only a virtual board has a settable pose"
                           % (dev.port_name, dev.info.get("board")))
        x_mm, y_mm = dev.pose(set_mm=target)
    finally:
        close_device(dev, board)
    if args.json:
        print(json.dumps({"x_mm": x_mm, "y_mm": y_mm}))
    else:
        print("%d,%d" % (x_mm, y_mm))
    return 0
