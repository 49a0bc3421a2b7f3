"""``homing places [--db FILE] [--delete NAME] [--limit N] [--json]``: list (or delete) stored places.

Listing reads the per-place summary the library keeps (feature count, pose), never the scans, so it
stays quick with 10⁵ places; ``--limit`` (default 100 in the table, 0 for all) bounds what is printed.
"""

from omnihoming.commands import _common

DEFAULT_LIMIT = 100


def add_arguments(p):
    _common.add_db(p)
    p.add_argument("--delete", metavar="NAME", action="append", default=[],
                   help="delete place NAME (may be repeated)")
    p.add_argument("--limit", metavar="N", type=int, default=None,
                   help="list at most N places (default: %d in the table, all with --json; 0: all)"
                        % DEFAULT_LIMIT)
    p.add_argument("--json", action="store_true", help="print the list as JSON")


def run(args):
    import json
    import time

    from omnihoming.errors import BadInput

    if args.limit is not None and args.limit < 0:
        raise BadInput("--limit must be 0 (all) or a positive count, got %d" % args.limit)
    limit = args.limit if args.limit is not None else (0 if args.json else DEFAULT_LIMIT)
    with _common.library(args, create=False) as lib:
        for name in args.delete:
            lib.delete(name)
            _common.say("deleted %r" % name)
        total = lib.count()
        rows = []
        for name, updated_s, note, n_features, pose in lib.summaries(limit or None):
            rows.append({"name": name, "features": n_features,
                         "recorded": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(updated_s)),
                         "pose": pose, "note": note})
        path = lib.path
    if args.json:
        print(json.dumps({"db": str(path), "count": total, "places": rows}, sort_keys=True))
    elif not rows:
        print("no places in %s" % path)
    else:
        print("%-24s %8s  %-19s  %s" % ("place", "features", "recorded", "note"))
        for row in rows:
            print("%-24s %8s  %-19s  %s" % (row["name"], row["features"], row["recorded"], row["note"]))
        if total > len(rows):
            print("... %d places in all (--limit 0 lists every one)" % total)
    return 0
