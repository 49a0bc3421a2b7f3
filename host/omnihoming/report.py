"""What the commands print for people: the paper's Table 1 shape (``homing solve --table`` and the
demo) and the outcome of a homing run (``homing go``, each leg of ``homing route``)."""

import json

from omnihoming.method.geometry import truth_from_places, wrap180
from omnihoming.method.match import match
from omnihoming.method.solve import PAPER_MODES, as_arrays, solve


def scan_truth(target, current):
    """The true homing vector (l_mm, α_deg) between two scans that carry their pose, or None."""
    return truth_from_places(target.true_position_mm(), current.true_position_mm())


def paper_table(target, current, out):
    """Print a table shaped like the paper's Table 1: every matched pair's l and α in the paper's
    three modes, the final solutions, robust beside them, and errors when both scans carry a pose."""
    tgt = as_arrays(target)
    cur = as_arrays(current)
    pairs = match(cur, tgt)
    sols = {m: solve(tgt, cur, m, pairs=pairs) for m in PAPER_MODES + ("robust",)}
    truth = scan_truth(target, current)
    # one column per mode, as wide as its widest cell ("1234.5 (-1234.5)  123.4° (+123.4°)")
    width = 36 if truth else 18

    def cell(l_mm, a_deg):
        if l_mm is None:
            return "%-*s" % (width, "no answer")
        s = "%7.1f" % (l_mm / 10.0)
        if truth:
            s += " (%+6.1f)" % ((truth[0] - l_mm) / 10.0)
        s += " %6.1f°" % a_deg if a_deg is not None else "      -"
        if truth and a_deg is not None:
            s += " (%+5.1f°)" % wrap180(a_deg - truth[1])
        return "%-*s" % (width, s)

    head = "%-11s" % "pair (i,j)" + "".join("%-*s" % (width, "%s: l cm%s, α%s" % (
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
    return 0


def homing_run(result, as_json):
    """Print a ``homing go`` run (or one leg of a route): one line, or its JSON with ``as_json``."""
    if as_json:
        print(json.dumps(result.as_dict(), sort_keys=True))
        return
    verdict = "arrived at" if result.arrived else ("lost on the way to" if result.lost
                                                   else "did not reach")
    line = "%s %s after %d scan(s): %s" % (verdict, result.place, len(result.steps), result.reason)
    if result.bumps:
        line += "; bumped into obstacles %d time(s)" % result.bumps
    if result.final_true_distance_mm is not None:
        line += " (virtual truth: %.0f mm from the place)" % result.final_true_distance_mm
    print(line)
