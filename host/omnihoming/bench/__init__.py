"""``homing bench``: the project's own figures, each beside its peer measured in the same run.

Every module in this package that defines ``SECTION`` (a name) and ``run(quick) -> dict`` is one
section of the report. ``quick`` asks for a shorter run (fewer repeats, smaller sets) for tests; the
figures the README quotes come from a full run. Timings are medians over repeats; ratios are taken
between figures measured in the same process.
"""

import importlib
import pkgutil
import statistics
import time


def sections():
    """The bench sections, as (name, module), in name order."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module("%s.%s" % (__name__, info.name))
        if hasattr(module, "SECTION") and hasattr(module, "run"):
            found.append((module.SECTION, module))
    return sorted(found, key=lambda item: item[0])


def median_time_s(fn, repeats=7, min_time_s=0.05, clock=time.perf_counter):
    """Median wall time of one call of ``fn()``, in seconds (``clock=time.process_time``: the
    process's CPU time instead, which other work on a shared machine does not inflate).

    Each repeat runs ``fn`` as many times as it takes to fill ``min_time_s`` (so short calls are not
    lost in timer resolution) and records the mean per call; the median over repeats is returned.
    """
    per_call = []
    for _ in range(repeats):
        n = 0
        t0 = clock()
        while True:
            fn()
            n += 1
            elapsed = clock() - t0
            if elapsed >= min_time_s:
                break
        per_call.append(elapsed / n)
    return statistics.median(per_call)
