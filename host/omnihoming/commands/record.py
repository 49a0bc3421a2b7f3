"""``homing record NAME [--port DEV] [--db FILE] [--replace] [--json]``: scan here, store as NAME."""

from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.places import check_name
from omnihoming.rig.connect import close_device
from omnihoming.scanfile import scan_to_doc


def add_arguments(p):
    p.add_argument("name", metavar="NAME", help="the place's name")
    _common.add_port(p)
    _common.add_db(p)
    _common.add_virtual_start(p)
    p.add_argument("--replace", action="store_true", help="record NAME again if it exists")
    p.add_argument("--note", default="", help="a note stored with the place")
    p.add_argument("--json", action="store_true", help="print what was stored as JSON")


def run(args):
    import json

    check_name(args.name)
    with _common.library(args) as lib:
        if not args.replace:
            lib.check_new(args.name)  # refused before a scan is spent on it
        dev, board = _common.open_board(args)
        try:
            # Raw profiles too: the place keeps what the board saw, for plots and re-extraction.
            scan, stats = take_scan(dev, raw=True)
        finally:
            close_device(dev, board)
        place = lib.put(args.name, scan_to_doc(scan), note=args.note, replace=args.replace)
    out = {"place": place.name, "db": str(lib.path), "features": len(scan.features),
           "pose": scan.meta.get("pose"), "stats": stats}
    if args.json:
        print(json.dumps(out, sort_keys=True))
    else:
        _common.say("recorded %r: %d features (%s)" % (place.name, len(scan.features), lib.path))
    return 0
