"""The homing loop: scan, solve against a stored place, move, until within tolerance.

Paper §2: the whole task is an iteration of local homing. Each step scans where the robot is,
solves the vector (l, α) from the place to here and the direction home in the robot's own frame,
and moves l that way. The loop ends when the estimated distance is within ``tolerance_mm`` and the
scan's match supports that answer (arrived), when the step limit is reached, when the scans cannot
support an answer, or when the match is too weak to trust (lost: too few pairs, pairs that disagree,
a large residual). A route is a chain of such loops through stored places.

Moving is a ``Mover``: on the virtual board it drives the simulated robot as a differential-drive
base does (turn in place, then drive straight, with seeded errors on both; the board stops the
robot where it bumps into a wall or box); on a real robot it runs a configured drive command, or
prints the move for a person to make.

Directions: ``home_heading_deg`` is the direction home in the *current scan's* frame (measured like
the current scan's θ, from the scanner's index mark, counter-clockwise). A robot whose index mark
faces forward turns by ``turn_deg`` = that direction wrapped into (−180°, 180°] (ccw positive), then
drives ``distance_mm`` forward; a holonomic robot drives towards ``heading_deg`` (the same direction
in [0°, 360°)) without turning.
"""

import math
import random
import shlex
import shutil
import string
import subprocess
import sys
from dataclasses import dataclass, field

from omnihoming import progress
from omnihoming.acquire import take_scan
from omnihoming.errors import BadInput, DriveError
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve
from omnihoming.report import scan_truth

#: The solver mode for homing: ``robust`` (fuzzy pairs fused as vectors, outliers down-weighted)
#: rather than the paper's ``fuzzy``. The paper's distance l̃ has a support that starts at 0 near a
#: place, so its centre of area cannot come near 0: ``fuzzy`` stalls some 40 mm short of the place
#: (estimates ~70 mm at 13-40 mm truth on the default world), while ``robust`` converges
#: (12 mm estimated at 13 mm truth). docs/CALIBRATION.md has the short-baseline figures.
DEFAULT_MODE = "robust"

#: When a scan's match supports its answer (``supports``); otherwise the robot is "lost". Measured
#: with tools/lost_stats.py on the default world (284 free poses 0-3 m from the target, robust
#: mode, docs/CALIBRATION.md "Lost or arrived"): every answer carried by 4 or more pairs was within
#: 4.3 % of the distance; every one that was off by metres was carried by 1-3 pairs. So a move needs
#: MIN_PAIRS_USED pairs carrying weight in the fusion and a distance uncertainty (which the fusion
#: scales up by the residuals' reduced χ² when the pairs scatter) of at most MAX_SIGMA_FRACTION of
#: the distance (good answers: at most 0.09). Arrival asks more, as it ends the loop on one scan:
#: within 40 mm of the place every answer had 25-28 pairs, agreement (the mean Tukey biweight;
#: 1 = every pair agrees) 0.90-0.99 and a 2 mm uncertainty, so ARRIVE_MIN_PAIRS, ARRIVE_MIN_AGREEMENT
#: and ARRIVE_MAX_L_SIGMA_MM leave a wide margin for real scans and refuse a chance match.
MIN_PAIRS_USED = 4
MAX_SIGMA_FRACTION = 0.5
ARRIVE_MIN_PAIRS = 8
ARRIVE_MIN_AGREEMENT = 0.6
ARRIVE_MAX_L_SIGMA_MM = 10.0

#: Seconds a drive command may run before it is stopped (``--drive-timeout``).
DRIVE_TIMEOUT_S = 120.0


@dataclass
class Step:
    """One iteration: where the robot was (truth, virtual only), what the solver said, the move."""

    step: int
    answerable: bool
    l_mm: float | None
    alpha_deg: float | None
    home_heading_deg: float | None
    uncertainty: dict
    rotation_deg: float | None = None
    turn_deg: float | None = None
    moved_mm: float = 0.0
    bumped: bool = False
    pose: tuple | None = None  # the true (x_mm, y_mm, heading_deg) before the move (virtual board)
    true_error_mm: float | None = None  # |place - pose| (virtual board)
    true_alpha_deg: float | None = None  # the true α, in the target scan's frame (virtual board)

    @property
    def pose_mm(self):
        return None if self.pose is None else self.pose[:2]

    def as_dict(self):
        out = {"step": self.step, "answerable": self.answerable, "l_mm": _r(self.l_mm),
               "alpha_deg": _r(self.alpha_deg), "home_heading_deg": _r(self.home_heading_deg),
               "rotation_deg": _r(self.rotation_deg), "turn_deg": _r(self.turn_deg),
               "uncertainty": self.uncertainty, "moved_mm": _r(self.moved_mm), "bumped": self.bumped}
        if self.pose is not None:
            out["pose"] = _pose_dict(self.pose)
            out["true_distance_mm"] = _r(self.true_error_mm)
            out["true_alpha_deg"] = _r(self.true_alpha_deg)
        return out


@dataclass
class HomingRun:
    place: str
    arrived: bool
    reason: str
    steps: list = field(default_factory=list)
    lost: bool = False
    final_pose: tuple | None = None
    final_true_distance_mm: float | None = None

    @property
    def final_pose_mm(self):
        return None if self.final_pose is None else self.final_pose[:2]

    @property
    def bumps(self):
        return sum(1 for s in self.steps if s.bumped)

    def as_dict(self):
        out = {"place": self.place, "arrived": self.arrived, "lost": self.lost,
               "reason": self.reason, "scans": len(self.steps), "bumps": self.bumps,
               "steps": [s.as_dict() for s in self.steps]}
        if self.final_pose is not None:
            out["final_pose"] = _pose_dict(self.final_pose)
            out["final_true_distance_mm"] = _r(self.final_true_distance_mm)
        return out


def _r(v, nd=2):
    return None if v is None else round(float(v), nd)


def _pose_dict(pose):
    return {"x_mm": pose[0], "y_mm": pose[1], "heading_deg": _r(pose[2])}


def turn_for(heading_deg):
    """The relative turn (degrees, ccw positive, in (−180, 180]) that faces ``heading_deg``."""
    t = wrap180(float(heading_deg))
    return 180.0 if t == -180.0 else t


@dataclass
class Moved:
    """What a mover reports back: how far the robot went and whether it bumped into something."""

    moved_mm: float
    bumped: bool = False


class VirtualMover:
    """Drives the virtual robot as a differential-drive base: turn in place, then drive straight.

    Errors (1σ, each multiplied by ``noise``, seeded): the turn is off by TURN_SIGMA_DEG; while
    driving the heading drifts by DRIFT_SIGMA_DEG_PER_M per metre (the path is the arc of a
    constant drift, sent to the board as its chord); the distance is off by DISTANCE_SIGMA_FRAC.
    The board moves the robot and stops it where its footprint first touches a wall or box (a bump).
    """

    TURN_SIGMA_DEG = 1.5
    DRIFT_SIGMA_DEG_PER_M = 1.5
    DISTANCE_SIGMA_FRAC = 0.03

    def __init__(self, dev, noise=1.0, seed=7):
        self.dev = dev
        self.noise = float(noise)
        self.rng = random.Random(seed)

    def move(self, heading_deg, distance_mm):
        """Turn to ``heading_deg`` (the current scan's frame), then drive ``distance_mm``."""
        (x, y, h), _ = self.dev.pose()
        s = self.noise
        facing = h + turn_for(heading_deg) + self.rng.gauss(0.0, self.TURN_SIGMA_DEG * s)
        d = max(0.0, distance_mm * (1.0 + self.rng.gauss(0.0, self.DISTANCE_SIGMA_FRAC * s)))
        drift = math.radians(self.rng.gauss(0.0, self.DRIFT_SIGMA_DEG_PER_M * s * d / 1000.0))
        # an arc of length d turning by `drift`: its chord leaves at half the drift, 2 R sin(δ/2) long
        chord = d if abs(drift) < 1e-9 else d * math.sin(drift / 2.0) / (drift / 2.0)
        a = math.radians(facing) + drift / 2.0
        want = (x + chord * math.cos(a), y + chord * math.sin(a))
        end_heading = (facing + math.degrees(drift)) % 360.0
        (nx, ny, _), bumped = self.dev.pose(set_to=(want[0], want[1], end_heading), move=True)
        return Moved(moved_mm=math.dist((x, y), (nx, ny)), bumped=bumped)


class _Number(float):
    """A number for a drive template: ``{distance_mm}`` prints with ``digits`` decimals,
    ``{distance_mm:.2f}`` (any float format spec) as asked."""

    def __new__(cls, value, digits):
        self = super().__new__(cls, value)
        self.digits = digits
        return self

    def __format__(self, spec):
        return format(float(self), spec or ".%df" % self.digits)


#: The fields a drive template may use, and their decimals when no format spec is given.
DRIVE_FIELDS = {"heading_deg": 1, "turn_deg": 1, "distance_mm": 0}


def check_drive_template(template):
    """Refuse (BadInput) a drive template that could not run: unknown fields, a lone brace, a bad
    format spec, an unbalanced quote, no program, or a program that is not found. → its argv for a
    sample move (checked, not run)."""
    where = "--drive %r" % (template,)
    try:
        names = [f for _, f, _, _ in string.Formatter().parse(template) if f is not None]
    except ValueError as exc:
        raise BadInput("%s: %s (write a literal brace as {{ or }})" % (where, exc)) from None
    unknown = sorted({n for n in names if n not in DRIVE_FIELDS})
    if unknown:
        raise BadInput("%s: unknown field(s) %s; use {heading_deg}, {turn_deg}, {distance_mm}"
                       % (where, ", ".join("{%s}" % n for n in unknown)))
    if "distance_mm" not in names or not ({"heading_deg", "turn_deg"} & set(names)):
        raise BadInput("%s: must contain {distance_mm} and {turn_deg} (a robot that turns in "
                       "place) or {heading_deg} (a holonomic one)" % where)
    argv = drive_argv(template, 90.0, 668.0, where)
    if not argv:
        raise BadInput("%s: no program to run" % where)
    if shutil.which(argv[0]) is None:
        raise BadInput("%s: program %r not found (or not executable)" % (where, argv[0]))
    return argv


def drive_argv(template, heading_deg, distance_mm, where="--drive"):
    """The drive command for one move, split like a shell line (no shell runs it)."""
    values = {"heading_deg": _Number(float(heading_deg) % 360.0, 1),
              "turn_deg": _Number(turn_for(heading_deg), 1),
              "distance_mm": _Number(distance_mm, 0)}
    try:
        cmd = template.format(**values)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError) as exc:
        raise BadInput("%s: %s" % (where, exc)) from None
    try:
        return shlex.split(cmd)
    except ValueError as exc:
        raise BadInput("%s: %s" % (where, exc)) from None


class CommandMover:
    """Runs a drive command for each move, with ``{turn_deg}``, ``{heading_deg}`` and
    ``{distance_mm}`` filled in (see the module docstring); checked when constructed."""

    def __init__(self, template, say, timeout_s=DRIVE_TIMEOUT_S):
        check_drive_template(template)
        self.template = template
        self.say = say
        self.timeout_s = float(timeout_s)

    def move(self, heading_deg, distance_mm):
        argv = drive_argv(self.template, heading_deg, distance_mm)
        self.say("drive: %s" % shlex.join(argv))
        try:
            proc = subprocess.run(argv, capture_output=True, text=True, timeout=self.timeout_s,
                                  stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            raise DriveError("drive command did not finish within %g s (--drive-timeout); it was "
                             "stopped: %s" % (self.timeout_s, shlex.join(argv))) from None
        except OSError as exc:
            raise DriveError("drive command could not run: %s" % exc) from None
        if proc.returncode != 0:
            raise DriveError("drive command failed (exit %d): %s"
                             % (proc.returncode, (proc.stderr or proc.stdout).strip()[-200:]))
        return Moved(moved_mm=distance_mm)


class PromptMover:
    """No drive command on a real robot: print the move and wait for a person to make it."""

    def __init__(self, say):
        self.say = say

    def move(self, heading_deg, distance_mm):
        t = turn_for(heading_deg)
        self.say("turn the robot %.0f deg %s, then drive it %.0f mm forward; press Enter"
                 % (abs(t), "left" if t >= 0 else "right", distance_mm))
        if not sys.stdin.isatty():
            raise BadInput("no --drive command and no terminal to ask: cannot move a real robot")
        sys.stdin.readline()
        return Moved(moved_mm=distance_mm)


def supports(sol, arriving=False):
    """``(True, None)`` when the solution's match supports moving on its answer (or, ``arriving``,
    ending the loop on it), else ``(False, why)``."""
    unc = sol.uncertainty
    used = unc.get("pairs_used") or 0
    need = ARRIVE_MIN_PAIRS if arriving else MIN_PAIRS_USED
    if used < need:
        return False, "only %d matched pair(s) carry the answer (%s needs %d)" % (
            used, "arrival" if arriving else "a move", need)
    sigma = unc.get("l_sigma_mm")
    limit = ARRIVE_MAX_L_SIGMA_MM if arriving else MAX_SIGMA_FRACTION * sol.l_mm
    if sigma is None or not math.isfinite(sigma) or sigma > limit:
        return False, "the pairs leave a large residual (distance uncertainty %s mm, at most " \
                      "%.0f mm)" % ("?" if sigma is None else "%.0f" % sigma, limit)
    agreement = unc.get("agreement") or 0.0
    if arriving and agreement < ARRIVE_MIN_AGREEMENT:
        return False, "the matched pairs disagree (agreement %.2f, arrival needs %.2f)" % (
            agreement, ARRIVE_MIN_AGREEMENT)
    return True, None


def home_to(dev, name, target_scan, mover, tolerance_mm=20.0, max_steps=8, mode=DEFAULT_MODE,
            say=lambda msg: None, first_scan=None, first_rotation=None):
    """Home to the place ``name`` (its ``target_scan``) from wherever the robot is; → HomingRun.

    Arrival needs both an estimated distance within ``tolerance_mm`` and a match that supports it
    (``supports``); a scan whose match does not support its answer stops the loop as "lost",
    whatever distance it claims. A move that bumps into an obstacle is reported and the loop goes on
    from where the robot stopped. ``first_scan``, a scan just taken here (e.g. to locate the
    robot), is the loop's first scan instead of a new one; ``first_rotation`` (a
    ``rotation.Rotation``: the turn known from elsewhere) is given to its solve.
    """
    target_xy = target_scan.true_position_mm()
    steps = []
    for i in range(1, max_steps + 1):
        if i == 1 and first_scan is not None:
            current = first_scan
        else:
            with progress.stage("step %d" % i):  # its scan's bar: "step 2: scan 25%"
                current = take_scan(dev)[0]
        sol = solve(target_scan, current, mode=mode, details=False,
                    rotation=first_rotation if i == 1 else None)
        pose = current.true_pose()
        true_vector = scan_truth(target_scan, current)  # in the target scan's frame, as sol's
        truth = None if true_vector is None else true_vector[0]
        # the direction home in the current scan's frame (α + 180° − φ); φ is the rotation of the
        # current frame against the target's (None only when there is no answer)
        rotation = sol.rotation_deg
        step = Step(step=i, answerable=sol.answerable, l_mm=sol.l_mm, alpha_deg=sol.alpha_deg,
                    home_heading_deg=sol.home_heading_deg, uncertainty=dict(sol.uncertainty),
                    rotation_deg=rotation, pose=pose, true_error_mm=truth,
                    true_alpha_deg=None if true_vector is None else true_vector[1])
        steps.append(step)
        truth_text = "" if truth is None else " (truth: %.0f mm)" % truth
        if not sol.answerable:
            say("step %d: no answer (%s)%s" % (i, sol.reason, truth_text))
            return _finish(dev, name, False, "no answer: %s" % sol.reason, steps, target_xy)
        arriving = sol.l_mm <= tolerance_mm
        ok, why = supports(sol, arriving=arriving)
        if ok and not arriving and sol.home_heading_deg is None:
            ok, why = False, "the answer gives no direction (%.0f mm, too close to tell)" % sol.l_mm
        if not ok:
            say("step %d: lost: %s%s" % (i, why, truth_text))
            return _finish(dev, name, False, "lost: %s" % why, steps, target_xy, lost=True)
        if sol.home_heading_deg is not None:
            step.turn_deg = turn_for(sol.home_heading_deg)
        if sol.home_heading_deg is None:
            home = "here"
        else:
            home = "turned %+.1f deg; home: turn %.1f deg %s, drive %.0f mm" % (
                turn_for(rotation), abs(step.turn_deg), "left" if step.turn_deg >= 0 else "right", sol.l_mm)
        say("step %d: %.0f mm%s from %s; %s%s" % (
            i, sol.l_mm, "" if sol.alpha_deg is None else " at %.1f deg" % sol.alpha_deg, name,
            home, truth_text))
        if arriving:
            return _finish(dev, name, True, "within %.0f mm" % tolerance_mm, steps, target_xy)
        moved = mover.move(sol.home_heading_deg, sol.l_mm)
        step.moved_mm = moved.moved_mm
        step.bumped = moved.bumped
        if moved.bumped:
            say("step %d: bumped into an obstacle after %.0f mm of %.0f mm" % (
                i, moved.moved_mm, sol.l_mm))
    return _finish(dev, name, False, "step limit (%d) reached" % max_steps, steps, target_xy)


def _finish(dev, name, arrived, reason, steps, target_xy, lost=False):
    run = HomingRun(place=name, arrived=arrived, reason=reason, steps=steps, lost=lost)
    if dev.info.get("board") == "virtual":
        run.final_pose, _ = dev.pose()
        if target_xy is not None:
            run.final_true_distance_mm = math.dist(run.final_pose[:2], target_xy)
    return run
