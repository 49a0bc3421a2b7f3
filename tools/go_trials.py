"""Homing trials on virtual boards: `go` from random starts, as many times as asked, in the world
where the place was recorded or in a changed copy of it.

    .venv/bin/python tools/go_trials.py headings          # 8 starts 0.4-1.5 m away, random headings
    .venv/bin/python tools/go_trials.py starts            # 20 starts 0.3-2 m away (random headings)
    .venv/bin/python tools/go_trials.py starts --trials 40 --seed 3 --json
    .venv/bin/python tools/go_trials.py starts --heading 0  # every start facing the place's way
    .venv/bin/python tools/go_trials.py changed           # 4 starts 0.4-2 m away in each changed world
    .venv/bin/python tools/go_trials.py changed --trials 10 --generated 8 --json
    .venv/bin/python tools/go_trials.py changed --generated 10 --world-seed 70300 --seed 11

The place is recorded at its world's target, heading 0. ``headings`` and ``starts`` use the
default world as it is. ``changed`` records the place in a world and starts the robot in a changed
copy of it (``homing world``): the shipped pairs ``CHANGED_WORLDS`` (the sparse world with people,
moved furniture, other light and all at once; the default world with all at once) and, with
``--generated N``, N generated rooms (the evaluation's textured ones and sparse ones by turns, the
kinds of change in turn, people standing about the place) — ``--trials`` starts in each.

Each start is drawn uniformly in distance and bearing around the place, with a uniform heading in
[0, 360); the board is asked to put the robot there (``pose --set``'s request) and a start it
refuses — inside an obstacle or outside the room — is counted and drawn again. Then what
``homing go`` does runs: the first scan must find the place near (``locate.require_near``, as
``go`` asks; ``--no-locate`` skips it), then the loop (the same ``home_to`` with its exploratory
moves on doubtful answers, the same virtual differential-drive mover, motion errors at
``--motion-noise``, a fresh noise seed per trial). Per trial: scans, exploratory moves, bumps,
arrived / lost / not near / not arrived, the true distance at the end, and the steps driven on a
confident wrong answer (error > max(100 mm, 3 σ_v) against the truth, ``evaluation.evaluate``; the
last chance on a remembered answer counts as driven on the answer of the scan it came from) and
the steps driven on the pose two scans gave together (``joint``: ``homing.joint_answer``).
The summary counts arrivals within ``--within`` mm in at most ``--scans`` scans, any arrival
claimed farther than ``--within`` from the place (a false arrival) and the steps driven on a
confident wrong answer, and a table of what became of the trials by world (``outcome``: home,
late, false arrival, not near, unanswered at the start or later, lost, blocked, step limit; and
the bumps). Exit status 0 always.
"""

import argparse
import json
import math
import random
import sys
import tempfile
from pathlib import Path

from omnihoming.acquire import take_scan
from omnihoming.evaluation.changes import KINDS, changed_world
from omnihoming.evaluation.evaluate import confident_wrong, position_sigma_mm
from omnihoming.evaluation.worlds import random_scene
from omnihoming.fw import FIRMWARE_DIR
from omnihoming.homing import DEFAULT_MODE, EXPLORE_MM, EXPLORE_MOVES, VirtualMover, home_to
from omnihoming.link.session import Device
from omnihoming.locate import NotNear, require_near
from omnihoming.method.geometry import polar_to_xy
from omnihoming.places import PlaceLibrary
from omnihoming.scanfile import parse_scan, scan_to_doc

WORLDS = FIRMWARE_DIR / "boards" / "virtual" / "worlds"
#: experiment -> (starts, nearest, farthest mm)
EXPERIMENTS = {"headings": (8, 400.0, 1500.0), "starts": (20, 300.0, 2000.0), "changed": (4, 400.0, 2000.0)}
#: The shipped (home world, changed copy) pairs of the ``changed`` experiment.
CHANGED_WORLDS = (("sparse.json", "sparse-people.json"), ("sparse.json", "sparse-furniture.json"),
                  ("sparse.json", "sparse-light.json"), ("sparse.json", "sparse-all.json"),
                  ("default.json", "default-all.json"))
#: First room of the ``--generated`` worlds (apart from the evaluation's seeds).
GENERATED_SEED = 70260


def generated_worlds(n, folder, seed=GENERATED_SEED):
    """``n`` (home world, changed copy) files written into ``folder``: generated rooms, the
    evaluation's and sparse ones by turns, the kinds of change in turn; the place is the room's
    first target, and the change leaves it free (people stand about it)."""
    out = []
    for k in range(n):
        rooms = ("evaluation", "sparse")[k % 2]
        kind = KINDS[(k // 2) % len(KINDS)]
        d, pairs = random_scene(seed + k, n_pairs=1, rooms=rooms)
        if not pairs:
            continue
        d["places"] = {"target": list(pairs[0][0])}
        changed, _ = changed_world(d, kind, seed + k, keep_clear=[pairs[0][0]])
        home = Path(folder) / ("%s-%d.json" % (rooms, seed + k))
        copy = Path(folder) / ("%s-%d-%s.json" % (rooms, seed + k, kind))
        home.write_text(json.dumps(d))
        copy.write_text(json.dumps(changed))
        out.append((home, copy))
    return out


def _driven_on_confident_wrong(result):
    """The steps of a run that moved the robot on an answer that was confidently wrong: its own
    answer, or for the last chance on a remembered answer (a step with ``remembered_from``) the
    answer of the step that gave it, as that step's scan said it."""
    n = 0
    by_number = {s.step: s for s in result.steps}
    for move in result.steps:
        s = move
        if getattr(move, "remembered_from", None) is not None:
            s = by_number.get(move.remembered_from, move)
        elif getattr(s, "explore", False):
            continue  # a short exploratory move does not act on the answer's distance
        if not move.moved_mm or not s.answerable or s.true_error_mm is None or s.true_alpha_deg is None:
            continue
        ax, ay = polar_to_xy(s.l_mm, s.alpha_deg if s.alpha_deg is not None else s.true_alpha_deg)
        tx, ty = polar_to_xy(s.true_error_mm, s.true_alpha_deg)
        unc = s.uncertainty
        if confident_wrong(math.hypot(ax - tx, ay - ty),
                           position_sigma_mm(s.l_mm, unc.get("l_sigma_mm"), unc.get("alpha_sigma_deg"))):
            n += 1
    return n


def _trials_in(home_world, start_world, n, lo, hi, rng, seed, noise, tolerance, max_steps, mode,
               heading, gate, explore, say, label, first_index, explore_mm=EXPLORE_MM):
    from omnihoming.rig.virtual import VirtualBoard

    out = []
    refused = 0
    lib_dir = tempfile.TemporaryDirectory(prefix="go-trials-")
    lib = PlaceLibrary(Path(lib_dir.name) / "places.sqlite")
    home_board = VirtualBoard(world=home_world)
    try:
        with Device(home_board.start()) as dev:
            (tx, ty, _), _ = dev.pose()
            dev.pose(set_to=(tx, ty, 0.0))
            target = parse_scan(scan_to_doc(take_scan(dev, raw=True)[0]), path="target")
            lib.put("target", scan_to_doc(target))
    finally:
        home_board.stop()
    board = VirtualBoard(world=start_world)
    try:
        with Device(board.start()) as dev:
            for k in range(n):
                while True:
                    d = rng.uniform(lo, hi)
                    b = rng.uniform(0.0, 2.0 * math.pi)
                    h = round(rng.uniform(0.0, 360.0), 2) if heading is None else heading
                    start = (round(tx + d * math.cos(b)), round(ty + d * math.sin(b)), h)
                    _, blocked = dev.pose(set_to=start)
                    if not blocked:
                        break
                    refused += 1
                first = take_scan(dev, raw=True)[0]
                row = {"world": label, "start": start, "start_mm": round(math.dist(start[:2], (tx, ty))),
                       "not_near": False, "explored": 0, "driven_on_confident_wrong": 0,
                       "joint": 0}
                try:
                    if gate:
                        require_near(lib, first, "target")
                except NotNear as exc:
                    row.update(arrived=False, lost=False, not_near=True, scans=1, bumps=0,
                               answered_any=False,
                               final_mm=row["start_mm"], reason=str(exc))
                else:
                    result = home_to(dev, "target", target,
                                     VirtualMover(dev, noise=noise, seed=seed * 1000 + first_index + k),
                                     tolerance_mm=tolerance, max_steps=max_steps, mode=mode,
                                     first_scan=first, explore_moves=explore,
                                     explore_mm=explore_mm)
                    row.update(arrived=result.arrived, lost=result.lost, scans=len(result.steps),
                               bumps=result.bumps, explored=result.explored,
                               answered_any=any(st.answerable for st in result.steps),
                               final_mm=round(result.final_true_distance_mm, 1),
                               reason=result.reason,
                               driven_on_confident_wrong=_driven_on_confident_wrong(result),
                               joint=sum(1 for st in result.steps if st.joint))
                out.append(row)
                say("%3d %-28s start %5d,%5d heading %6.2f (%4d mm): %-12s %d scan(s), %d explored, "
                    "%d bump(s), ends %.0f mm from the place%s%s" % (
                        first_index + k + 1, label, start[0], start[1], start[2], row["start_mm"],
                        "arrived" if row["arrived"] else ("lost" if row["lost"] else
                                                          "not near" if row["not_near"] else
                                                          "not arrived"),
                        row["scans"], row["explored"], row["bumps"], row["final_mm"],
                        "" if row["arrived"] else " (%s)" % row["reason"],
                        " [%d step(s) on a confident wrong answer]" % row["driven_on_confident_wrong"]
                        if row["driven_on_confident_wrong"] else ""))
    finally:
        board.stop()
        lib.close()
        lib_dir.cleanup()
    return out, refused


#: What became of a trial (``outcome``), in the order the summary's table shows them.
OUTCOMES = ("home", "late", "false arrival", "not near", "unanswered at the start", "unanswered",
            "lost", "blocked", "step limit")


def outcome(row, within, scans):
    """What became of one trial: home (arrived within ``within`` mm in at most ``scans`` scans),
    late (arrived so, in more scans), a false arrival (arrival claimed farther than ``within``),
    not near (the first check refused), unanswered at the start (no answer from the first scan
    on), unanswered (no answer after some), lost (answers too weak to drive on), blocked, or the
    step limit."""
    if row["arrived"]:
        if row["final_mm"] > within:
            return "false arrival"
        return "home" if row["scans"] <= scans else "late"
    if row["not_near"]:
        return "not near"
    reason = row.get("reason") or ""
    if reason.startswith("no answer"):
        return "unanswered" if row.get("answered_any") else "unanswered at the start"
    if row["lost"]:
        return "lost"
    if reason.startswith("blocked"):
        return "blocked"
    return "step limit"


def by_world(rows, within, scans):
    """{world: {"trials", each outcome's count, "bumps"}} and the same for every world as "all"."""
    out = {}
    for r in rows:
        for key in (r["world"], "all"):
            w = out.setdefault(key, dict({"trials": 0, "bumps": 0}, **{k: 0 for k in OUTCOMES}))
            w["trials"] += 1
            w[outcome(r, within, scans)] += 1
            w["bumps"] += r["bumps"]
    return out


def run(experiment, trials=None, seed=1, noise=1.0, tolerance=20.0, max_steps=8, within=50.0,
        scans=3, mode=DEFAULT_MODE, heading=None, gate=True, say=print, worlds=None, generated=0,
        explore=EXPLORE_MOVES, explore_mm=EXPLORE_MM, world_seed=GENERATED_SEED):
    """The trials of ``experiment`` (``EXPERIMENTS``) and their summary (a dict, ``trials_detail``
    holding every trial). ``worlds``: (home world, start world) file pairs (default: the default
    world as it is; for ``changed`` the shipped ``CHANGED_WORLDS``), ``generated``: that many
    generated changed worlds more (``changed``), ``trials`` starts in each."""
    n_default, lo, hi = EXPERIMENTS[experiment]
    n = trials or n_default
    rng = random.Random(seed)
    if worlds is None:
        worlds = ([(WORLDS / a, WORLDS / b) for a, b in CHANGED_WORLDS] if experiment == "changed"
                  else [(WORLDS / "default.json", WORLDS / "default.json")])
    out, refused = [], 0
    with tempfile.TemporaryDirectory(prefix="go-trials-worlds-") as tmp:
        pairs = list(worlds) + (generated_worlds(generated, tmp, world_seed) if generated else [])
        for home, start in pairs:
            label = Path(start).stem if Path(start) != Path(home) else Path(home).stem
            got, r = _trials_in(Path(home), Path(start), n, lo, hi, rng, seed, noise, tolerance,
                                max_steps, mode, heading, gate, explore, say, label, len(out),
                                explore_mm)
            out.extend(got)
            refused += r
    good = sum(1 for r in out if r["arrived"] and r["final_mm"] <= within and r["scans"] <= scans)
    false = sum(1 for r in out if r["arrived"] and r["final_mm"] > within)
    summary = {"experiment": experiment, "trials": len(out), "seed": seed, "motion_noise": noise,
               "heading": heading, "worlds": len(pairs), "explore_moves": explore,
               "explore_mm": explore_mm, "world_seed": world_seed if generated else None,
               "refused_starts": refused, "arrived": sum(r["arrived"] for r in out),
               "arrived_within_mm_in_scans": good, "within_mm": within, "max_scans": scans,
               "false_arrivals": false, "lost": sum(r["lost"] for r in out),
               "not_near": sum(r["not_near"] for r in out), "locate_gate": gate,
               "explored": sum(r["explored"] for r in out),
               "steps_driven_on_confident_wrong": sum(r["driven_on_confident_wrong"] for r in out),
               "joint_steps": sum(r["joint"] for r in out),
               "worst_arrival_mm": max([r["final_mm"] for r in out if r["arrived"]], default=None),
               "by_world": by_world(out, within, scans),
               "trials_detail": out}
    return summary


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("experiment", choices=sorted(EXPERIMENTS))
    p.add_argument("--trials", type=int,
                   help="starts per world (default: 8 headings, 20 starts, 4 changed)")
    p.add_argument("--seed", type=int, default=1, help="draws of the starts and of the motion noise")
    p.add_argument("--motion-noise", type=float, default=1.0)
    p.add_argument("--heading", type=float, help="every start faces this way (default: random)")
    p.add_argument("--generated", type=int, default=0,
                   help="changed: this many generated changed worlds besides the shipped ones")
    p.add_argument("--scans", type=int, default=None,
                   help="count arrivals in at most this many scans (default 3; changed: 4)")
    p.add_argument("--world-seed", type=int, default=GENERATED_SEED,
                   help="changed: the first generated room's seed (default %d)" % GENERATED_SEED)
    p.add_argument("--explore-mm", type=float, default=EXPLORE_MM,
                   help="length of an exploratory move (default %g)" % EXPLORE_MM)
    p.add_argument("--explore", type=int, default=EXPLORE_MOVES,
                   help="exploratory moves a run may make on doubtful answers (default %d)" % EXPLORE_MOVES)
    p.add_argument("--no-locate", action="store_true",
                   help="skip go's first check that the place is near")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = p.parse_args(argv)
    scans = args.scans or (4 if args.experiment == "changed" else 3)
    summary = run(args.experiment, args.trials, args.seed, args.motion_noise, heading=args.heading,
                  gate=not args.no_locate, scans=scans, generated=args.generated, explore=args.explore,
                  explore_mm=args.explore_mm, world_seed=args.world_seed,
                  say=(lambda m: print(m, file=sys.stderr)) if args.json else print)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        print("%s: %d/%d arrived within %.0f mm in <= %d scans; %d false arrival(s); %d lost; "
              "%d not near; %d exploratory move(s); %d step(s) driven on a confident wrong answer; "
              "%d start(s) refused; worst arrival %s mm" % (
                  summary["experiment"], summary["arrived_within_mm_in_scans"], summary["trials"],
                  summary["within_mm"], summary["max_scans"], summary["false_arrivals"],
                  summary["lost"], summary["not_near"], summary["explored"],
                  summary["steps_driven_on_confident_wrong"], summary["refused_starts"],
                  summary["worst_arrival_mm"]))
        print(world_table(summary))
    return 0


def world_table(summary):
    """The summary's outcomes by world, as a Markdown table (home within the summary's limits)."""
    table = summary["by_world"]
    kinds = [k for k in OUTCOMES if k != "home" and any(w[k] for w in table.values())]
    lines = ["| world | home | %s | bumps |" % " | ".join(kinds),
             "|---|---|%s---|" % ("---|" * len(kinds))]
    for name, w in sorted(table.items(), key=lambda kv: (kv[0] == "all", kv[0])):
        lines.append("| %s | %d/%d | %s | %d |" % (name, w["home"], w["trials"],
                                                   " | ".join(str(w[k]) for k in kinds), w["bumps"]))
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
