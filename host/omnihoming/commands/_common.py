"""Options and steps shared by the commands that scan and use the place library."""

import math
import sys

from omnihoming.errors import BadInput
from omnihoming.homing import DEFAULT_MODE, DRIVE_TIMEOUT_S, CommandMover, PromptMover, VirtualMover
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
    p.add_argument("--pose", metavar="X,Y[,HEADING]",
                   help="start pose (mm, heading in degrees ccw) of the virtual board started when "
                        "--port is not given")




def add_mode(p):
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE,
                   help="solver mode (default: %s; the paper's is fuzzy)" % DEFAULT_MODE)


def add_homing(p):
    p.add_argument("--tolerance", type=float, default=20.0, metavar="MM",
                   help="arrived when the estimated distance is within MM (default: 20)")
    p.add_argument("--max-steps", type=int, default=8, metavar="N",
                   help="give up after N scan-and-move steps (default: 8)")
    p.add_argument("--drive", metavar="CMD",
                   help="real robot: command run for each move, with {turn_deg} (relative turn, ccw "
                        "positive), {heading_deg} (the direction in the robot's frame) and "
                        "{distance_mm} filled in (default: print the move and wait for Enter)")
    p.add_argument("--drive-timeout", type=float, default=None, metavar="S",
                   help="stop a drive command that runs longer than S seconds (exit 4; default: "
                        "120)")
    p.add_argument("--motion-noise", type=float, default=1.0, metavar="SCALE",
                   help="virtual robot: scale of its motion errors (1 sigma at 1: 1.5 deg per turn, "
                        "1.5 deg/m heading drift, 3 %% of the distance; 0 moves exactly; default 1)")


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


def drive_mover(args):
    """The ``--drive`` mover, its template checked (exit 2) before any board is opened or scan
    taken; None without ``--drive``. ``--motion-noise`` is checked here too."""
    if not (math.isfinite(args.motion_noise) and 0.0 <= args.motion_noise <= 10.0):
        raise BadInput("--motion-noise %r: expected a scale from 0 to 10" % (args.motion_noise,))
    if not args.drive:
        return None
    timeout = DRIVE_TIMEOUT_S if args.drive_timeout is None else args.drive_timeout
    if not math.isfinite(timeout) or timeout <= 0:
        raise BadInput("--drive-timeout %r: expected a number of seconds > 0" % (args.drive_timeout,))
    return CommandMover(args.drive, say, timeout_s=timeout)


def mover_for(args, dev, drive=None):
    """How the robot moves: ``drive`` (the checked ``--drive`` mover), else the virtual robot on a
    virtual board, else a person asked at the terminal."""
    if drive is not None:
        return drive
    if dev.info.get("board") == "virtual":
        return VirtualMover(dev, noise=args.motion_noise)
    return PromptMover(say)
