"""Options and steps shared by the commands that scan and use the place library."""

import argparse
import math
import os
import sys
import tempfile
import time

from omnihoming.errors import BadInput, HomingError
from omnihoming.homing import (DEFAULT_MODE, DRIVE_TIMEOUT_S, EXPLORE_MM, EXPLORE_MOVES, CommandMover,
                              PromptMover, VirtualMover)
from omnihoming import plots
from omnihoming.method.solve import MODES, estimate_rotation
from omnihoming.places import PlaceLibrary
from omnihoming.rig import connect
from omnihoming.rig.virtual import parse_pose
from omnihoming.scanfile import save_scan


# --- option values: one parser for every numeric option, named in the message -------------------


def number(option, lo=None, hi=None, integer=False, lo_open=False, unit=""):
    """An argparse ``type=`` for a finite number within [lo, hi] (``lo_open``: above lo); a value
    outside is refused by argparse (exit 2) with ``option`` and the bound named."""

    def parse(text):
        return check_number(option, text, lo=lo, hi=hi, integer=integer, lo_open=lo_open,
                            unit=unit, error=argparse.ArgumentTypeError)

    parse.__name__ = "number"  # argparse names the type in its fallback message
    return parse


def check_number(option, text, lo=None, hi=None, integer=False, lo_open=False, unit="",
                 error=None):
    """``text`` as a finite number within the bounds, else ``error`` (default BadInput) saying why."""
    error = error or BadInput
    prefix = "" if error is argparse.ArgumentTypeError else "%s: " % option
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise error("%s%r is not a number" % (prefix, text)) from None
    if not math.isfinite(value):
        raise error("%s%r is not a finite number" % (prefix, text))
    if integer:
        if not value.is_integer():
            raise error("%s%r is not a whole number" % (prefix, text))
        value = int(value)
    shown = "%s%s" % (text, unit)
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise error("%s%s is too small: must be %s %s%s" % (prefix, shown, "above" if lo_open
                                                           else "at least", _g(lo), unit))
    if hi is not None and value > hi:
        raise error("%s%s is too large: must be at most %s%s" % (prefix, shown, _g(hi), unit))
    return value


def _g(v):
    return "%g" % v


#: The range of a heading or a turn given as an option (degrees): one turn either way.
ANGLE_LIMIT_DEG = 360.0

#: How the help states it.
ANGLE_RANGE = "-360 to 360"


def pose(option):
    """An argparse ``type=`` for ``X,Y[,HEADING]`` in mm and degrees (see ``rig.virtual.parse_pose``);
    HEADING within ANGLE_RANGE."""

    def parse(text):
        parts = str(text).split(",")
        if len(parts) == 3:
            check_number(option, parts[2].strip(), lo=-ANGLE_LIMIT_DEG, hi=ANGLE_LIMIT_DEG,
                         unit=" deg", error=argparse.ArgumentTypeError)
        try:
            return parse_pose(text, option)
        except BadInput as exc:
            raise argparse.ArgumentTypeError(str(exc)[len(option):].strip()) from None

    parse.__name__ = "pose"
    return parse


def known_rotation(option):
    """An argparse ``type=`` for ``DEG[,SIGMA]``: a turn known from elsewhere (degrees, ccw) and
    its σ (default 0: exact), each checked by ``check_number``."""

    def parse(text):
        parts = text.split(",")
        if len(parts) > 2:
            raise argparse.ArgumentTypeError("%r: give DEG or DEG,SIGMA" % text)
        deg = check_number(option, parts[0], lo=-ANGLE_LIMIT_DEG, hi=ANGLE_LIMIT_DEG, unit=" deg",
                           error=argparse.ArgumentTypeError)
        sigma = (check_number(option, parts[1], lo=0.0, hi=180.0, unit="°",
                              error=argparse.ArgumentTypeError) if len(parts) > 1 else 0.0)
        return deg % 360.0, sigma

    parse.__name__ = "rotation"
    return parse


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
                   help="world of the virtual board started when --port is not given (default: "
                        "the shipped world, laid out like the paper's experiment)")
    p.add_argument("--pose", metavar="X,Y[,HEADING]", type=pose("--pose"),
                   help="start pose of the virtual board started when --port is not given (mm, "
                        "HEADING in degrees ccw, %s; negative values as they are: "
                        "--pose -500,-200,-90)" % ANGLE_RANGE)




def refuse_board_options(args, doing):
    """With ``--scan FILE`` no board is used: refuse ``--port``, ``--world`` and ``--pose``, saying
    what ``--scan`` does (``doing``: "reads a file", "stores files")."""
    if args.port or args.world or args.pose:
        raise BadInput("--scan %s: --port, --world and --pose are for scanning with a board" % doing)


def add_board_and_library(p):
    """--port, --db and the virtual board's --world/--pose: what every command that scans against
    the place library takes."""
    add_port(p)
    add_db(p)
    add_virtual_start(p)


def add_plot(p, draws):
    """``--plot FILE``: a picture of what the command did (``draws``), PNG or SVG by the name."""
    p.add_argument("--plot", metavar="FILE",
                   help="draw %s into FILE (PNG; SVG when FILE ends in .svg)" % draws)


def check_plot(args):
    """Refuse a ``--plot`` file that could not be written (exit 2) before any scan is spent."""
    if getattr(args, "plot", None):
        plots.check_plot_path(args.plot)


def draw(args, plot, *data, **kw):
    """Draw ``plot(*data, path, **kw)`` into ``--plot FILE`` when given, and say where."""
    if getattr(args, "plot", None):
        plot(*data, args.plot, **kw)
        say("picture -> %s" % args.plot)


def add_rotation(p, when="between the scans"):
    """``--rotation DEG[,SIGMA]``: the robot's turn ``when`` known from elsewhere, handed to the
    solve (``solve.estimate_rotation(prior=...)``); default: estimated from the scans."""
    p.add_argument("--rotation", type=known_rotation("--rotation"), metavar="DEG[,SIGMA]",
                   help="the robot's turn %s when it is known from elsewhere (degrees ccw, %s; "
                        "SIGMA its σ, 0 to 180, default 0 = exact): 0 for a robot that keeps its "
                        "heading. Default: estimated from the scans alone" % (when, ANGLE_RANGE))


def rotation_for(args, target, current):
    """The rotation the solve is given: ``--rotation`` as the prior of the estimate, or None (the
    solve estimates it)."""
    prior = getattr(args, "rotation", None)
    return None if prior is None else estimate_rotation(target, current, prior=prior)


def add_mode(p):
    p.add_argument("--mode", choices=MODES, default=DEFAULT_MODE,
                   help="solver mode (default: %s; the paper's is fuzzy)" % DEFAULT_MODE)


def add_homing(p):
    p.add_argument("--tolerance", type=number("--tolerance", lo=0, hi=5000, lo_open=True),
                   default=20.0, metavar="MM",
                   help="arrived when the estimated distance is within MM (default: 20; "
                        "above 0, at most 5000)")
    p.add_argument("--max-steps", type=number("--max-steps", lo=1, hi=1000, integer=True),
                   default=8, metavar="N",
                   help="give up after N scan-and-move steps (default: 8; 1 to 1000)")
    p.add_argument("--drive", metavar="CMD",
                   help="real robot: command run for each move, with {turn_deg} (relative turn, ccw "
                        "positive), {heading_deg} (the direction in the robot's frame) and "
                        "{distance_mm} filled in (default: print the move and wait for Enter)")
    p.add_argument("--drive-timeout", type=number("--drive-timeout", lo=0, hi=86400, lo_open=True),
                   default=DRIVE_TIMEOUT_S, metavar="S",
                   help="stop a drive command that runs longer than S seconds (exit 5; default: "
                        "%g)" % DRIVE_TIMEOUT_S)
    p.add_argument("--explore", type=number("--explore", lo=0, hi=100, integer=True),
                   default=EXPLORE_MOVES, metavar="N",
                   help="on a doubtful answer (none, or too uncertain to drive on) or a blocked way, "
                        "make at most N exploratory moves in a run, each followed by a new "
                        "scan (which, with no answer alone, may answer with the scan before it: "
                        "their echoes laid together by the move), then stop (exit 3) -- after one "
                        "last move towards an echoes' answer of two feature pairs whose pose the "
                        "echoes lay clearly, if there is one; 0: stop at the first (default: %d)"
                        % EXPLORE_MOVES)
    p.add_argument("--explore-mm", type=number("--explore-mm", lo=50, hi=2000), default=EXPLORE_MM,
                   metavar="MM", help="length of an exploratory move (default: %g; 50 to 2000); "
                                      "towards a doubtful answer half the distance it says, at "
                                      "least 300 mm, never more than MM; 120 mm near the place"
                                      % EXPLORE_MM)
    p.add_argument("--motion-noise", type=number("--motion-noise", lo=0, hi=10), default=1.0,
                   metavar="SCALE",
                   help="virtual robot: scale of its motion errors (1 sigma at 1: 1.5 deg per turn, "
                        "1.5 deg/m heading drift, 3 %% of the distance; 0 moves exactly; default 1; "
                        "0 to 10)")


def say(msg):
    print("homing: %s" % msg, file=sys.stderr)


def board(args, session=True):
    """The board the command means, as a context manager (``rig.connect.board``): ``--port``,
    ``$HOMING_PORT``, the board plugged in, else a fresh virtual board of ``--world``/``--pose``
    (refused when ``--port DEV`` or ``$HOMING_PORT`` names a board); yields a ``connect.Board``
    (``.device``: the session, ``.port``: the device path)."""
    return connect.board(getattr(args, "port", None), world=getattr(args, "world", None),
                         pose_mm=getattr(args, "pose", None), session=session, say=say)


def library(args, create=True):
    return PlaceLibrary(args.db, create=create, say=say)


def rescue_scan(scan, name):
    """Save a scan that could not be stored (an omniscan/1 file in the working directory, else
    the temporary directory); → its path, or None when neither takes it."""
    base = "%s-%s.omniscan.json" % (name, time.strftime("%Y%m%d-%H%M%S"))
    for folder in (os.getcwd(), tempfile.gettempdir()):
        path = os.path.join(folder, base)
        try:
            save_scan(path, scan)
            return path
        except (HomingError, OSError):
            continue
    return None


def target_scan(lib, name):
    """The stored scan of place ``name`` as a ``Scan`` (refused with the place named if damaged)."""
    return lib.scan(name)


def drive_mover(args):
    """The ``--drive`` mover, its template checked (exit 2) before any board is opened or scan
    taken; None without ``--drive``."""
    if not args.drive:
        return None
    return CommandMover(args.drive, say, timeout_s=args.drive_timeout)


def mover_for(args, dev, drive=None):
    """How the robot moves: ``drive`` (the checked ``--drive`` mover), else the virtual robot on a
    virtual board, else a person asked at the terminal."""
    if drive is not None:
        return drive
    if dev.info.get("board") == "virtual":
        return VirtualMover(dev, noise=args.motion_noise)
    return PromptMover(say)
