"""``homing locate [--scan FILE] [--top K] [--db FILE] [--json]``: which recorded place am I near?

Scans here (or reads FILE), ranks every recorded place, verifies the best K with the full solve and
answers with the place the robot can home to from here, at any heading (``omnihoming.locate``).
"""

import json

from omnihoming import plots
from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.locate import DEFAULT_TOP, locate
from omnihoming.report import shown_deg, turn_words
from omnihoming.scanfile import load_scan


def add_arguments(p):
    p.add_argument("--scan", metavar="FILE", help="an omniscan/1 file instead of scanning here")
    p.add_argument("--top", metavar="K", type=_common.number("--top", lo=1, hi=100, integer=True),
                   default=DEFAULT_TOP,
                   help="places verified with the full solve, 1 to 100 (default: %d)" % DEFAULT_TOP)
    _common.add_board_and_library(p)
    p.add_argument("--json", action="store_true",
                   help='print {"near", "candidates", "searched", "locate_ms"} as JSON')
    _common.add_plot(p, "the places verified and their scores")


def current_scan(args):
    """The scan to locate: ``--scan FILE``, or a scan with the board."""
    if args.scan:
        _common.refuse_board_options(args, "reads a file")
        return load_scan(args.scan)
    with _common.board(args) as b:
        scan, _stats = take_scan(b.device, raw=True)
    return scan


def sentence(answer):
    """The one-line answer: "near 'dock': 0.62 m, turn 40° right", or why nothing is near."""
    if answer["near"] is None:
        return "no place near: %s" % answer["reason"]
    best = next(c for c in answer["candidates"] if c["name"] == answer["near"])
    if best["home_heading_deg"] is None:  # too close to give a direction
        return "near %r: %.2f m, here" % (best["name"], best["l_mm"] / 1000.0)
    return "near %r: %.2f m, %s" % (best["name"], best["l_mm"] / 1000.0,
                                   turn_words(best["home_heading_deg"]))


def run(args):
    top = args.top
    _common.check_plot(args)
    with _common.library(args, create=False) as lib:
        # open the library first: a missing or damaged one is refused before a scan is spent
        scan = current_scan(args)
        answer = locate(lib, scan, top=top)
    _print(answer, args.json)
    _common.draw(args, plots.plot_locate, answer)
    return 0


def _print(answer, as_json):
    if as_json:
        print(json.dumps(answer, sort_keys=True))
        return
    if answer["candidates"]:
        print("%-24s %7s %7s %9s %9s %9s" % ("place", "score", "support", "l_mm", "rot_deg",
                                              "home_deg"))
        for c in answer["candidates"]:
            print("%-24s %7.3f %7d %9s %9s %9s" % (
                c["name"], c["score"], c["support"], _f(c["l_mm"], "%.0f"),
                _f(c["rotation_deg"]), _f(c["home_heading_deg"])))
    print("%s (%d places searched in %.0f ms)" % (sentence(answer), answer["searched"],
                                                  answer["locate_ms"]))


def _f(v, fmt=None):
    """A value for the table: "-" when missing; an angle (no ``fmt``) as ``shown_deg`` prints it."""
    if v is None:
        return "-"
    return "%.1f" % shown_deg(v) if fmt is None else fmt % v
