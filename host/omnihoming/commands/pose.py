"""``homing pose [--port DEV] [--set X,Y[,HEADING]] [--json]``: the virtual robot's pose.

Position in mm, heading in degrees: the world bearing of the scanner's index mark, counter-clockwise
from the world's +x axis. ``--set`` without a heading keeps the robot's heading. A pose inside an
obstacle or outside the room is refused (exit 2) and the robot stays where it was.
"""

from omnihoming.commands import _common
from omnihoming.errors import BadInput


def add_arguments(p):
    _common.add_port(p)
    _common.add_virtual_start(p)
    p.add_argument("--set", metavar="X,Y[,HEADING]", type=_common.pose("--set"),
                   help="move the virtual robot to X,Y (mm), facing HEADING (degrees ccw, %s; "
                        "default: the heading it has)" % _common.ANGLE_RANGE)
    p.add_argument("--json", action="store_true",
                   help='print {"x_mm": ..., "y_mm": ..., "heading_deg": ...}')


def run(args):
    import json

    target = args.set
    with _common.board(args) as b:
        dev = b.device
        if b.virtual is not None and target is not None:
            _common.say("warning: --set moves only this fresh board; to keep a pose between "
                        "commands, start one with 'homing board' and give its device path")
        if dev.info.get("board") != "virtual":
            raise BadInput("%s is a %s board: only a virtual board has a settable pose"
                           % (dev.port_name, dev.info.get("board")))
        pose, _ = dev.pose()
        if target is not None:
            heading = pose[2] if target[2] is None else target[2]
            pose, blocked = dev.pose(set_to=(target[0], target[1], heading))
            if blocked:
                raise BadInput("--set %s: the robot would be inside an obstacle or outside the "
                               "room; it stays at %d,%d" % (",".join("%g" % v for v in args.set if v is not None),
                                              pose[0], pose[1]))
    x_mm, y_mm, heading_deg = pose
    if args.json:
        print(json.dumps({"x_mm": x_mm, "y_mm": y_mm, "heading_deg": heading_deg}))
    else:
        print("%d,%d,%g" % (x_mm, y_mm, heading_deg))
    return 0
