"""``homing demo [-o DIR] [--mode M] [--json]``: the whole job on a fresh virtual board.

Flash the board, record the target place (heading 0), move 67 cm at 244° (the paper's experiment,
§IV), scan, compare the paper's three modes pair by pair (like its Table 1), home step by step, and
draw the pictures: the profiles with their features (Figs. 3–4), the solve (the pairs matched and
set aside, the answer and its uncertainty: what ``homing solve --plot`` draws), one pair's fuzzy
inputs and outputs (Figs. 6–7) and the homing path on the world map (``homing go --plot``). Then
the same 67 cm at 244° with the robot turned by TURNED_DEG (the paper assumes it never turns): its
table, its homing (the virtual robot turns in place and drives) and its pictures.

The stages, in order: ``output_dir``, ``layout`` (the world and the two places), ``record_target``,
``experiment`` (once aligned, once turned), ``draw`` and ``summary``.
"""

import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from omnihoming import plots, progress
from omnihoming.acquire import take_scan
from omnihoming.errors import BadInput, error_for_os_error
from omnihoming.fw import World
from omnihoming.homing import DEFAULT_MODE, VirtualMover, home_to
from omnihoming.method.solve import MODES, solve
from omnihoming.places import PlaceLibrary
from omnihoming.report import paper_table
from omnihoming.rig import connect
from omnihoming.rig.flash import flash
from omnihoming.rig.virtual import default_world
from omnihoming.scanfile import save_scan

#: The robot's heading at the turned experiment's start (degrees ccw; the target was recorded at 0).
TURNED_DEG = 90.0
#: The paper's experiment: the current place is l = 67 cm from the target at α = 244°.
PAPER_L_MM, PAPER_ALPHA_DEG = 670.0, 244.0
#: The two experiments: key (the pictures' suffix), start heading, the table's title.
EXPERIMENTS = (("paper", 0.0, "The paper's Table 1, on the virtual board"),
               ("turned", TURNED_DEG, "The same 67 cm at 244 deg, the robot turned %g deg" % TURNED_DEG))


def add_arguments(p):
    p.add_argument("-o", "--output", "--out", dest="out", metavar="DIR", default="demo-out",
                   help="where the pictures, scans and the demo's place library go (default: demo-out)")

    p.add_argument("--mode", default=None, choices=MODES,
                   help="solver mode for homing (default: that of 'homing go')")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout at the end")


def _say(msg):
    print("demo: %s" % msg, file=sys.stderr)


@dataclass
class Experiment:
    """One experiment's results: the current scan, the paper-mode solve, the homing run."""

    key: str
    heading_deg: float
    current: object  # scanfile.Scan
    solution: object  # method.solve.Solution (mode fuzzy)
    run: object  # homing.HomingRun
    scan_file: str


def output_dir(path):
    """--out as a writable directory (made if missing), refused before the demo starts;
    → (the directory, whether this call made it)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise BadInput("--out %s: exists and is not a directory" % out)
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise error_for_os_error(exc, "--out: cannot make the directory") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise BadInput("--out %s: the directory is not writable" % out)
    return out, made


def layout():
    """The default world (path and model), the target place and the paper's current place."""
    world_path = default_world()
    world = World.load(str(world_path))
    target_xy = tuple(world.places["target"])
    a = math.radians(PAPER_ALPHA_DEG)
    current_xy = (round(target_xy[0] + PAPER_L_MM * math.cos(a)),
                  round(target_xy[1] + PAPER_L_MM * math.sin(a)))
    return world_path, world, target_xy, current_xy


def record_target(dev, out, target_xy):
    """Scan at the target place (heading 0), store it as 'target' in the demo's library and as
    target.json; → the stored scan, read back as every command reads a place."""
    dev.pose(set_to=(target_xy[0], target_xy[1], 0.0))
    target, _ = take_scan(dev, raw=True)
    with PlaceLibrary(out / "demo-places.sqlite") as lib:
        lib.record("target", target, note="homing demo", replace=True)
        target = lib.scan("target")
    _say("recorded 'target' at %s, heading 0: %d features" % (target_xy, len(target.features)))
    save_scan(out / "target.json", target)
    return target


def experiment(dev, out, target, current_xy, key, heading, title, mode):
    """Move to the current place at ``heading``, scan, print the paper's table, home; → Experiment."""
    dev.pose(set_to=(current_xy[0], current_xy[1], heading))
    current, _ = take_scan(dev, raw=True)
    _say("moved to the current place %s (67 cm at 244 deg), heading %g: %d features"
         % (current_xy, heading, len(current.features)))
    name = "current.json" if key == "paper" else "current-%s.json" % key
    save_scan(out / name, current)
    print("\n== %s ==" % title)
    paper_table(target, current, sys.stdout)
    sol = solve(target, current, mode="fuzzy")
    print("\n== Homing to 'target' from heading %g (mode %s) ==" % (heading, mode))
    run = home_to(dev, "target", target, VirtualMover(dev), mode=mode, say=lambda m: print("  " + m))
    print("  %s after %d scan(s): %s; truth: %.0f mm from the place"
          % ("arrived" if run.arrived else "stopped", len(run.steps), run.reason,
             run.final_true_distance_mm))
    return Experiment(key, heading, current, sol, run, name)


def draw(out, world, target, experiments):
    """Each experiment's four pictures, drawn by the functions the commands' ``--plot`` use (and
    the paper's figures); → {name: path}."""
    _say("drawing pictures")
    pictures = {}
    for e in experiments:
        suffix = "" if e.key == "paper" else "-" + e.key
        pics = {"profiles": out / ("profiles%s.png" % suffix),
                "solution": out / ("solution%s.png" % suffix),
                "pair_fuzzy": out / ("pair-fuzzy%s.png" % suffix),
                "path": out / ("homing-path%s.png" % suffix)}
        plots.plot_profiles(target, e.current, pics["profiles"])
        plots.plot_solution(target, e.current, e.solution, pics["solution"],
                            title="the paper's fuzzy solve, heading %g" % e.heading_deg)
        if e.solution.pairs:
            best = max(e.solution.pairs, key=lambda p: p.weight).to_json()
            plots.plot_pair_fuzzy(best, pics["pair_fuzzy"],
                                  title="pair (%d, %d): fuzzy inputs and exact α-cut outputs"
                                  % (best["current"], best["target"]))
        else:
            pics.pop("pair_fuzzy")
        plots.plot_homing([(target, e.run)], pics["path"], world=world,
                          title="homing on the virtual board's world, start heading %g deg"
                          % e.heading_deg)
        pictures.update({k + suffix.replace("-", "_"): v for k, v in pics.items()})
    return pictures


def summary(out, experiments, pictures, as_json):
    """Where the pictures and files are; with ``as_json`` the JSON summary."""
    print("\npictures:")
    for name, path in pictures.items():
        print("  %-18s %s" % (name, path))
    print("scans: %s; place library: %s" % (
        ", ".join(str(out / n) for n in ["target.json"] + [e.scan_file for e in experiments]),
        out / "demo-places.sqlite"))
    if as_json:
        by = {e.key: e for e in experiments}
        paper, turned = by["paper"], by["turned"]
        print(json.dumps({"solution": paper.solution.to_json(), "homing": paper.run.as_dict(),
                          "turned": {"heading_deg": turned.heading_deg,
                                     "solution": turned.solution.to_json(),
                                     "homing": turned.run.as_dict()},
                          "pictures": {k: str(v) for k, v in pictures.items()}}, sort_keys=True))


#: The demo's stages as its progress names them ("demo 3/5: step 2: scan").
STAGES = ["flash", "record the target"] + ["experiment %s" % e[0] for e in EXPERIMENTS] + ["pictures"]


def _stage(name):
    """Say which stage starts and label its progress (its scans, its homing steps) with it."""
    label = "demo %d/%d" % (STAGES.index(name) + 1, len(STAGES))
    _say("%s: %s" % (label, name))
    return progress.stage(label)


def run(args):
    out, made = output_dir(args.out)
    try:
        world_path, world, target_xy, current_xy = layout()
        mode = args.mode or DEFAULT_MODE
        with connect.board("virtual", world=world_path, session=False) as b:
            _say("virtual board on %s (world %s)" % (b.port, world_path.name))
            with _stage("flash"):
                report = flash(b.port, say=lambda m: _say("flash: " + m)
                               if not m.startswith(("Up to date", "updated")) else None)
            _say("flashed: %d updated, %d up to date, verified"
                 % (len(report.updated), len(report.up_to_date)))
            dev = b.connect()
            with _stage("record the target"):
                target = record_target(dev, out, target_xy)
            experiments = []
            for key, heading, title in EXPERIMENTS:
                with _stage("experiment %s" % key):
                    experiments.append(experiment(dev, out, target, current_xy, key, heading,
                                                  title, mode))
    except BaseException:
        if made and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # a demo that failed before writing anything leaves no empty --out
        raise
    with _stage("pictures"):
        pictures = draw(out, world, target, experiments)
    summary(out, experiments, pictures, args.json)
    return 0 if all(e.run.arrived for e in experiments) else 3
