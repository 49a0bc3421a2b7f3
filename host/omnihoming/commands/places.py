"""``homing places [--db FILE] [--delete NAME] [--json]``: list (or delete) stored places."""

from omnihoming.commands import _common


def add_arguments(p):
    _common.add_db(p)
    p.add_argument("--delete", metavar="NAME", action="append", default=[],
                   help="delete place NAME (may be repeated)")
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
        for place in lib.list():
            scan = {} if place.scan_damaged else place.scan_dict()
            features, meta = scan.get("features"), scan.get("meta")
            rows.append({"name": place.name,
                         "features": len(features) if isinstance(features, list) else 0,
                         "recorded": _recorded(place),
                         "pose": meta.get("pose") if isinstance(meta, dict) else None,
                         "note": place.note, "damage": place.damage})
        path = lib.path
    for row in rows:
        if row["damage"]:
            _common.say("place %r in %s is damaged: %s (record it again with --replace, or "
                        "--delete it)" % (row["name"], path, row["damage"]))
    if args.json:
        print(json.dumps({"db": str(path), "places": rows}, sort_keys=True))
    elif not rows:
        print("no places in %s" % path)
    else:
        print("%-24s %8s  %-19s  %s" % ("place", "features", "recorded", "note"))
        for row in rows:
            print("%-24s %8s  %-19s  %s" % (row["name"], "damaged" if row["damage"]
                                            and not row["features"] else row["features"], row["recorded"], row["note"]))
    return 0
