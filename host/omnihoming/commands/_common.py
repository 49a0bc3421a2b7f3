"""Options and steps shared by the commands that scan and use the place library."""

import sys

from omnihoming.errors import BadInput
from omnihoming.homing import CommandMover, DEFAULT_MODE, PromptMover, VirtualMover
from omnihoming.method.solve import MODES
from omnihoming.places import PlaceLibrary
from omnihoming.rig.connect import open_device
from omnihoming.rig.virtual import parse_pose
from omnihoming.scanfile import parse_scan


def add_port(p):
    p.add_argument("--port", metavar="DEV",
                   help="the board's serial device; 'virtual' starts a fresh virtual board "
                        "(default: $HOMING_PORT, else the one MicroPython board plugged in, "
                        "else a fresh virtual board)")


def add_db(p):
    p.add_argument("--db", metavar="FILE",
                   help="place library (default: $HOMING_DB or ~/.local/share/omnihoming/places.sqlite)")


def add_virtual_start(p):
    p.add_argument("--world", metavar="FILE",
                   help="world of the virtual board started when --port is not given")
    p.add_argument("--pose", metavar="X,Y",
                   help="start pose (mm) of the virtual board started when --port is not given")




def add_mode(p):
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE,
                   help="solver mode (default: %s; the paper's is fuzzy)" % DEFAULT_MODE)


def add_homing(p):
    p.add_argument("--tolerance", type=float, default=20.0, metavar="MM",
                   help="arrived when the estimated distance is within MM (default: 20)")
    p.add_argument("--max-steps", type=int, default=8, metavar="N",
                   help="give up after N scan-and-move steps (default: 8)")
    p.add_argument("--drive", metavar="CMD",
                   help="real robot: command run for each move, with {heading_deg} and "
                        "{distance_mm} filled in (default: print the move and wait for Enter)")
    p.add_argument("--motion-noise", type=float, default=0.03, metavar="FRAC",
                   help="virtual robot: odometry error per move, fraction of the distance (1 sigma, "
                        "default 0.03)")


def say(msg):
    print("homing: %s" % msg, file=sys.stderr)


def open_board(args):
    """(device, board) for the command: the --port board, or a fresh virtual board."""
    kw = {}
    if getattr(args, "world", None):
        kw["world"] = args.world
    if getattr(args, "pose", None):
        kw["pose_mm"] = parse_pose(args.pose)
    if args.port is None:
        return open_device(None, **kw)
    if kw:
        raise BadInput("--world and --pose start a virtual board; with --port use 'homing pose --set'")
    return open_device(args.port)


def library(args, create=True):
    return PlaceLibrary(args.db, create=create)


def target_scan(lib, name):
    """The stored scan of place ``name`` as a ``Scan`` (refused with the place named if damaged)."""
    place = lib.get(name)
    return parse_scan(place.scan_dict(), path="place %r in %s" % (name, lib.path))


def mover_for(args, dev):
    if dev.info.get("board") == "virtual" and not args.drive:
        return VirtualMover(dev, noise_frac=args.motion_noise)
    if args.drive:
        return CommandMover(args.drive, say)
    return PromptMover(say)
