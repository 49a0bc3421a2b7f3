"""The homing loop: scan, solve against a stored place, move, until within tolerance.

Paper §2: the whole task is an iteration of local homing. Each step scans where the robot is,
solves the vector (l, α) from the place to here, and moves l towards α + 180°. The loop ends when
the estimated distance is within ``tolerance_mm`` (arrived), when the step limit is reached, or when
the scans cannot support an answer. A route is a chain of such loops through stored places.

Moving is a ``Mover``: on the virtual board it sets the simulated robot's pose (with seeded
odometry error, as wheels have); on a real robot it runs a configured drive command, or prints the
move for a person to make.
"""

import math
import random
import shlex
import subprocess
import sys
from dataclasses import dataclass, field

from omnihoming.acquire import take_scan
from omnihoming.errors import BadInput, DeviceError
from omnihoming.method.geometry import errors_vs_places
from omnihoming.method.solve import solve

#: The solver mode for homing: ``robust`` (fuzzy pairs fused as vectors, outliers down-weighted)
#: rather than the paper's ``fuzzy``. The paper's distance l̃ has a support that starts at 0 near a
#: place, so its centre of area cannot come near 0: ``fuzzy`` stalls some 40 mm short of the place
#: (estimates ~70 mm at 13-40 mm truth on the default world), while ``robust`` converges
#: (12 mm estimated at 13 mm truth). docs/CALIBRATION.md has the short-baseline figures.
DEFAULT_MODE = "robust"


@dataclass
class Step:
    """One iteration: where the robot was (truth, virtual only), what the solver said, the move."""

    step: int
    answerable: bool
    l_mm: float | None
    alpha_deg: float | None
    home_heading_deg: float | None
    uncertainty: dict
    moved_mm: float = 0.0
    pose_mm: tuple | None = None  # the true pose before the move (virtual board)
    true_error_mm: float | None = None  # |place - pose| (virtual board)

    def as_dict(self):
        out = {"step": self.step, "answerable": self.answerable, "l_mm": _r(self.l_mm),
               "alpha_deg": _r(self.alpha_deg), "home_heading_deg": _r(self.home_heading_deg),
               "uncertainty": self.uncertainty, "moved_mm": _r(self.moved_mm)}
        if self.pose_mm is not None:
            out["pose"] = {"x_mm": self.pose_mm[0], "y_mm": self.pose_mm[1]}
            out["true_distance_mm"] = _r(self.true_error_mm)
        return out


@dataclass
class HomingRun:
    place: str
    arrived: bool
    reason: str
    steps: list = field(default_factory=list)
    final_pose_mm: tuple | None = None
    final_true_distance_mm: float | None = None

    def as_dict(self):
        out = {"place": self.place, "arrived": self.arrived, "reason": self.reason,
               "steps": [s.as_dict() for s in self.steps]}
        if self.final_pose_mm is not None:
            out["final_pose"] = {"x_mm": self.final_pose_mm[0], "y_mm": self.final_pose_mm[1]}
            out["final_true_distance_mm"] = _r(self.final_true_distance_mm)
        return out


def _r(v, nd=2):
    return None if v is None else round(float(v), nd)


class VirtualMover:
    """Moves the virtual robot by setting its pose, with seeded odometry error.

    ``noise_frac`` of the distance (1σ, along and across the move) models wheel slip and heading
    error; 0 moves exactly. The robot's heading is fixed (paper §2.1), so a move is a translation.
    """

    def __init__(self, dev, noise_frac=0.03, seed=7):
        self.dev = dev
        self.noise_frac = float(noise_frac)
        self.rng = random.Random(seed)

    def move(self, heading_deg, distance_mm):
        x, y = self.dev.pose()
        along = distance_mm * (1.0 + self.rng.gauss(0.0, self.noise_frac))
        across = distance_mm * self.rng.gauss(0.0, self.noise_frac)
        h = math.radians(heading_deg)
        nx = x + along * math.cos(h) - across * math.sin(h)
        ny = y + along * math.sin(h) + across * math.cos(h)
        self.dev.pose(set_mm=(int(round(nx)), int(round(ny))))


class CommandMover:
    """Runs a drive command for each move: ``{heading_deg}`` and ``{distance_mm}`` are filled in."""

    def __init__(self, template, say):
        if "{heading_deg" not in template or "{distance_mm" not in template:
            raise BadInput("--drive %r must contain {heading_deg} and {distance_mm}" % template)
        self.template = template
        self.say = say

    def move(self, heading_deg, distance_mm):
        cmd = self.template.format(heading_deg="%.1f" % heading_deg, distance_mm="%.0f" % distance_mm)
        self.say("drive: %s" % cmd)
        proc = subprocess.run(shlex.split(cmd), capture_output=True, text=True)
        if proc.returncode != 0:
            raise DeviceError("drive command failed (exit %d): %s"
                              % (proc.returncode, (proc.stderr or proc.stdout).strip()[-200:]))


class PromptMover:
    """No drive command on a real robot: print the move and wait for a person to make it."""

    def __init__(self, say):
        self.say = say

    def move(self, heading_deg, distance_mm):
        self.say("move the robot %.0f mm towards %.1f deg, then press Enter" % (distance_mm, heading_deg))
        if not sys.stdin.isatty():
            raise BadInput("no --drive command and no terminal to ask: cannot move a real robot")
        sys.stdin.readline()


def home_to(dev, name, target_scan, mover, tolerance_mm=20.0, max_steps=8, mode=DEFAULT_MODE,
            say=lambda msg: None):
    """Home to the place ``name`` (its ``target_scan``) from wherever the robot is; → HomingRun."""
    target_xy = target_scan.true_position_mm()
    steps = []
    for i in range(1, max_steps + 1):
        current, _stats = take_scan(dev)
        sol = solve(target_scan, current, mode=mode, details=False)
        pose = current.true_position_mm()
        truth = math.dist(pose, target_xy) if pose and target_xy else None
        step = Step(step=i, answerable=sol.answerable, l_mm=sol.l_mm, alpha_deg=sol.alpha_deg,
                    home_heading_deg=sol.home_heading_deg, uncertainty=dict(sol.uncertainty),
                    pose_mm=pose, true_error_mm=truth)
        steps.append(step)
        if not sol.answerable:
            say("step %d: no answer (%s)" % (i, sol.reason))
            return _finish(dev, name, False, "no answer: %s" % sol.reason, steps, target_xy)
        say("step %d: %.0f mm at %s deg from %s%s" % (
            i, sol.l_mm, "-" if sol.alpha_deg is None else "%.1f" % sol.alpha_deg, name,
            "" if truth is None else " (truth: %.0f mm)" % truth))
        if sol.l_mm <= tolerance_mm:
            return _finish(dev, name, True, "within %.0f mm" % tolerance_mm, steps, target_xy)
        if sol.home_heading_deg is None:  # "here": closer than the uncertainty, no direction
            return _finish(dev, name, False, "within the uncertainty of %s (%.0f mm) but no direction"
                           % (name, sol.l_mm), steps, target_xy)
        mover.move(sol.home_heading_deg, sol.l_mm)
        step.moved_mm = sol.l_mm
    return _finish(dev, name, False, "step limit (%d) reached" % max_steps, steps, target_xy)


def _finish(dev, name, arrived, reason, steps, target_xy):
    run = HomingRun(place=name, arrived=arrived, reason=reason, steps=steps)
    if dev.info.get("board") == "virtual":
        run.final_pose_mm = dev.pose()
        if target_xy is not None:
            run.final_true_distance_mm = math.dist(run.final_pose_mm, target_xy)
    return run


def errors_for(solution, target_scan, current_scan):
    """(distance error mm, bearing error deg) against the scans' true poses, or None."""
    if not solution.answerable:
        return None
    return errors_vs_places(solution.l_mm, solution.alpha_deg, target_scan.true_position_mm(),
                            current_scan.true_position_mm())
