"""How far a homing answer can be trusted: solve at random free poses around a place, against truth.

    .venv/bin/python tools/lost_stats.py                  # 300 draws, seed 5, robust mode
    .venv/bin/python tools/lost_stats.py --draws 600 --seed 2 --json

On the default world's virtual board, the place is scanned at the target (heading 0); then poses are
drawn around it (a third each 0-60 mm, 0-400 mm, 300-3000 mm away, heading 0; poses the board
refuses are skipped), scanned and solved. Prints what the homing loop's trust checks rest on
(host/omnihoming/homing.py ``supports``): the largest relative error of answers carried by at
least MIN_PAIRS_USED pairs, the pair counts of answers that are off by more than 50 mm and 30 %,
the largest σ_l / l of the good answers, and pairs / agreement / σ_l of the answers within 40 mm.
"""

import argparse
import json
import math
import random
import sys

from omnihoming.acquire import take_scan
from omnihoming.rig.virtual import VirtualBoard, default_world
from omnihoming.link.session import Device
from omnihoming.homing import MIN_PAIRS_USED
from omnihoming.method.solve import solve
from omnihoming.report import truth_errors


def draw(draws=300, seed=5, mode="robust"):
    rng = random.Random(seed)
    board = VirtualBoard(world=default_world())
    rows = []
    try:
        with Device(board.start()) as dev:
            (tx, ty, _), _ = dev.pose()
            target = take_scan(dev)[0]
            for _ in range(draws):
                d = rng.choice([rng.uniform(0, 60), rng.uniform(0, 400), rng.uniform(300, 3000)])
                b = rng.uniform(0, 2 * math.pi)
                _, blocked = dev.pose(set_to=(tx + d * math.cos(b), ty + d * math.sin(b), 0.0))
                if blocked:
                    continue
                cur = take_scan(dev)[0]
                sol = solve(target, cur, mode=mode, details=False)
                (xc, yc) = cur.true_position_mm()
                truth = math.dist((xc, yc), (tx, ty))
                e = truth_errors(sol, target, cur)
                u = sol.uncertainty
                rows.append({"d_mm": truth, "answerable": sol.answerable, "l_mm": sol.l_mm,
                             "err_mm": None if e is None else e[0], "used": u["pairs_used"],
                             "agreement": u["agreement"], "l_sigma_mm": u["l_sigma_mm"]})
    finally:
        board.stop()
    return rows


def summarise(rows):
    ans = [r for r in rows if r["answerable"]]
    carried = [r for r in ans if r["used"] >= MIN_PAIRS_USED]
    wrong = [r for r in ans if r["err_mm"] > max(50.0, 0.3 * r["d_mm"])]
    near = [r for r in carried if r["l_mm"] <= 40.0]
    return {
        "poses": len(rows), "answered": len(ans), "carried_by_min_pairs": len(carried),
        "max_rel_error_carried_beyond_300mm": max(
            (r["err_mm"] / r["d_mm"] for r in carried if r["d_mm"] > 300), default=None),
        "wrong_answers_pairs_used": sorted(r["used"] for r in wrong),
        "max_sigma_fraction_carried": max(
            (r["l_sigma_mm"] / r["l_mm"] for r in carried if r["l_mm"] > 30 and r not in wrong),
            default=None),
        "within_40mm": {"n": len(near),
                        "pairs_used_min": min((r["used"] for r in near), default=None),
                        "agreement_min": min((r["agreement"] for r in near), default=None),
                        "l_sigma_mm_max": max((r["l_sigma_mm"] for r in near), default=None)},
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--draws", type=int, default=300)
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--mode", default="robust")
    p.add_argument("--json", action="store_true", help="print every pose's row too")
    args = p.parse_args(argv)
    rows = draw(args.draws, args.seed, args.mode)
    out = summarise(rows)
    if args.json:
        out["rows"] = rows
    print(json.dumps(out, indent=None if args.json else 2, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
