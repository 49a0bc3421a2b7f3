"""``homing demo [--out DIR] [--mode M] [--json]``: the whole job on a fresh virtual board.

Flash the board, record the target place, move 67 cm at 244° (the paper's experiment, §IV), scan,
compare the paper's three modes pair by pair (like its Table 1), home step by step, and draw the
pictures: the profiles with their features (Figs. 3–4), the matched pairs, one pair's fuzzy inputs
and outputs (Figs. 6–7) and the homing path on the world map.
"""

import sys

from omnihoming import fw  # noqa: F401  (registers omnihoming_fw)
from omnihoming import plots
from omnihoming.acquire import take_scan
from omnihoming.homing import DEFAULT_MODE, VirtualMover, home_to
from omnihoming.link.session import Device
from omnihoming.method.solve import solve
from omnihoming.places import PlaceLibrary
from omnihoming.report import paper_table
from omnihoming.rig.flash import flash
from omnihoming.rig.virtual import VirtualBoard, default_world
from omnihoming.scanfile import parse_scan, save_scan, scan_to_doc
from omnihoming_fw.boards.virtual.world import World


def add_arguments(p):
    p.add_argument("--out", metavar="DIR", default="demo-out",
                   help="where the pictures, scans and the demo's place library go (default: demo-out)")
    p.add_argument("--mode", default=None,
                   help="solver mode for homing (default: that of 'homing go')")
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout at the end")


def _say(msg):
    print("demo: %s" % msg, file=sys.stderr)


def run(args):
    import json
    import math
    from pathlib import Path

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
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
    try:
        report = flash(device, say=lambda m: _say("flash: " + m) if not m.startswith(("Up to date", "updated")) else None)
        _say("flashed: %d updated, %d up to date, verified" % (len(report.updated), len(report.up_to_date)))
        with Device(device) as dev:
            dev.pose(set_mm=(round(target_xy[0]), round(target_xy[1])))
            target, _ = take_scan(dev, raw=True)
            with PlaceLibrary(out / "demo-places.sqlite") as lib:
                lib.put("target", scan_to_doc(target), note="homing demo", replace=True)
                target = parse_scan(lib.get("target").scan_dict(), path="place 'target'")
            _say("recorded 'target' at %s: %d features" % (target_xy, len(target.features)))

            dev.pose(set_mm=current_xy)
            current, _ = take_scan(dev, raw=True)
            _say("moved to the current place %s (67 cm at 244 deg): %d features"
                 % (current_xy, len(current.features)))
            save_scan(out / "target.json", target)
            save_scan(out / "current.json", current)

            print("\n== The paper's Table 1, on the virtual board ==")
            paper_table(target, current, sys.stdout)
            sol = solve(target, current, mode="fuzzy")

            print("\n== Homing to 'target' (mode %s) ==" % mode)
            run_ = home_to(dev, "target", target, VirtualMover(dev), mode=mode,
                           say=lambda m: print("  " + m))
            print("  %s after %d step(s): %s; truth: %.0f mm from the place"
                  % ("arrived" if run_.arrived else "stopped", len(run_.steps), run_.reason,
                     run_.final_true_distance_mm))
    finally:
        board.stop()

    pictures = {
        "profiles": out / "profiles.png",
        "matches": out / "matches.png",
        "pair_fuzzy": out / "pair-fuzzy.png",
        "path": out / "homing-path.png",
    }
    _say("drawing pictures")
    plots.plot_profiles(target, current, pictures["profiles"])
    pairs = ([p.current for p in sol.pairs], [p.target for p in sol.pairs])
    plots.plot_matches(target, current, pairs, pictures["matches"])
    if sol.pairs:
        best = max(sol.pairs, key=lambda p: p.weight).to_json()
        plots.plot_pair_fuzzy(best, pictures["pair_fuzzy"],
                              title="pair (%d, %d): fuzzy inputs and exact α-cut outputs"
                              % (best["current"], best["target"]))
    else:
        pictures.pop("pair_fuzzy")
    poses = [s.pose_mm for s in run_.steps if s.pose_mm] + [run_.final_pose_mm]
    estimates = [(s.l_mm, s.alpha_deg) for s in run_.steps]
    plots.plot_path(world, target_xy, current_xy, poses, pictures["path"], estimates)
    print("\npictures:")
    for name, path in pictures.items():
        print("  %-11s %s" % (name, path))
    print("scans: %s, %s; place library: %s" % (out / "target.json", out / "current.json",
                                                out / "demo-places.sqlite"))
    if args.json:
        print(json.dumps({"solution": sol.to_json(), "homing": run_.as_dict(),
                          "pictures": {k: str(v) for k, v in pictures.items()}}, sort_keys=True))
    return 0 if run_.arrived else 3
