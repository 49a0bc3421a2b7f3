"""``homing bench [--json] [--only SECTION,...] [--quick] [--full] [--workers N] [--write-figures FILE]``."""

import inspect
import json
import os
import sys
import time

from omnihoming import progress
from omnihoming.bench import Pool, cache_dir, default_workers, figures, sections
from omnihoming.commands import _common
from omnihoming.errors import BadInput


def add_arguments(p):
    p.add_argument("--json", action="store_true", help="print one JSON object with every figure")
    p.add_argument("--only", metavar="SECTIONS",
                   help="comma-separated section names to run, of: %s (default: all)"
                   % ", ".join(name for name, _module in sections()))
    p.add_argument("--quick", action="store_true",
                   help="shorter run with fewer repeats (for checks; not the quoted figures)")
    p.add_argument("--full", "--full-peers", dest="full", action="store_true",
                   help="every section at its full size: the slow peer (scikit-fuzzy) timed on more "
                        "pairs with its whole solve, 5 scans per fault level (several minutes more)")
    p.add_argument("--fresh", action="store_true",
                   help="render every generated scene again instead of reading the ones kept from "
                        "an earlier run (kept in %s, keyed by the renderer's code; the figures "
                        "are the same)" % (cache_dir() or "nowhere: $HOMING_BENCH_CACHE=off"))
    p.add_argument("--workers", type=_common.number("--workers", lo=1, hi=64, integer=True),
                   metavar="N", default=None,
                   help="processes for the untimed accuracy work (default: one per core, %d here; "
                        "1: all in this process; the figures are the same)" % default_workers())
    p.add_argument("--write-figures", metavar="FILE", default=None,
                   help="also write the report to FILE with the machine, its load and the date (the "
                        "figures file the docs cite: 'make figures' writes docs/figures.json)")


def _print_table(report):
    for section, section_figures in report.items():
        print("[%s]" % section)
        for key, value in _flatten(section_figures):
            print("  %-48s %s" % (key, value))


def _flatten(obj, prefix=""):
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from _flatten(value, "%s%s%s" % (prefix, "." if prefix else "", key))
    else:
        if isinstance(obj, float):
            obj = "%.4g" % obj
        yield prefix, obj


def _check_writable(path):
    """Refuse, before a minute of bench work, a figures file that could not be written."""
    directory = os.path.dirname(os.path.abspath(path)) or "."
    if os.path.isdir(path):
        raise BadInput("--write-figures %s: is a directory; give a file name" % path)
    if not os.path.isdir(directory):
        raise BadInput("--write-figures %s: no directory %s" % (path, directory))
    if not os.access(directory, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise BadInput("--write-figures %s: cannot write there (permission denied)" % path)


def _command(args, workers):
    """The run's options as a user would type them (for the figures file's provenance)."""
    out = ["bench"]
    if args.only is not None:
        out += ["--only", args.only]
    out += ["--quick"] if args.quick else []
    out += ["--full"] if args.full else []
    out += ["--fresh"] if getattr(args, "fresh", False) else []
    if args.workers is not None:
        out += ["--workers", str(workers)]
    return out


def _cpu_s():
    """CPU seconds (user + system) of this process and of its children that have ended (the pool's
    workers once the pool is closed, the boards and probes they started)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _prepare(available, wanted, args, workers, timing):
    """{section: what its ``prepare`` returned}: every wanted section's untimed work, in one pool of
    ``workers`` processes, all of it before any section times anything (its wall time and each
    process's time in calls go into ``timing``). A ``prepare(quick, full,
    pool)`` spreads its own calls over the pool (the sections' ``PREPARE_ORDER`` says in what
    order they are called); a ``prepare(quick, full)`` is one call (submitted first). One process
    per worker: a call that waits on a probe or a board it started leaves its core to that
    process, so more processes than cores would only stretch the longest calls."""
    names = [n for n in wanted if hasattr(available[n], "prepare")]
    if not names:
        return {}
    spreads = [n for n in names if "pool" in inspect.signature(available[n].prepare).parameters]
    # in the order the sections ask for (``PREPARE_ORDER``, default 0; then by name): the longest
    # calls queued first, and a prepare that waits for its own calls (core's evaluation needs its
    # rendered rooms) after the others have queued theirs
    spreads.sort(key=lambda n: getattr(available[n], "PREPARE_ORDER", 0))
    processes = workers
    print("bench: untimed work of %s in %d process%s ..." % (", ".join(names), processes,
                                                            "" if processes == 1 else "es"),
          file=sys.stderr)
    t0 = time.perf_counter()
    out, handles = {}, {}
    with Pool(processes) as pool:
        for n in names:
            if n not in spreads:
                handles[n] = pool.submit(available[n].prepare, args.quick, args.full)
        for n in spreads:
            with progress.stage("bench: %s" % n):  # its pool's calls counted: "bench: core: ..."
                out[n] = available[n].prepare(args.quick, args.full, pool=pool)
        # what is still running: the one-call prepares, and the calls a spreading prepare left
        # in the pool to be collected by its section (the changed-world pairs)
        pool.wait("bench: untimed work of %s" % ", ".join(names))
        for n, handle in handles.items():
            out[n] = handle.result()
    stage_s = time.perf_counter() - t0
    busy = pool.busy()
    print("bench: untimed work done in %.1f s; busy per process (s in calls, of them CPU): %s"
          % (stage_s, ", ".join("%.1f (%.1f)" % (wall, cpu) for _pid, wall, cpu, _n in busy)
             or "none"), file=sys.stderr)
    timing["untimed_s"] = round(stage_s, 1)
    timing["untimed_busy_s"] = [round(wall, 1) for _pid, wall, _cpu, _n in busy]
    return out


def run(args):
    if args.quick and args.full:
        raise BadInput("--quick and --full contradict each other: --quick is the short check run, "
                       "--full every section at its full size; give one")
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
    workers = default_workers() if args.workers is None else args.workers
    write_figures = getattr(args, "write_figures", None)  # (a caller's own Namespace may lack it)
    if write_figures is not None:
        _check_writable(write_figures)
    if getattr(args, "fresh", False):
        os.environ["HOMING_BENCH_CACHE"] = "off"  # the workers (forked) see it too
    started, load_before = time.time(), os.getloadavg()[0]
    t_all, cpu0 = time.perf_counter(), _cpu_s()
    timing = {"sections_s": {}}
    prepared = _prepare(available, wanted, args, workers, timing)
    report = {}
    for k, name in enumerate(wanted):
        print("bench: %s (section %d of %d) ..." % (name, k + 1, len(wanted)), file=sys.stderr)
        run_section = available[name].run
        kw = {}
        params = inspect.signature(run_section).parameters
        if "full" in params:
            kw["full"] = args.full
        if "workers" in params:
            kw["workers"] = workers
        if name in prepared:
            kw["prepared"] = prepared[name]
        t0 = time.perf_counter()
        with progress.stage("bench: %s" % name):  # a section's scans: "bench: link: scan"
            report[name] = run_section(quick=args.quick, **kw)
        section_s = time.perf_counter() - t0
        timing["sections_s"][name] = round(section_s, 1)
        print("bench: %s done in %.1f s" % (name, section_s), file=sys.stderr)
    cpu_s = _cpu_s() - cpu0
    print("bench: all done in %.1f s, %.1f s of CPU (this process and its workers and boards)"
          % (time.perf_counter() - t_all, cpu_s), file=sys.stderr)
    if write_figures is not None:
        prov = figures.provenance(_command(args, workers), started, load_before)
        prov.update(cpu_s=round(cpu_s, 1), **timing)
        figures.write(write_figures, report, prov)
        print("bench: figures written to %s" % write_figures, file=sys.stderr)
    if args.json:
        json.dump(report, sys.stdout, indent=2, sort_keys=False)
        print()
    else:
        _print_table(report)
    return 0
