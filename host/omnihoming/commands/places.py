"""``homing places [--db FILE] [--delete NAME] [--json]``: list (or delete) stored places."""

from omnihoming.commands import _common


def add_arguments(p):
    _common.add_db(p)
    p.add_argument("--delete", metavar="NAME", action="append", default=[],
                   help="delete place NAME (may be repeated)")
    p.add_argument("--json", action="store_true", help="print the list as JSON")


def run(args):
    import json
    import time

    with _common.library(args, create=False) as lib:
        for name in args.delete:
            lib.delete(name)
            _common.say("deleted %r" % name)
        rows = []
        for place in lib.list():
            scan = place.scan_dict()
            rows.append({"name": place.name, "features": len(scan.get("features") or []),
                         "recorded": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(place.updated_s)),
                         "pose": (scan.get("meta") or {}).get("pose"), "note": place.note})
        path = lib.path
    if args.json:
        print(json.dumps({"db": str(path), "places": rows}, sort_keys=True))
    elif not rows:
        print("no places in %s" % path)
    else:
        print("%-24s %8s  %-19s  %s" % ("place", "features", "recorded", "note"))
        for row in rows:
            print("%-24s %8d  %-19s  %s" % (row["name"], row["features"], row["recorded"], row["note"]))
    return 0
