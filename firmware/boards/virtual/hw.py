"""Wiring of the virtual board: the only module that constructs its (simulated) hardware.

The rig's physical set-up is not firmware: the launcher (host/omnihoming/rig/virtual.py) writes it to
``virtual_rig.json`` in the board's directory (the unix port's working directory) — world file,
robot pose, replayed scan, noise seed, real-time clock. ``OMNIHOMING_RIG`` may name another file
(tests). Without a file the rig is the shipped default world from its target place, seed 1.

Exports what the scan sequencer uses (docs/INTERFACES.md "Board wiring interface"): ``turntable``,
``line``, ``sonar``, ``clock``, ``pose``, plus ``BOARD_KIND`` and ``FW_CONFIG``.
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

# The virtual turntable steps 0.1 degree in 0.5 ms. The sonar's ping blocks for the echo's flight
# (up to 58.3 ms at 10 m) and pings may start only every cycle_us (60.3 ms), so the ten steps of
# one degree (5 ms) fit beside the longest echo: 5 + 58.3 < 64.1 ms = 1.1 x the flight time, and
# the scan is paced by the sonar's time of flight (1.034 x), not by the motor. A slower table
# (the rig's 5 ms default) would need 50 ms + echo per degree: 1.15 x or more.
STEP_PERIOD_US = const(500)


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
                       step_period_us=_cfg.get("step_period_us", STEP_PERIOD_US))
del _cfg

turntable = rig.turntable
line = rig.line
sonar = rig.sonar
clock = rig.clock
pose = rig.pose
