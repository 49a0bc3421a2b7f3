"""Homing trials on one virtual board: `go` from random starts, as many times as asked.

    .venv/bin/python tools/go_trials.py headings          # 8 starts 0.4-1.5 m away, random headings
    .venv/bin/python tools/go_trials.py starts            # 20 starts 0.3-2 m away (random headings)
    .venv/bin/python tools/go_trials.py starts --trials 40 --seed 3 --json
    .venv/bin/python tools/go_trials.py starts --heading 0  # every start facing the place's way

The place is recorded at the default world's target, heading 0. Each start is drawn uniformly in
distance and bearing around it, with a uniform heading in [0, 360); the board is asked to put the
robot there (``pose --set``'s request) and a start it refuses — inside an obstacle or outside the
room — is counted and drawn again. Then what ``homing go`` does runs: the first scan must find the
place near (``locate.require_near``, as ``go`` asks; ``--no-locate`` skips it), then the loop (the
same ``home_to``, the same virtual differential-drive mover, motion errors at ``--motion-noise``, a
fresh noise seed per trial). Per trial: scans, bumps, arrived / lost / not near / not arrived, and
the true distance at the end.
The summary counts arrivals within ``--within`` mm in at most ``--scans`` scans, and any arrival
claimed farther than ``--within`` from the place (a false arrival). Exit status 0 always.
"""

import argparse
import json
import math
import random
import sys
import tempfile
from pathlib import Path

from omnihoming.acquire import take_scan
from omnihoming.homing import DEFAULT_MODE, VirtualMover, home_to
from omnihoming.link.session import Device
from omnihoming.locate import NotNear, require_near
from omnihoming.places import PlaceLibrary
from omnihoming.rig.virtual import VirtualBoard, default_world
from omnihoming.scanfile import parse_scan, scan_to_doc

EXPERIMENTS = {"headings": (8, 400.0, 1500.0), "starts": (20, 300.0, 2000.0)}


def run(experiment, trials=None, seed=1, noise=1.0, tolerance=20.0, max_steps=8, within=50.0,
        scans=3, mode=DEFAULT_MODE, heading=None, gate=True, say=print):
    n_default, lo, hi = EXPERIMENTS[experiment]
    n = trials or n_default
    rng = random.Random(seed)
    board = VirtualBoard(world=default_world())
    device = board.start()
    out = []
    refused = 0
    lib = PlaceLibrary(Path(tempfile.mkdtemp(prefix="go-trials-")) / "places.sqlite")
    try:
        with Device(device) as dev:
            (tx, ty, _), _ = dev.pose()
            dev.pose(set_to=(tx, ty, 0.0))
            target = parse_scan(scan_to_doc(take_scan(dev)[0]), path="target")
            lib.put("target", scan_to_doc(target))
            for k in range(n):
                while True:
                    d = rng.uniform(lo, hi)
                    b = rng.uniform(0.0, 2.0 * math.pi)
                    h = round(rng.uniform(0.0, 360.0), 2) if heading is None else heading
                    start = (round(tx + d * math.cos(b)), round(ty + d * math.sin(b)), h)
                    _, blocked = dev.pose(set_to=start)
                    if not blocked:
                        break
                    refused += 1
                first = take_scan(dev)[0]
                row = {"start": start, "start_mm": round(math.dist(start[:2], (tx, ty))),
                       "not_near": False}
                try:
                    if gate:
                        require_near(lib, first, "target")
                except NotNear as exc:
                    row.update(arrived=False, lost=False, not_near=True, scans=1, bumps=0,
                               final_mm=row["start_mm"], reason=str(exc))
                else:
                    result = home_to(dev, "target", target,
                                     VirtualMover(dev, noise=noise, seed=seed * 1000 + k),
                                     tolerance_mm=tolerance, max_steps=max_steps, mode=mode,
                                     first_scan=first)
                    row.update(arrived=result.arrived, lost=result.lost, scans=len(result.steps),
                               bumps=result.bumps,
                               final_mm=round(result.final_true_distance_mm, 1),
                               reason=result.reason)
                out.append(row)
                say("%2d start %5d,%5d heading %6.2f (%4d mm): %-12s %d scan(s), %d bump(s), "
                    "ends %.0f mm from the place%s" % (
                        k + 1, start[0], start[1], start[2], row["start_mm"],
                        "arrived" if row["arrived"] else ("lost" if row["lost"] else
                                                          "not near" if row["not_near"] else
                                                          "not arrived"),
                        row["scans"], row["bumps"], row["final_mm"],
                        "" if row["arrived"] else " (%s)" % row["reason"]))
    finally:
        board.stop()
        lib.close()
    good = sum(1 for r in out if r["arrived"] and r["final_mm"] <= within and r["scans"] <= scans)
    false = sum(1 for r in out if r["arrived"] and r["final_mm"] > within)
    summary = {"experiment": experiment, "trials": n, "seed": seed, "motion_noise": noise,
               "heading": heading,
               "refused_starts": refused, "arrived": sum(r["arrived"] for r in out),
               "arrived_within_mm_in_scans": good, "within_mm": within, "max_scans": scans,
               "false_arrivals": false, "lost": sum(r["lost"] for r in out),
               "not_near": sum(r["not_near"] for r in out), "locate_gate": gate,
               "worst_arrival_mm": max([r["final_mm"] for r in out if r["arrived"]], default=None),
               "trials_detail": out}
    return summary


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("experiment", choices=sorted(EXPERIMENTS))
    p.add_argument("--trials", type=int, help="number of starts (default: 8 headings, 20 starts)")
    p.add_argument("--seed", type=int, default=1, help="draws of the starts and of the motion noise")
    p.add_argument("--motion-noise", type=float, default=1.0)
    p.add_argument("--heading", type=float, help="every start faces this way (default: random)")
    p.add_argument("--no-locate", action="store_true",
                   help="skip go's first check that the place is near")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = p.parse_args(argv)
    summary = run(args.experiment, args.trials, args.seed, args.motion_noise, heading=args.heading,
                  gate=not args.no_locate,
                  say=(lambda m: print(m, file=sys.stderr)) if args.json else print)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        print("%s: %d/%d arrived within %.0f mm in <= %d scans; %d false arrival(s); %d lost; "
              "%d not near; %d start(s) refused; worst arrival %s mm" % (
                  summary["experiment"], summary["arrived_within_mm_in_scans"], summary["trials"],
                  summary["within_mm"], summary["max_scans"], summary["false_arrivals"],
                  summary["lost"], summary["not_near"], summary["refused_starts"],
                  summary["worst_arrival_mm"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
