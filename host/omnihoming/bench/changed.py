"""Bench section ``changed``: the method when the world changed between the two scans.

The first ``PAIRS_PER_SET`` pairs of each of ``evaluation.changed.SETS`` (people, furniture, light,
all at once in the evaluation's rooms; all at once in sparse rooms; the robot turned by any angle),
solved in robust mode with the rotation estimated, beside their unchanged twins (the same pairs,
heading and noise, the room as it was), in one run: per set the median and 90th percentile of the
position error, the pairs with no answer, the confident wrong answers (error > max(100 mm, 3 σ_v),
σ_v = √(σ_l² + (l σ_α)²) from the answer's own σ) and the share within 2 σ_v — the definitions are
``evaluation.evaluate``'s. ``--quick``: one pair per set; ``--full``: every set whole (220 pairs,
minutes). docs/CHANGED-WORLDS.md has the whole table (``python -m omnihoming.evaluation.changed``).

All of it is untimed work: ``prepare`` puts one call per pair in the bench's pool (rendering the
target, the changed and the unchanged current scan — kept between runs, ``bench.cached`` —,
solving both pairs) and ``run`` only assembles the table.
"""

import time

from omnihoming.bench import cached
from omnihoming.evaluation import changed

SECTION = "changed"

#: Pairs per set in a default run (each set's first ones; 30 changed pairs and their 30 twins).
PAIRS_PER_SET = 6
#: ... in a ``--quick`` run.
QUICK_PAIRS_PER_SET = 1
MODE = "robust"


def _size(quick, full):
    return None if full else (QUICK_PAIRS_PER_SET if quick else PAIRS_PER_SET)


def _evaluate(job):
    """``changed.evaluate_job``, its scans read from the cache when an earlier run rendered them."""
    room, ks, kind, rooms, mode, cfg, baselines = job
    key = (room, tuple(ks), kind, rooms) + (() if baselines is None else (tuple(baselines),))
    both = cached("changed_twins", key,
                  lambda: changed.room_changed_pairs(room, ks, kind, rooms, unchanged=True,
                                                     baselines=baselines))
    return changed.evaluate_twins(both, mode, cfg)


def prepare(quick, full=False, pool=None):
    """Submit every pair of the section's sets to ``pool`` (one call each; else evaluate them
    here): → what ``run`` assembles."""
    t0 = time.perf_counter()
    chosen, jobs, owner = changed.table_jobs(MODE, n=_size(quick, full))
    if pool is None:
        results = [_evaluate(j) for j in jobs]
    else:
        results = [pool.submit(_evaluate, j) for j in jobs]
    return {"chosen": chosen, "owner": owner, "results": results, "t0": t0}


def run(quick, full=False, prepared=None):
    """The section's figures: the table of ``prepared`` (else ``prepare`` here)."""
    if prepared is None:
        prepared = prepare(quick, full)
    results = [r.result() if hasattr(r, "result") else r for r in prepared["results"]]
    table = changed.assemble_table(prepared["chosen"], prepared["owner"], results, MODE)
    n = _size(quick, full)
    report = {"mode": MODE, "pairs_per_set": "each set whole" if n is None else n}
    report.update(table)
    report["work"] = {"calls": len(results), "scans_rendered": 3 * sum(
        row["changed"]["pairs"] for name, row in table.items() if name != "all changed sets"),
        "wall_s": round(time.perf_counter() - prepared["t0"], 2)}
    return report
