"""``homing world FILE --change KIND [--seed N] [--out FILE] [--json]``: a changed copy of a world.

Writes a copy of the virtual board's world ``FILE`` (``omniworld/1``; ``default`` or ``sparse`` for
the shipped ones) with the world changed as a robot finds it when it comes back: ``people`` stand
or walk about, ``furniture`` moved, turned, added or taken away, other ``light`` (one side, the
whole room, a lamp switched on), or ``all`` at once (``evaluation/changes.py`` says how much). The
world's places (``target``, ``current``) stay free. Serve the copy with
``homing board --world OUT``: record a place in the world, then home in its changed copy.
The same ``--seed`` writes the same copy. Prints what changed (``--json``: as JSON). Exit 2 on a
world file that cannot be read or used, or an output that cannot be written.
"""

import json
from pathlib import Path

from omnihoming.commands import _common
from omnihoming.errors import BadInput
from omnihoming.evaluation.changes import KINDS, write_changed_world
from omnihoming.fw import FIRMWARE_DIR


def add_arguments(p):
    p.add_argument("file", metavar="FILE",
                   help="the world to change (a world file, or 'default' / 'sparse': the shipped ones)")
    p.add_argument("--change", required=True, choices=KINDS, metavar="KIND",
                   help="what changes: %s" % ", ".join(KINDS))
    p.add_argument("--seed", type=_common.number("--seed", lo=0, hi=2**31 - 1, integer=True), default=1,
                   help="draws of the change (same seed, same copy; default 1)")
    p.add_argument("--out", metavar="FILE",
                   help="where to write the copy (default: NAME-KIND-SEED.json in the current directory)")
    p.add_argument("--json", action="store_true", help="print the changes as JSON")


def shipped_world(name):
    """The path of a shipped world file (``firmware/boards/virtual/worlds/NAME.json``), or None."""
    path = FIRMWARE_DIR / "boards" / "virtual" / "worlds" / ("%s.json" % name)
    return path if path.is_file() else None


def run(args):
    src = Path(args.file)
    if not src.exists() and shipped_world(args.file) is not None:
        src = shipped_world(args.file)
    if src.exists() and not src.is_file():
        raise BadInput("%s: not a world file (a directory or a device, not a file)" % args.file)
    if not src.is_file():
        raise BadInput("%s: no such world file (or shipped world: default, sparse)" % args.file)
    out = Path(args.out) if args.out else Path("%s-%s-%d.json" % (src.stem, args.change, args.seed))
    if out.resolve() == src.resolve():
        raise BadInput("--out %s: that is the world being changed; write the copy elsewhere" % out)
    changes = write_changed_world(src, out, args.change, args.seed)
    if args.json:
        print(json.dumps({"world": str(out), "changed_from": str(src), "changes": changes}))
        return 0
    print(out)
    for c in changes:
        detail = ", ".join("%s %s" % (k, v) for k, v in c.items() if k != "change")
        _common.say("%s: %s" % (c["change"], detail))
    return 0
