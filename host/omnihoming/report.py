"""What the commands print for people: the paper's Table 1 shape (``homing solve --table`` and the
demo), the answer in words a person can act on (``home_words``: "turn 35° left, then drive
668 mm"), and the outcome of a homing run (``homing go``, each leg of ``homing route``)."""

import json
import math

from omnihoming.method.geometry import polar_to_xy, truth_from_places, wrap180
from omnihoming.method.solve import PAPER_MODES, as_arrays, estimate_rotation, solve


def scan_truth(target, current):
    """The true homing vector (l_mm, α_deg in [0, 360)) from the target scan's place to the current
    one's, **in the target scan's frame** (α measured like the target's θ, from its index mark), as
    the solver answers it; None unless both scans carry their pose; α is None when the places are
    one.

    The poses (``meta.pose``) are in the world: the vector's world bearing less the target's
    heading (the world bearing of its index mark) is its bearing in the target scan's frame. Every
    comparison of an answer with the truth goes through here (``truth_errors``)."""
    tp, cp = target.true_pose(), current.true_pose()
    if tp is None or cp is None:
        return None
    l_mm, world_alpha = truth_from_places(tp[:2], cp[:2])
    return l_mm, (world_alpha - tp[2]) % 360.0 if l_mm > 0 else None  # one place: no bearing


def truth_errors(solution, target, current):
    """(position error mm, signed bearing error degrees in [−180, 180)) of a solution against the
    scans' true poses (``scan_truth``, the target scan's frame), or None when either scan carries
    no pose or the solution has no answer. Without a bearing (an answer "here", or one true
    place) the position error is the distance's, the bearing error None."""
    truth = scan_truth(target, current)
    if truth is None or not solution.answerable:
        return None
    if solution.alpha_deg is None or truth[1] is None:
        return abs(solution.l_mm - truth[0]), None
    x, y = polar_to_xy(solution.l_mm, solution.alpha_deg)
    tx, ty = polar_to_xy(*truth)
    return math.hypot(x - tx, y - ty), wrap180(solution.alpha_deg - truth[1])


def world_bearing(scan, theta_deg):
    """A bearing in ``scan``'s frame as a world bearing (its true heading added; the inverse of
    ``scan_truth``'s turn), for drawing answers on the world map; θ as is without a pose."""
    pose = scan.true_pose()
    return (theta_deg + (pose[2] if pose else 0.0)) % 360.0


def scan_true_rotation(target, current):
    """φ = h_c − h_t from two scans' recorded headings (``meta.pose.heading_deg``, 0 when a pose
    has none: simulation), or None when either scan carries no pose."""
    tp, cp = target.true_pose(), current.true_pose()
    if tp is None or cp is None:
        return None
    return (cp[2] - tp[2]) % 360.0


def shown_deg(angle_deg, decimals=1):
    """An angle in [0, 360) as printed with ``decimals``: rounded, then folded, so 359.97 shows as
    0.0 and never as 360.0 (the convention of every bearing the commands print)."""
    return round(float(angle_deg), decimals) % 360.0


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
        within = max(solution.l_mm, 2.0 * (solution.uncertainty.get("l_sigma_mm") or 0.0))
        if within < 0.5:
            return "here: the scans are alike (no direction to give)"
        return "here: within %.0f mm of the place (too close to give a direction)" % within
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
        if truth and a_deg is not None and truth[1] is not None:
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
        print("truth     %7.1f cm %s" % (truth[0] / 10.0, "      -" if truth[1] is None
                                             else "%6.1f°" % truth[1]), file=out)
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
