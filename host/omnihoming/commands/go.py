"""``homing go NAME [--port DEV] [--db FILE] [--tolerance MM] [--max-steps N] [--drive CMD] [--json]``.

Scan, solve, move, repeat until the estimated distance to NAME is within the tolerance and the
scan's match supports it. The first scan is located first: when NAME is not near, ``go`` refuses
(exit 3) naming the place that is. On a virtual board the simulated robot turns and drives (and
bumps into what is in its way); on a real robot each move runs ``--drive`` or is printed for a
person to make. A doubtful answer (none, or too uncertain to drive on) is never driven on: the
robot makes an exploratory move (``--explore-mm``) and scans again, at most ``--explore N``
times in the run (docs/CHANGED-WORLDS.md); a supported answer whose way home is blocked is driven
round what blocks it in two legs where the sonar shows such a way, else up to it or round it by
an exploratory move; a scan after an exploratory move that
has no answer alone may answer with the scan before, their echoes laid together by the move (a
``joint`` step); with the moves spent, once in a run, an echoes' answer of two feature pairs whose
pose the echoes lay clearly is explored towards, no farther than an exploratory move (a
``last_chance`` step: the one doubtful answer a step is taken on). After a bump no move
presses into what the robot touches. Exit 0 when arrived; 3 when the
loop stopped without arriving (step limit, no answer, lost, blocked, not near); 5 when the drive
command failed or timed out.
"""

from omnihoming import plots, progress
from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.errors import EXIT_NOT_ARRIVED
from omnihoming.homing import home_to
from omnihoming.locate import require_near
from omnihoming.report import homing_run


def add_arguments(p):
    p.add_argument("name", metavar="NAME", help="a recorded place")
    _common.add_board_and_library(p)
    _common.add_mode(p)
    _common.add_rotation(p, "since the place was recorded (the first scan's; the later scans' "
                            "turns are estimated, the robot turning as it homes)")
    _common.add_homing(p)
    p.add_argument("--json", action="store_true", help="print every step as JSON")
    _common.add_plot(p, "the run (the path, each step's estimate, the truth on a virtual board)")


def run(args):
    with _common.library(args, create=False) as lib:
        target = _common.target_scan(lib, args.name)
    drive = _common.drive_mover(args)  # a bad --drive template is refused before any scan
    _common.check_plot(args)
    with _common.board(args) as b:
        with progress.stage("step 1"):
            first = take_scan(b.device, raw=True)[0]
        with _common.library(args, create=False) as lib:
            start = require_near(lib, first, args.name)
        if start["near"] is None:
            _common.say("no recorded place is recognised as near (%s): trying anyway"
                        % start["reason"])
        result = home_to(b.device, args.name, target, _common.mover_for(args, b.device, drive),
                         first_scan=first, first_rotation=_common.rotation_for(args, target, first),
                         tolerance_mm=args.tolerance, max_steps=args.max_steps, mode=args.mode,
                         say=_common.say, explore_moves=args.explore, explore_mm=args.explore_mm)
        world = plots.board_world(b)
    homing_run(result, args.json)
    _common.draw(args, plots.plot_homing, [(target, result)], world=world,
                 title="homing go %s" % args.name)
    return 0 if result.arrived else EXIT_NOT_ARRIVED
