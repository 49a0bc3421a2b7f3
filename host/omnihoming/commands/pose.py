"""``homing pose [--port DEV] [--set X,Y] [--json]``: the virtual robot's position, in mm."""

from omnihoming.commands import _common
from omnihoming.errors import BadInput
from omnihoming.rig.connect import close_device


def add_arguments(p):
    _common.add_port(p)
    p.add_argument("--set", metavar="X,Y", type=_common.pose("--set"), help="move the virtual robot to X,Y (mm) first")
    p.add_argument("--json", action="store_true", help='print {"x_mm": ..., "y_mm": ...}')


def run(args):
    import json

    target = args.set
    dev, board = _common.open_board(args)
    if board is not None and target is not None:
        _common.say("warning: no --port or $HOMING_PORT: this moves a fresh virtual board that "
                    "stops when the command ends; start one with 'homing board' and give its "
                    "device path")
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
