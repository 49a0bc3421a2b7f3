"""``homing record NAME [--port DEV] [--db FILE] [--replace] [--json]``: scan here, store as NAME.

``homing record NAME --scan FILE`` stores the omniscan/1 file instead of scanning (no board), and
``homing record --scan FILE...`` stores many at once, each under its file's stem (``dock.json`` →
``dock``): every file is read and checked first, then all are stored in one transaction, or none.
"""

from pathlib import Path

from omnihoming import progress
from omnihoming.acquire import take_scan
from omnihoming.commands import _common
from omnihoming.errors import BadInput, HomingError
from omnihoming.places import check_name
from omnihoming.scanfile import load_scan, scan_to_doc


def add_arguments(p):
    p.add_argument("name", metavar="NAME", nargs="?",
                   help="the place's name (without it, --scan stores each file under its stem)")
    p.add_argument("--scan", metavar="FILE", nargs="+",
                   help="store omniscan/1 file(s) instead of scanning with the board")
    _common.add_board_and_library(p)
    p.add_argument("--replace", action="store_true", help="record NAME again if it exists")
    p.add_argument("--note", default="", help="a note stored with the place")
    p.add_argument("--json", action="store_true", help="print what was stored as JSON")


def _from_files(args, counts):
    """(name, omniscan/1 dict, Scan) for each --scan file, read one at a time (the library checks
    them all before it writes any); ``counts`` gets (name, features) of each."""
    if args.name is not None and len(args.scan) != 1:
        raise BadInput("record NAME --scan takes one file (got %d); without NAME each file is "
                       "stored under its stem" % len(args.scan))
    _common.refuse_board_options(args, "stores files")
    seen = {}
    for path in progress.tracked(args.scan, "reading scan files", "file"):
        name = args.name if args.name is not None else Path(path).stem
        try:
            check_name(name)
        except BadInput as exc:
            raise BadInput("%s: %s (name the place: homing record NAME --scan FILE)" % (path, exc)) \
                from None
        if name in seen:
            raise BadInput("%s and %s would both be stored as %r" % (seen[name], path, name))
        seen[name] = path
        scan = load_scan(path)
        counts.append((name, len(scan.features or [])))
        yield name, scan_to_doc(scan), scan


def _record_files(args):
    import json

    counts = []
    with _common.library(args) as lib:
        lib.put_many(_from_files(args, counts), note=args.note, replace=args.replace)
        path = lib.path
    out = {"places": [{"place": n, "features": k} for n, k in counts], "db": str(path)}
    if args.json:
        print(json.dumps(out, sort_keys=True))
    elif len(counts) == 1:  # the result: on stdout, as every command's
        print("recorded %r: %d features from %s (%s)" % (counts[0][0], counts[0][1],
                                                          args.scan[0], path))
    else:
        print("recorded %d places from files (%s)" % (len(counts), path))
    return 0


def run(args):
    import json

    if args.scan:
        return _record_files(args)
    if args.name is None:
        raise BadInput("record needs NAME (to scan here) or --scan FILE...")
    check_name(args.name)
    with _common.library(args) as lib:
        if not args.replace:
            lib.check_new(args.name)  # refused before a scan is spent on it
        lib.check_writable()  # so is a library this process cannot write
        with _common.board(args) as b:
            # Raw profiles too: the place keeps what the board saw, for plots and re-extraction.
            scan, stats = take_scan(b.device, raw=True)
        try:
            place = lib.put(args.name, scan_to_doc(scan), note=args.note, replace=args.replace)
        except HomingError as exc:  # the library failed after the scan: keep the scan
            saved = _common.rescue_scan(scan, args.name)
            raise type(exc)("%s; the scan just taken is saved in %s" % (exc, saved)
                            if saved else "%s; the scan could not be saved either" % exc,
                            exc.status) from None
    out = {"place": place.name, "db": str(lib.path), "features": len(scan.features),
           "pose": scan.meta.get("pose"), "stats": stats}
    if args.json:
        print(json.dumps(out, sort_keys=True))
    else:
        print("recorded %r: %d features (%s)" % (place.name, len(scan.features), lib.path))
    return 0
