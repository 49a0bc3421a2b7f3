"""The method on the first scan of a ``go`` in a changed world: go-style scan pairs, by distance.

    .venv/bin/python tools/go_scans.py                       # 10 starts in each of 25 worlds
    .venv/bin/python tools/go_scans.py --starts 20 --generated 40 --seed 3 --json
    .venv/bin/python tools/go_scans.py --dump /tmp/go-fails  # the failing cases' scan files too
    .venv/bin/python tools/go_scans.py --shipped-only --starts 40

A second yardstick beside ``evaluation.changed``, shaped like what ``homing go`` meets on its first
scan. The home place is recorded at a world's target (``places.target``) at heading 0, in the world
as it was; the current scan is taken in a changed copy of that world (people standing about the
place, furniture moved, turned, added or taken away, other light: ``evaluation.changes``) from a
start 0.4-2.0 m away, uniform in distance and bearing around the place, at a heading uniform in
[0, 360) -- what ``tools/go_trials.py changed`` drives from, without driving. The worlds are
``go_trials``'s own: the shipped pairs ``go_trials.CHANGED_WORLDS`` (the sparse world with people,
furniture, light and all at once; the default world with all at once) and ``--generated N``
generated pairs (``go_trials.generated_worlds``: the evaluation's textured rooms and sparse rooms
by turns, the kinds of change in turn), from room ``--world-seed`` on (default 297500: inside the
development rooms, apart from every set the project has used; the rooms kept for the next
held-out verdict, ``changed.VERDICT_ROOMS``, are refused). A start the changed world's board would
refuse (the robot does not fit there: ``World.free``, as ``pose --set``) is drawn again, as
``go_trials`` does.

Both scans are rendered by ``evaluation.render`` through ``scenes.scan_at`` (byte for byte the
virtual board's scan) and round-tripped through the scan file format (``scan_to_doc`` /
``parse_scan``: what the place library stores), so a dumped case re-solves to the same answer with
``homing solve target.json current.json --mode robust --json``. Each pair is solved as ``go``'s
first step solves it: ``--mode`` (default robust) with the rotation estimated from the scans
(``solve.estimate_rotation``, no prior). Truth: the two places and the start's heading (the true
rotation, the target being at heading 0).

Printed by room kind (textured, sparse, shipped sparse, default) and distance band (0.4-0.9,
0.9-1.3, 1.3-2.0 m): pairs, answered %, the median and 90th percentile of the position error of the
answers (answered pairs only: the answered share is its own column), the confident wrong answers
(``evaluate.confident_wrong``: error > max(100 mm, 3 σ_v), σ_v from the answer's own ``l_sigma_mm``
and ``alpha_sigma_deg``, ``evaluate.position_sigma_mm``) and the share of answers within 2 σ_v, and
how many of the first scans ``go`` would drive on (``go_action``: a full or a weak step, or
arrival; ``homing.choose_answer``, as ``home_to``'s first step) and on how many confident wrong
answers. ``--json`` prints the summary and every case (truth, answer, rotation reason and support,
the choice's and the echoes' evidence figures, whether the echoes answered). ``--dump DIR`` writes
each failing case -- a case with no answer, a confident wrong answer, or an error above
``--fail-mm`` (default 40 mm) -- as ``DIR/<case>/target.json`` and ``current.json`` (omniscan/1,
meta.pose the truth), ``case.json`` (truth, answer, the command that re-solves it) and
``home-world.json`` / ``changed-world.json`` (``homing board --world`` serves them). Deterministic
in ``--seed`` and ``--world-seed``; the noise stream of every scan is its own. ``--workers``
processes (default 1). Exit status 0, 2 on bad input.
"""

import argparse
import json
import math
import os
import random
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import go_trials  # noqa: E402  (tools/go_trials.py: the worlds go's trials use)

from omnihoming.evaluation import changed  # noqa: E402
from omnihoming.evaluation.evaluate import confident_wrong, position_sigma_mm  # noqa: E402
from omnihoming.evaluation.scenes import scan_at  # noqa: E402
from omnihoming.fw import world as world_mod  # noqa: E402
import inspect  # noqa: E402

from omnihoming.homing import choose_answer, home_to, weak_step  # noqa: E402
from omnihoming.method.geometry import errors_vs_truth, truth_from_places, wrap180  # noqa: E402
from omnihoming.method.solve import MODES, estimate_rotation, solve  # noqa: E402
from omnihoming.scanfile import parse_scan, save_scan, scan_to_doc  # noqa: E402

#: The distance bands of the table (mm, [lo, hi)); the starts are drawn over their union.
BANDS = ((400.0, 900.0), (900.0, 1300.0), (1300.0, 2000.0))
NEAREST_MM, FARTHEST_MM = BANDS[0][0], BANDS[-1][1]
#: The kinds of room, in the table's order.
ROOM_KINDS = ("textured", "sparse", "shipped sparse", "default")
#: First generated room (see the module docstring).
WORLD_SEED = 297500
HELD_OUT = changed.VERDICT_ROOMS  # never generated here


def band_name(lo, hi):
    return "%.1f-%.1f m" % (lo / 1000.0, hi / 1000.0)


def band_of(d_mm):
    for lo, hi in BANDS:
        if lo <= d_mm < hi:
            return band_name(lo, hi)
    return band_name(*BANDS[-1])


def room_kind(label):
    """The kind of room of a world pair's label (go_trials' file stems)."""
    if label.startswith("evaluation-"):
        return "textured"
    if label.startswith("sparse-") and label[len("sparse-"):][:1].isdigit():
        return "sparse"
    if label.startswith("sparse"):
        return "shipped sparse"
    return "default"


def world_pairs(generated, world_seed, folder, shipped=True):
    """[(label, home world dict, changed world dict)]: go_trials' shipped pairs (with ``shipped``)
    and ``generated`` generated ones written into ``folder`` by ``go_trials.generated_worlds``."""
    files = ([(go_trials.WORLDS / a, go_trials.WORLDS / b) for a, b in go_trials.CHANGED_WORLDS]
             if shipped else [])
    if generated:
        files += go_trials.generated_worlds(generated, folder, world_seed)
    return [(Path(b).stem, json.loads(Path(a).read_text()), json.loads(Path(b).read_text()))
            for a, b in files]


def _round_trip(scan, path):
    """The scan as the place library and a scan file give it back (what ``go`` solves on)."""
    return parse_scan(json.loads(json.dumps(scan_to_doc(scan))), path=path)


def world_cases(job):
    """The cases of one world pair (a worker's call): ``job`` = (index, label, home dict, changed
    dict, starts, seed, mode). → [case dict], each with its scans as documents under ``_scans``."""
    index, label, home, changed, n, seed, mode = job
    w_home = world_mod.World.from_dict(home)
    w_changed = world_mod.World.from_dict(changed)
    target_xy = tuple(float(v) for v in w_home.places["target"])
    # a string seed: the same starts on every machine, whatever the worker or order
    rng = random.Random("go_scans %d %d %s" % (seed, index, label))
    noise = (seed * 7919 + index * 64) & 0x3FFFFFFF
    target = _round_trip(scan_at(w_home, target_xy, noise + 1, name=label + " home"), "target")
    out = []
    for k in range(n):
        refused = 0
        while True:
            d = rng.uniform(NEAREST_MM, FARTHEST_MM)
            b = rng.uniform(0.0, 2.0 * math.pi)
            h = round(rng.uniform(0.0, 360.0), 2)
            start = (round(target_xy[0] + d * math.cos(b)), round(target_xy[1] + d * math.sin(b)), h)
            if w_changed.free(start[0], start[1]):
                break
            refused += 1
        current = _round_trip(scan_at(w_changed, start[:2], noise + 2 + k,
                                      name="%s start %d" % (label, k), heading_deg=h), "current")
        t_l, t_a = truth_from_places(target_xy, start[:2])
        t0 = time.process_time()
        rot = estimate_rotation(target, current)
        sol = solve(target, current, mode, rotation=rot, details=False)
        cpu_ms = 1000.0 * (time.process_time() - t0)
        case = {"world": label, "room": room_kind(label), "start": list(start),
                "start_mm": round(t_l, 1), "band": band_of(t_l), "refused_starts": refused,
                "truth": {"l_mm": round(t_l, 1), "alpha_deg": round(t_a, 3), "rotation_deg": h},
                "features": {"target": len(target.features or ()),
                             "current": len(current.features or ())},
                "answerable": bool(sol.answerable), "reason": sol.reason,
                "rotation": {"phi_deg": rot.phi_deg, "sigma_deg": rot.sigma_deg, "fixed": rot.fixed,
                             "reason": rot.reason, "support": round(float(rot.support), 2),
                             "alternative_deg": rot.alternative_deg,
                             "alternative_support": round(float(rot.alternative_support), 2),
                             "echo": rot.echo is not None,
                             "evidence": {k: (round(float(v), 3) if isinstance(v, float) else v)
                                          for k, v in rot.evidence.items()
                                          if v is None or isinstance(v, (bool, int, float))},
                             "error_deg": None if rot.phi_deg is None
                             else round(abs(wrap180(rot.phi_deg - h)), 2)},
                "cpu_ms": round(cpu_ms, 1)}
        if sol.answerable:
            # a "here" answer (no bearing) is scored along the true bearing
            alpha = sol.alpha_deg if sol.alpha_deg is not None else t_a
            _, _, pos_err = errors_vs_truth(sol.l_mm, alpha, t_l, t_a)
            unc = sol.uncertainty
            sig = position_sigma_mm(sol.l_mm, unc.get("l_sigma_mm"), unc.get("alpha_sigma_deg"))
            case["answer"] = {"l_mm": sol.l_mm, "alpha_deg": sol.alpha_deg, "here": sol.here,
                              "l_sigma_mm": unc.get("l_sigma_mm"),
                              "alpha_sigma_deg": unc.get("alpha_sigma_deg")}
            case["pos_err_mm"] = round(pos_err, 1)
            case["pos_sigma_mm"] = None if sig is None else round(sig, 1)
            case["confident_wrong"] = confident_wrong(pos_err, sig)
            case["within_2sigma"] = None if sig is None else bool(pos_err <= 2.0 * sig)
        else:
            case.update(answer=None, pos_err_mm=None, pos_sigma_mm=None, confident_wrong=False,
                        within_2sigma=None)
        case["go"] = go_action(target, current, sol, mode)
        case["_scans"] = (scan_to_doc(target), scan_to_doc(current), home, changed)
        out.append(case)
    return out


#: ``go``'s arrival tolerance (``homing.home_to``'s default, what ``homing go`` uses unless told).
TOLERANCE_MM = inspect.signature(home_to).parameters["tolerance_mm"].default


def go_action(target, current, sol, mode, tolerance_mm=TOLERANCE_MM):
    """What ``go``'s first step does with ``sol``, the first scan's answer: ``homing.choose_answer``
    with no earlier answer to check it against, then ``home_to``'s step rule on its verdict (a
    supported answer is driven on, or arrived at; else a weak one, ``homing.weak_step``, gets a
    short step; else, within the tolerance, the few mm it says; else an exploratory move) —
    "arrives", "drives", "weak step" or "explores" (no answer, or too doubtful to drive on)."""
    sol, arriving, ok, _why, _check = choose_answer(target, current, sol, None, mode, tolerance_mm)
    if ok:
        return "arrives" if arriving else "drives"
    if weak_step(sol) is not None or (arriving and sol.home_heading_deg is not None):
        return "weak step"
    return "explores"


def figures(cases):
    """The table's figures of a group of cases."""
    answered = [c for c in cases if c["answerable"]]
    errs = np.array([c["pos_err_mm"] for c in answered], float)
    w2 = [c["within_2sigma"] for c in answered if c["within_2sigma"] is not None]
    return {"pairs": len(cases), "answered": len(answered),
            "answered_pct": round(100.0 * len(answered) / len(cases), 1) if cases else None,
            "median_mm": round(float(np.median(errs)), 1) if errs.size else None,
            "p90_mm": round(float(np.percentile(errs, 90)), 1) if errs.size else None,
            "confident_wrong": sum(1 for c in answered if c["confident_wrong"]),
            "within_2sigma_pct": round(100.0 * sum(w2) / len(w2), 1) if w2 else None,
            "go_drives": sum(1 for c in cases if c["go"] in ("drives", "weak step", "arrives")),
            "go_drives_on_confident_wrong": sum(1 for c in answered if c["confident_wrong"]
                                                and c["go"] in ("drives", "weak step", "arrives"))}


def summary_table(cases):
    """{room kind or "all": {band or "all": figures}} over the kinds and bands present."""
    out = {}
    bands = [band_name(*b) for b in BANDS]
    for kind in [k for k in ROOM_KINDS if any(c["room"] == k for c in cases)] + ["all"]:
        mine = [c for c in cases if kind == "all" or c["room"] == kind]
        out[kind] = {b: figures([c for c in mine if c["band"] == b]) for b in bands}
        out[kind]["all"] = figures(mine)
    return out


def format_table(table):
    def cell(v, fmt):
        return "—" if v is None else fmt % v
    lines = ["| rooms | band | pairs | answered | median mm | p90 mm | confident wrong | within 2σ "
             "| go drives | … on a confident wrong |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for kind, rows in table.items():
        for band, f in rows.items():
            if not f["pairs"]:
                continue
            lines.append("| %s | %s | %d | %s | %s | %s | %d | %s | %d | %d |" % (
                kind, band, f["pairs"], cell(f["answered_pct"], "%.0f %%"), cell(f["median_mm"], "%.1f"),
                cell(f["p90_mm"], "%.1f"), f["confident_wrong"], cell(f["within_2sigma_pct"], "%.0f %%"),
                f["go_drives"], f["go_drives_on_confident_wrong"]))
    return "\n".join(lines)


def failing(case, fail_mm):
    return (not case["answerable"]) or case["confident_wrong"] or case["pos_err_mm"] > fail_mm


def dump(cases, folder, fail_mm, mode):
    """Write the failing cases into ``folder`` (module docstring); → how many."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n = 0
    for i, c in enumerate(cases):
        if not failing(c, fail_mm):
            continue
        target, current, home, changed = c["_scans"]
        d = folder / ("%03d-%s" % (i, c["world"]))
        d.mkdir(exist_ok=True)
        save_scan(d / "target.json", parse_scan(target, path="target"))
        save_scan(d / "current.json", parse_scan(current, path="current"))
        (d / "home-world.json").write_text(json.dumps(home, indent=1) + "\n")
        (d / "changed-world.json").write_text(json.dumps(changed, indent=1) + "\n")
        row = {k: v for k, v in c.items() if k != "_scans"}
        row["resolve"] = "homing solve %s %s --mode %s --json" % (d / "target.json", d / "current.json",
                                                                 mode)
        (d / "case.json").write_text(json.dumps(row, indent=1) + "\n")
        n += 1
    return n


def run(starts=10, generated=20, seed=1, world_seed=WORLD_SEED, mode="robust", workers=1,
        shipped=True, say=None):
    """Every case and the summary table: {"cases": [...], "table": {...}, ...}."""
    with tempfile.TemporaryDirectory(prefix="go-scans-") as tmp:
        pairs = world_pairs(generated, world_seed, tmp, shipped)
    jobs = [(i, label, home, changed, starts, seed, mode)
            for i, (label, home, changed) in enumerate(pairs)]
    cases = []
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            for got in ex.map(world_cases, jobs):
                cases.extend(got)
                if say:
                    say("%s: %d cases" % (got[0]["world"] if got else "?", len(got)))
    else:
        for job in jobs:
            got = world_cases(job)
            cases.extend(got)
            if say:
                say("%s: %d cases" % (job[1], len(got)))
    return {"mode": mode, "seed": seed, "world_seed": world_seed if generated else None,
            "starts_per_world": starts, "worlds": len(pairs), "cases": cases,
            "table": summary_table(cases)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="see the module docstring (tools/go_scans.py): what is "
                                       "measured")
    p.add_argument("--starts", type=int, default=10, help="starts per world (default 10)")
    p.add_argument("--generated", type=int, default=20,
                   help="generated changed world pairs besides the shipped ones (default 20)")
    p.add_argument("--shipped-only", action="store_true", help="only the shipped world pairs")
    p.add_argument("--seed", type=int, default=1, help="draws of the starts and the noise (default 1)")
    p.add_argument("--world-seed", type=int, default=WORLD_SEED,
                   help="the first generated room (default %d)" % WORLD_SEED)
    p.add_argument("--mode", default="robust", choices=MODES, help="solver mode (default robust)")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument("--dump", metavar="DIR", help="write the failing cases' scan files here")
    p.add_argument("--fail-mm", type=float, default=40.0,
                   help="--dump: an answer off by more than this fails (default 40)")
    p.add_argument("--json", action="store_true", help="print the summary and every case as JSON")
    args = p.parse_args(argv)
    generated = 0 if args.shipped_only else args.generated
    problems = []
    if args.starts < 1:
        problems.append("--starts must be at least 1")
    if generated < 0:
        problems.append("--generated must be 0 or more")
    if args.workers < 1:
        problems.append("--workers must be at least 1")
    last = args.world_seed + max(generated, 1)
    if generated and args.world_seed < HELD_OUT[1] and last > HELD_OUT[0]:
        problems.append("rooms %d-%d are kept for the held-out verdict; choose another --world-seed"
                        % (HELD_OUT[0], HELD_OUT[1] - 1))
    if problems:
        for m in problems:
            print("error: %s" % m, file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    got = run(args.starts, generated, args.seed, args.world_seed, args.mode, args.workers,
              shipped=True, say=lambda m: print(m, file=sys.stderr))
    print("%d go-style first scans in %d worlds, %.0f s" % (len(got["cases"]), got["worlds"],
                                                          time.perf_counter() - t0), file=sys.stderr)
    if args.dump:
        n = dump(got["cases"], args.dump, args.fail_mm, args.mode)
        print("%d failing case(s) written to %s" % (n, args.dump), file=sys.stderr)
    for c in got["cases"]:
        c.pop("_scans", None)
    if args.json:
        print(json.dumps(got, sort_keys=True))
    else:
        print("%s mode, rotation estimated; median/p90 over the answers; confident wrong = error > "
              "max(100 mm, 3σ_v)" % args.mode)
        print(format_table(got["table"]))
        for c in got["cases"]:
            if c["confident_wrong"]:
                print("  confident wrong: %s start %s: %.0f mm off, σ_v %.0f mm, φ error %s°, %s; "
                      "go %s"
                      % (c["world"], c["start"], c["pos_err_mm"], c["pos_sigma_mm"],
                         c["rotation"]["error_deg"], "echoes" if c["rotation"]["echo"] else "features",
                         c["go"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
