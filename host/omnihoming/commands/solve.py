"""``homing solve TARGET CURRENT [--mode MODE] [--rotation DEG[,SIGMA]] [--json] [--table]``: the
homing vector of two scans.

Prints the vector from the target place to the current place (l, α, in the target scan's frame),
the rotation φ of the current scan against the target's, the heading to drive home in the current
scan's frame (α + 180° − φ), its uncertainty, and the same in words ("turn 35° left, then drive
668 mm"). ``--json`` prints one object (docs/METHOD.md "CLI contract"); ``--table``
a table shaped like the paper's Table 1 (every matched pair in the three paper modes, the final
solutions, and errors when both files carry a true pose in ``meta.pose``). ``--rotation`` gives the
turn when it is known from elsewhere (``0`` for a robot that keeps its heading). A pair set that cannot
support an answer is reported as such (exit 0, ``answerable: false``); unusable files exit 2.
"""

import json
import sys
from pathlib import Path

from omnihoming import plots
from omnihoming.commands._common import add_plot, add_rotation, check_plot, draw
from omnihoming.method.solve import MODES, estimate_rotation, solve
from omnihoming.report import home_words, paper_table, scan_true_rotation, scan_truth, shown_deg
from omnihoming.scanfile import load_scan


def add_arguments(p):
    p.add_argument("target", metavar="TARGET", help="omniscan/1 file scanned at the target place")
    p.add_argument("current", metavar="CURRENT", help="omniscan/1 file scanned at the current place")
    p.add_argument("--mode", choices=MODES, default="fuzzy",
                   help="fuzzy (default, paper §3), singleton, measured (crisp eq. 3.1), "
                        "or robust (fuzzy inputs fused as vectors by robust least squares)")
    add_rotation(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--table", action="store_true",
                   help="print a table like the paper's Table 1 (pairs in the three paper modes)")
    add_plot(p, "the solve (both scans, the matched pairs, those set aside, the homing vector "
                "with its uncertainty; the --mode answer)")


def _fmt(v, spec):
    return "-" if v is None else spec % v


def run(args):
    check_plot(args)
    target = load_scan(args.target)
    current = load_scan(args.current)
    out = sys.stdout
    rot = estimate_rotation(target, current, prior=args.rotation)
    if args.table:
        paper_table(target, current, out, rotation=rot)
        if args.plot:
            _draw(args, target, current, solve(target, current, args.mode, rotation=rot))
        return 0
    sol = solve(target, current, args.mode, rotation=rot)
    _print(args, target, current, sol, out)
    _draw(args, target, current, sol)
    return 0


def _draw(args, target, current, sol):
    draw(args, plots.plot_solution, target, current, sol,
         title="solve %s (%s)" % (Path(args.current).name, sol.mode))


def _print(args, target, current, sol, out):
    if args.json:
        doc = sol.to_json()
        truth = scan_truth(target, current)
        doc["in_words"] = home_words(sol)
        if truth is not None:
            doc["truth"] = {"l_mm": round(truth[0], 4),
                            "alpha_deg": None if truth[1] is None else round(truth[1], 4)}
            true_rot = scan_true_rotation(target, current)
            if true_rot is not None:
                doc["truth"]["rotation_deg"] = round(true_rot, 4)
        json.dump(doc, out)
        out.write("\n")
        return
    if not sol.answerable:
        print("no answer: %s (%d pairs matched of %d current / %d target features)"
              % (sol.reason, sol.uncertainty["pairs_matched"], sol.n_current, sol.n_target), file=out)
        return
    u = sol.uncertainty
    sigma = "" if u["l_sigma_mm"] is None else " ± %.1f" % u["l_sigma_mm"]
    if sol.here:
        print("mode %s: here, l = %.1f mm%s: the places coincide within the uncertainty, no bearing"
              "  (rotation %.2f° ± %.2f°, %d pairs)"
              % (sol.mode, sol.l_mm, sigma, shown_deg(sol.rotation_deg, 2), sol.rotation.sigma_deg,
                 u["pairs_matched"]), file=out)
        return
    print("mode %s: l = %.1f mm%s, α = %.2f° ± %s, rotation %.2f° ± %.2f°, home heading %.2f°"
          "  (%d pairs)"
          % (sol.mode, sol.l_mm, sigma, shown_deg(sol.alpha_deg, 2),
             _fmt(u["alpha_sigma_deg"], "%.2f"), shown_deg(sol.rotation_deg, 2),
             sol.rotation.sigma_deg, shown_deg(sol.home_heading_deg, 2), u["pairs_matched"]),
          file=out)
    print(home_words(sol), file=out)
