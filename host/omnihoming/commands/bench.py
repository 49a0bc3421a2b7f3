"""``homing bench [--json] [--only SECTION,...] [--quick]``."""

import json
import sys

from omnihoming.bench import sections
from omnihoming.errors import BadInput


def add_arguments(p):
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    p.add_argument("--only", metavar="SECTIONS",
                   help="comma-separated section names to run (default: all)")
    p.add_argument("--quick", action="store_true",
                   help="shorter run with fewer repeats (for checks; not the quoted figures)")


def _print_table(report):
    for section, figures in report.items():
        print("[%s]" % section)
        for key, value in _flatten(figures):
            print("  %-48s %s" % (key, value))


def _flatten(obj, prefix=""):
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from _flatten(value, "%s%s%s" % (prefix, "." if prefix else "", key))
    else:
        if isinstance(obj, float):
            obj = "%.4g" % obj
        yield prefix, obj


def run(args):
    available = dict(sections())
    wanted = list(available)
    if args.only:
        wanted = [name.strip() for name in args.only.split(",") if name.strip()]
        unknown = [name for name in wanted if name not in available]
        if unknown:
            raise BadInput("unknown bench section(s) %s; available: %s"
                           % (", ".join(unknown), ", ".join(available) or "none"))
    report = {}
    for name in wanted:
        print("bench: %s ..." % name, file=sys.stderr)
        report[name] = available[name].run(quick=args.quick)
    if args.json:
        json.dump(report, sys.stdout, indent=2, sort_keys=False)
        print()
    else:
        _print_table(report)
    return 0
