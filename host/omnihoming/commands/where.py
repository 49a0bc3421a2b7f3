"""``homing where NAME [--port DEV] [--db FILE] [--mode M] [--json]``: the vector to a stored place."""

from omnihoming import plots
from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.method.solve import solve
from omnihoming.report import home_words, shown_deg, truth_errors


def add_arguments(p):
    p.add_argument("name", metavar="NAME", help="a recorded place")
    _common.add_board_and_library(p)
    _common.add_mode(p)
    _common.add_rotation(p, "since the place was recorded")
    p.add_argument("--json", action="store_true",
                   help="print the solution (as 'homing solve --json') with the place's name")
    _common.add_plot(p, "the solve against the place (as 'homing solve --plot')")


def run(args):
    _common.check_plot(args)
    with _common.library(args, create=False) as lib:
        target = _common.target_scan(lib, args.name)
    with _common.board(args) as b:
        current, _stats = take_scan(b.device)
    sol = solve(target, current, mode=args.mode,
                rotation=_common.rotation_for(args, target, current))
    _print(args, sol, truth_errors(sol, target, current))
    _common.draw(args, plots.plot_solution, target, current, sol,
                 title="where %s (%s)" % (args.name, sol.mode))
    return 0


def _print(args, sol, errors):
    import json

    if args.json:
        out = sol.to_json()
        out["place"] = args.name
        if errors is not None:
            out["true_error"] = {"distance_mm": round(errors[0], 2),
                                 "bearing_deg": None if errors[1] is None else round(errors[1], 3)}
        print(json.dumps(out, sort_keys=True))
        return
    if not sol.answerable:
        print("%s: no answer (%s)" % (args.name, sol.reason))
        return
    unc = sol.uncertainty
    if sol.here:
        print("%s: %s" % (args.name, home_words(sol)))
        return
    print("%s is %.0f mm away; here is at %.1f deg from it (in its frame); the robot is turned"
          " %.1f deg from it: head %.1f deg to return" % (
              args.name, sol.l_mm, shown_deg(sol.alpha_deg), shown_deg(sol.rotation_deg),
              shown_deg(sol.home_heading_deg)))
    print("  %s" % home_words(sol))
    if unc.get("l_sigma_mm") is not None:
        print("  uncertainty: +-%.0f mm, +-%.1f deg (%d pairs)"
              % (unc["l_sigma_mm"], unc.get("alpha_sigma_deg") or 0.0, unc.get("pairs_used", 0)))
    if errors is not None:
        print("  against the virtual truth: %.1f mm off, %s deg off"
              % (errors[0], "-" if errors[1] is None else "%.2f" % errors[1]))
