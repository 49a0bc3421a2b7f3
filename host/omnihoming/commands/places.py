"""``homing places [--db FILE] [--delete NAME] [--limit N] [--json]``: list (or delete) stored places.

Lists the first ``--limit`` places in name order (default 100; 0 lists all) and how many there are,
so it stays quick with 10⁵ places: only the rows listed are read.
"""

from omnihoming.commands import _common
from omnihoming.errors import BadInput
from omnihoming.scanfile import parse_scan

DEFAULT_LIMIT = 100


def add_arguments(p):
    _common.add_db(p)
    p.add_argument("--delete", metavar="NAME", action="append", default=[],
                   help="delete place NAME (may be repeated)")
    p.add_argument("--limit", metavar="N", type=_common.number("--limit", lo=0, integer=True),
                   default=DEFAULT_LIMIT,
                   help="list at most N places (default: %d; 0: all)" % DEFAULT_LIMIT)
    p.add_argument("--json", action="store_true", help="print the list as JSON")


def _recorded(place):
    import time

    if not place.updated_s:
        return "-"
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(place.updated_s))


def run(args):
    import json

    with _common.library(args, create=False) as lib:
        for name in args.delete:
            lib.delete(name)
            _common.say("deleted %r" % name)
        rows = []
        total = lib.count()
        for place in lib.list(limit=args.limit):
            damage, scan = place.damage, None
            if not place.scan_damaged:
                try:  # checked as where, go and locate read it (a scan file's checks)
                    scan = parse_scan(place.scan_dict(), path="its scan")
                except BadInput as exc:
                    damage = damage or str(exc)
            rows.append({"name": place.name,
                         "features": 0 if scan is None else len(scan.features),
                         "recorded": _recorded(place),
                         "pose": None if scan is None else scan.meta.get("pose"),
                         "note": place.note, "damage": damage})
        path = lib.path
    for row in rows:
        if row["damage"]:
            _common.say("place %r in %s is damaged: %s (record it again with --replace, or "
                        "--delete it)" % (row["name"], path, row["damage"]))
    if args.json:
        print(json.dumps({"db": str(path), "count": total, "places": rows}, sort_keys=True))
    elif not rows:
        print("no places in %s" % path)
    else:
        print("%-24s %8s  %-19s  %s" % ("place", "features", "recorded", "note"))
        for row in rows:
            print("%-24s %8s  %-19s  %s" % (row["name"], "damaged" if row["damage"]
                                            and not row["features"] else row["features"], row["recorded"], row["note"]))
        if total > len(rows):
            print("... %d places in all (--limit 0 lists every one)" % total)
    return 0
