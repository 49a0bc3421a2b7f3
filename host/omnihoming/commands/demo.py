"""``homing demo [-o DIR] [--mode M] [--json]``: the whole job on a fresh virtual board.

Flash the board, record the target place (heading 0), move 67 cm at 244° (the paper's experiment,
§IV), scan, compare the paper's three modes pair by pair (like its Table 1), home step by step, and
draw the pictures: the profiles with their features (Figs. 3–4), the matched pairs, one pair's fuzzy
inputs and outputs (Figs. 6–7) and the homing path on the world map. Then the same 67 cm at 244°
with the robot turned by TURNED_DEG (the paper assumes it never turns): its table, its homing (the
virtual robot turns in place and drives) and its pictures.
"""

#: The robot's heading at the turned experiment's start (degrees ccw; the target was recorded at 0).
TURNED_DEG = 90.0

import sys

from omnihoming import plots
from omnihoming.acquire import take_scan
from omnihoming.errors import BadInput, error_for_os_error
from omnihoming.fw import World
from omnihoming.homing import DEFAULT_MODE, VirtualMover, home_to
from omnihoming.link.session import Device
from omnihoming.method.solve import MODES, solve
from omnihoming.places import PlaceLibrary
from omnihoming.report import paper_table
from omnihoming.rig.flash import flash
from omnihoming.rig.virtual import VirtualBoard, default_world
from omnihoming.scanfile import parse_scan, save_scan, scan_to_doc


def add_arguments(p):
    p.add_argument("-o", "--output", "--out", dest="out", metavar="DIR", default="demo-out",
                   help="where the pictures, scans and the demo's place library go (default: demo-out)")

    p.add_argument("--mode", default=None, choices=MODES,
                   help="solver mode for homing (default: that of 'homing go')")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout at the end")


def _say(msg):
    print("demo: %s" % msg, file=sys.stderr)


def _output_dir(path):
    """--out as a writable directory (made if missing), refused before the demo starts."""
    import os
    from pathlib import Path

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise BadInput("--out %s: exists and is not a directory" % out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise error_for_os_error(exc, "--out: cannot make the directory") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise BadInput("--out %s: the directory is not writable" % out)
    return out


def run(args):
    import json
    import math

    out = _output_dir(args.out)
    world_path = default_world()
    world = World.load(str(world_path))
    target_xy = tuple(world.places["target"])
    # The paper's experiment: the current place is l = 67 cm from the target at α = 244°.
    current_xy = (round(target_xy[0] + 670.0 * math.cos(math.radians(244.0))),
                  round(target_xy[1] + 670.0 * math.sin(math.radians(244.0))))
    mode = args.mode or DEFAULT_MODE

    board = VirtualBoard(world=world_path)
    device = board.start()
    _say("virtual board on %s (world %s)" % (device, world_path.name))
    runs = {}
    try:
        report = flash(device, say=lambda m: _say("flash: " + m) if not m.startswith(("Up to date", "updated")) else None)
        _say("flashed: %d updated, %d up to date, verified" % (len(report.updated), len(report.up_to_date)))
        with Device(device) as dev:
            dev.pose(set_to=(target_xy[0], target_xy[1], 0.0))
            target, _ = take_scan(dev, raw=True)
            with PlaceLibrary(out / "demo-places.sqlite") as lib:
                lib.put("target", scan_to_doc(target), note="homing demo", replace=True)
                target = parse_scan(lib.get("target").scan_dict(), path="place 'target'")
            _say("recorded 'target' at %s, heading 0: %d features"
                 % (target_xy, len(target.features)))
            save_scan(out / "target.json", target)
            for key, heading, title in (
                    ("paper", 0.0, "The paper's Table 1, on the virtual board"),
                    ("turned", TURNED_DEG, "The same 67 cm at 244 deg, the robot turned %g deg"
                     % TURNED_DEG)):
                dev.pose(set_to=(current_xy[0], current_xy[1], heading))
                current, _ = take_scan(dev, raw=True)
                _say("moved to the current place %s (67 cm at 244 deg), heading %g: %d features"
                     % (current_xy, heading, len(current.features)))
                name = "current.json" if key == "paper" else "current-turned.json"
                save_scan(out / name, current)
                print("\n== %s ==" % title)
                paper_table(target, current, sys.stdout)
                sol = solve(target, current, mode="fuzzy")
                print("\n== Homing to 'target' from heading %g (mode %s) ==" % (heading, mode))
                run_ = home_to(dev, "target", target, VirtualMover(dev), mode=mode,
                               say=lambda m: print("  " + m))
                print("  %s after %d scan(s): %s; truth: %.0f mm from the place"
                      % ("arrived" if run_.arrived else "stopped", len(run_.steps), run_.reason,
                         run_.final_true_distance_mm))
                runs[key] = (current, sol, run_, heading, name)
    finally:
        board.stop()

    _say("drawing pictures")
    pictures = {}
    for key, (current, sol, run_, heading, _name) in runs.items():
        suffix = "" if key == "paper" else "-turned"
        pics = {"profiles": out / ("profiles%s.png" % suffix),
                "matches": out / ("matches%s.png" % suffix),
                "pair_fuzzy": out / ("pair-fuzzy%s.png" % suffix),
                "path": out / ("homing-path%s.png" % suffix)}
        plots.plot_profiles(target, current, pics["profiles"])
        pairs = ([p.current for p in sol.pairs], [p.target for p in sol.pairs])
        plots.plot_matches(target, current, pairs, pics["matches"])
        if sol.pairs:
            best = max(sol.pairs, key=lambda p: p.weight).to_json()
            plots.plot_pair_fuzzy(best, pics["pair_fuzzy"],
                                  title="pair (%d, %d): fuzzy inputs and exact α-cut outputs"
                                  % (best["current"], best["target"]))
        else:
            pics.pop("pair_fuzzy")
        poses = [s.pose for s in run_.steps if s.pose] + [run_.final_pose]
        estimates = [(s.l_mm, s.alpha_deg) for s in run_.steps]
        plots.plot_path(world, target_xy, current_xy, poses, pics["path"], estimates,
                        title="homing on the virtual board's world, start heading %g deg" % heading)
        pictures.update({k + suffix.replace("-", "_"): v for k, v in pics.items()})
    print("\npictures:")
    for name, path in pictures.items():
        print("  %-18s %s" % (name, path))
    print("scans: %s; place library: %s" % (
        ", ".join(str(out / n) for n in ["target.json"] + [r[4] for r in runs.values()]),
        out / "demo-places.sqlite"))
    if args.json:
        paper, turned = runs["paper"], runs["turned"]
        print(json.dumps({"solution": paper[1].to_json(), "homing": paper[2].as_dict(),
                          "turned": {"heading_deg": turned[3], "solution": turned[1].to_json(),
                                     "homing": turned[2].as_dict()},
                          "pictures": {k: str(v) for k, v in pictures.items()}}, sort_keys=True))
    return 0 if all(r[2].arrived for r in runs.values()) else 3
