"""Wiring of the virtual board: the only module that constructs its (simulated) hardware.

The rig's physical set-up is not firmware: the launcher (host/omnihoming/rig/virtual.py) writes it to
``virtual_rig.json`` in the board's directory (the unix port's working directory) — world file,
robot pose (``pose_mm``, ``heading_cdeg``), replayed scan, noise seed, real-time clock.
``OMNIHOMING_RIG`` may name another file (tests). Without a file the rig is the shipped default
world from its target place, heading 0, seed 1.

Exports what the scan sequencer uses (docs/ARCHITECTURE.md "Board wiring interface"): ``turntable``,
``line``, ``sonar``, ``clock``, ``pose``, ``work``, plus ``BOARD_KIND``, ``BOARD_ID`` and ``FW_CONFIG``.
"""

import json
import os

from boards.virtual import sensors

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731 - CPython stand-in

BOARD_KIND = const(0)
FW_CONFIG = {}
RIG_FILE = "virtual_rig.json"


def _rig_config():
    path = os.getenv("OMNIHOMING_RIG") or RIG_FILE
    try:
        f = open(path)
    except OSError:
        return {}
    with f:
        return json.load(f)


def _default_world():
    here = __file__.rsplit("/", 1)[0] if "/" in __file__ else "."
    return here + "/worlds/default.json"


_cfg = _rig_config()
rig = sensors.make_rig(world_path=_cfg.get("world") or _default_world(),
                       pose_mm=_cfg.get("pose_mm"), seed=_cfg.get("seed", 1),
                       realtime=bool(_cfg.get("realtime", False)), replay=_cfg.get("replay"),
                       step_period_us=_cfg.get("step_period_us", sensors.STEP_PERIOD_US),
                       heading_cdeg=_cfg.get("heading_cdeg", 0), lazy=True)
#: This board's identity in INFO (``board_id``): the launcher draws it once per board directory, so
#: a restarted board keeps it and another board on the same device path has another one.
BOARD_ID = int(_cfg.get("board_id", 0)) & 0x3FFFFFFF
del _cfg

turntable = rig.turntable
line = rig.line
sonar = rig.sonar
clock = rig.clock
pose = rig.pose
#: The board's own work between commands: one slice of the render a pose change started (True
#: while more remains); the service calls it when no byte is waiting, and finishes it before a scan.
work = rig.work
