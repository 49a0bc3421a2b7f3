"""``homing bench [--json] [--only SECTION,...] [--quick] [--full] [--workers N]``."""

import inspect
import json
import sys
import time

from omnihoming.bench import default_workers, sections
from omnihoming.commands import _common
from omnihoming.errors import BadInput


def add_arguments(p):
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    p.add_argument("--only", metavar="SECTIONS",
                   help="comma-separated section names to run (default: all)")
    p.add_argument("--quick", action="store_true",
                   help="shorter run with fewer repeats (for checks; not the quoted figures)")
    p.add_argument("--full", "--full-peers", dest="full", action="store_true",
                   help="every section at its full size: the slow peer (scikit-fuzzy) timed on more "
                        "pairs with its whole solve, 5 scans per fault level (several minutes more)")
    p.add_argument("--workers", type=_common.number("--workers", lo=1, hi=64, integer=True),
                   metavar="N", default=None,
                   help="processes for the untimed accuracy work (default: one per core, %d here; "
                        "1: all in this process; the figures are the same)" % default_workers())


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
    if args.only is not None:
        wanted = [name.strip() for name in args.only.split(",") if name.strip()]
        if not wanted:
            raise BadInput("--only %r names no section; available: %s"
                           % (args.only, ", ".join(available)))
        unknown = [name for name in wanted if name not in available]
        if unknown:
            raise BadInput("unknown bench section(s) %s; available: %s"
                           % (", ".join(unknown), ", ".join(available) or "none"))
    report = {}
    for name in wanted:
        print("bench: %s ..." % name, file=sys.stderr)
        run_section = available[name].run
        kw = {}
        params = inspect.signature(run_section).parameters
        if "full" in params:
            kw["full"] = args.full
        if "workers" in params:
            kw["workers"] = args.workers
        t0 = time.perf_counter()
        report[name] = run_section(quick=args.quick, **kw)
        print("bench: %s done in %.1f s" % (name, time.perf_counter() - t0), file=sys.stderr)
    if args.json:
        json.dump(report, sys.stdout, indent=2, sort_keys=False)
        print()
    else:
        _print_table(report)
    return 0
