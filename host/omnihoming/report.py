"""What the commands print for people: the paper's Table 1 shape (``homing solve --table`` and the
demo), the answer in words a person can act on (``home_words``: "turn 35° left, then drive
668 mm"), and the outcome of a homing run (``homing go``, each leg of ``homing route``)."""

import json
import math

from omnihoming.method.geometry import truth_from_places, wrap180
from omnihoming.method.solve import PAPER_MODES, as_arrays, estimate_rotation, solve


def scan_truth(target, current):
    """The true homing vector (l_mm, α_deg) between two scans that carry their pose, or None."""
    return truth_from_places(target.true_position_mm(), current.true_position_mm())


def scan_true_rotation(target, current):
    """φ = h_c − h_t from two scans' recorded headings (``meta.pose.heading_deg``, 0 when a pose
    has none: simulation), or None when either scan carries no pose."""
    def heading(scan):
        pose = scan.meta.get("pose") if isinstance(scan.meta, dict) else None
        h = pose.get("heading_deg", 0.0) if isinstance(pose, dict) else None
        return float(h) if isinstance(h, (int, float)) and math.isfinite(h) else None

    if target.true_position_mm() is None or current.true_position_mm() is None:
        return None
    ht, hc = heading(target), heading(current)
    return None if ht is None or hc is None else (hc - ht) % 360.0


def turn_words(turn_deg):
    """A relative turn in words: positive is counter-clockwise, i.e. left ("turn 35° left")."""
    t = wrap180(float(turn_deg))
    if abs(t) < 0.5:
        return "no turn"
    if abs(abs(t) - 180.0) < 0.5:
        return "turn round (180°)"
    return "turn %.0f° %s" % (abs(t), "left" if t > 0 else "right")


def home_words(solution):
    """What the robot should do, in words a person can act on: "turn 35° left, then drive 668 mm"
    (the turn is relative to the current scan's index mark, the robot's forward direction)."""
    if not solution.answerable:
        return "no answer: %s" % solution.reason
    if solution.here:
        return "here: within %.0f mm of the place (too close to give a direction)" % max(
            solution.l_mm, 2.0 * (solution.uncertainty.get("l_sigma_mm") or 0.0))
    turn = turn_words(solution.home_heading_deg)
    drive = "drive %.0f mm" % solution.l_mm
    return drive if turn == "no turn" else "%s, then %s" % (turn, drive)


def paper_table(target, current, out, rotation=None):
    """Print a table shaped like the paper's Table 1: every matched pair's l and α in the paper's
    three modes, the final solutions, robust beside them, errors when both scans carry a pose, and
    each mode's answer in words. The rotation between the scans is estimated first (the pairs are
    those matched at it, or ``rotation`` when given), its line above the table."""
    tgt = as_arrays(target)
    cur = as_arrays(current)
    rot = rotation if rotation is not None else estimate_rotation(target, current)
    truth = scan_truth(target, current)
    true_rot = scan_true_rotation(target, current)
    if not rot.fixed:
        print("no answer: cannot fix the rotation between the scans: %s" % rot.reason, file=out)
        return 0
    line = "rotation of the current scan: %.2f° ± %.2f° (ccw)" % (rot.phi_deg, rot.sigma_deg)
    if true_rot is not None:
        line += "  (err %+.2f°)" % wrap180(rot.phi_deg - true_rot)
    print(line, file=out)
    sols = {m: solve(tgt, cur, m, rotation=rot) for m in PAPER_MODES + ("robust",)}
    pairs = rot.pairs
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
    for m in PAPER_MODES + ("robust",):
        print("%-10s %s" % (m + ":", home_words(sols[m])), file=out)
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
