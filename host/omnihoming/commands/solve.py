"""``homing solve TARGET CURRENT [--mode MODE] [--json] [--table]``: the homing vector of two scans.

Prints the vector from the target place to the current place (l, α, in the target scan's frame),
the rotation φ of the current scan against the target's, the heading to drive home in the current
scan's frame (α + 180° − φ), its uncertainty, and the same in words ("turn 35° left, then drive
668 mm"). ``--json`` prints one object (DESIGN "CLI contract"); ``--table``
a table shaped like the paper's Table 1 (every matched pair in the three paper modes, the final
solutions, and errors when both files carry a true pose in ``meta.pose``). A pair set that cannot
support an answer is reported as such (exit 0, ``answerable: false``); unusable files exit 2.
"""

import json
import math
import sys

MODE_CHOICES = ("fuzzy", "singleton", "measured", "robust")


def add_arguments(p):
    p.add_argument("target", metavar="TARGET", help="omniscan/1 file scanned at the target place")
    p.add_argument("current", metavar="CURRENT", help="omniscan/1 file scanned at the current place")
    p.add_argument("--mode", choices=MODE_CHOICES, default="fuzzy",
                   help="fuzzy (default, paper §3), singleton, measured (crisp eq. 3.1), "
                        "or robust (fuzzy inputs fused as vectors by robust least squares)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--table", action="store_true",
                   help="print a table like the paper's Table 1 (pairs in the three paper modes)")


def _fmt(v, spec):
    return "-" if v is None else spec % v


def _truth(target, current):
    t = target.true_position_mm()
    c = current.true_position_mm()
    if t is None or c is None:
        return None
    dx, dy = c[0] - t[0], c[1] - t[1]
    return math.hypot(dx, dy), math.degrees(math.atan2(dy, dx)) % 360.0


def _true_rotation(target, current):
    """φ = h_c − h_t from the scans' recorded headings (simulation), or None."""
    def heading(scan):
        pose = scan.meta.get("pose") if isinstance(scan.meta, dict) else None
        h = pose.get("heading_deg", 0.0) if isinstance(pose, dict) else None
        return float(h) if isinstance(h, (int, float)) and math.isfinite(h) else None

    if target.true_position_mm() is None or current.true_position_mm() is None:
        return None
    ht, hc = heading(target), heading(current)
    return None if ht is None or hc is None else (hc - ht) % 360.0


def _dang(a, b):
    return (a - b + 180.0) % 360.0 - 180.0


def paper_table(target, current, out):
    """Print a table shaped like the paper's Table 1: every matched pair's l and α in the paper's
    three modes, the final solutions, robust beside them, and errors when both scans carry a pose."""
    from omnihoming.solve import PAPER_MODES, _as_arrays, estimate_rotation, home_words, solve

    tgt = _as_arrays(target)
    cur = _as_arrays(current)
    rot = estimate_rotation(target, current)
    truth = _truth(target, current)
    true_rot = _true_rotation(target, current)
    if not rot.fixed:
        print("no answer: cannot fix the rotation between the scans: %s" % rot.reason, file=out)
        return 0
    line = "rotation of the current scan: %.2f° ± %.2f° (ccw)" % (rot.phi_deg, rot.sigma_deg)
    if true_rot is not None:
        line += "  (err %+.2f°)" % _dang(rot.phi_deg, true_rot)
    print(line, file=out)
    sols = {m: solve(tgt, cur, m, rotation=rot) for m in PAPER_MODES + ("robust",)}
    pairs = rot.pairs

    def cell(l_mm, a_deg):
        if l_mm is None:
            return "%-26s" % "no answer"
        s = "%7.1f" % (l_mm / 10.0)
        if truth:
            s += " (%+6.1f)" % ((truth[0] - l_mm) / 10.0)
        s += " %6.1f°" % a_deg if a_deg is not None else "      -"
        if truth and a_deg is not None:
            s += " (%+5.1f°)" % _dang(a_deg, truth[1])
        return "%-26s" % s

    head = "%-11s" % "pair (i,j)" + "".join("%-26s" % ("%s: l cm%s, α%s" % (
        m, " (err)" if truth else "", " (err)" if truth else "")) for m in PAPER_MODES)
    print("Homing vector target → current, per matched pair (i current, j target); "
          "l in cm%s" % (", err = true − l and α − true" if truth else ""), file=out)
    print(head, file=out)
    for k in range(len(pairs[0])):
        row = "%-11s" % ("(%d, %d)" % (pairs[0][k], pairs[1][k]))
        for m in PAPER_MODES:
            p = sols[m].pairs[k]
            row += cell(p.l_mm, p.alpha_deg)
        print(row, file=out)
    row = "%-11s" % "final"
    for m in PAPER_MODES:
        row += cell(sols[m].l_mm, sols[m].alpha_deg)
    print(row, file=out)
    r = sols["robust"]
    print("%-11s%s  (beyond the paper: robust vector fusion)" % ("robust", cell(r.l_mm, r.alpha_deg)),
          file=out)
    if truth:
        print("truth     %7.1f cm %6.1f°" % (truth[0] / 10.0, truth[1]), file=out)
    for m in PAPER_MODES + ("robust",):
        print("%-10s %s" % (m + ":", home_words(sols[m])), file=out)
    return 0


def run(args):
    from omnihoming.scanfile import load_scan
    from omnihoming.solve import home_words, solve

    target = load_scan(args.target)
    current = load_scan(args.current)
    out = sys.stdout
    if args.table:
        return paper_table(target, current, out)
    sol = solve(target, current, args.mode)
    if args.json:
        doc = sol.to_json()
        truth = _truth(target, current)
        doc["in_words"] = home_words(sol)
        if truth is not None:
            doc["truth"] = {"l_mm": round(truth[0], 4), "alpha_deg": round(truth[1], 4)}
            true_rot = _true_rotation(target, current)
            if true_rot is not None:
                doc["truth"]["rotation_deg"] = round(true_rot, 4)
        json.dump(doc, out)
        out.write("\n")
        return 0
    if not sol.answerable:
        print("no answer: %s (%d pairs matched of %d current / %d target features)"
              % (sol.reason, sol.uncertainty["pairs_matched"], sol.n_current, sol.n_target), file=out)
        return 0
    u = sol.uncertainty
    if sol.here:
        print("mode %s: here, l = %.1f mm ± %s: the places coincide within the uncertainty, no bearing"
              "  (rotation %.2f° ± %.2f°, %d pairs)"
              % (sol.mode, sol.l_mm, _fmt(u["l_sigma_mm"], "%.1f"), sol.rotation_deg,
                 sol.rotation.sigma_deg, u["pairs_matched"]), file=out)
        return 0
    print("mode %s: l = %.1f mm ± %s, α = %.2f° ± %s, rotation %.2f° ± %.2f°, home heading %.2f°"
          "  (%d pairs)"
          % (sol.mode, sol.l_mm, _fmt(u["l_sigma_mm"], "%.1f"), sol.alpha_deg,
             _fmt(u["alpha_sigma_deg"], "%.2f"), sol.rotation_deg, sol.rotation.sigma_deg,
             sol.home_heading_deg, u["pairs_matched"]), file=out)
    print(home_words(sol), file=out)
    return 0
