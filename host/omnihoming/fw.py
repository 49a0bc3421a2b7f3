"""The one door from the host to the firmware tree: the board's own modules, imported under CPython.

The firmware's plain-integer modules (edge detection, the link codec, the virtual world and its
sensors, the stepper ramp) import under CPython, so the host runs *the same code* the board runs
instead of a second copy. Every host module, test and tool takes them from here, and only from
here (``tests/test_architecture_layers.py`` fails on any other way in)::

    from omnihoming.fw import FIRMWARE_DIR, edges, wire, world

The tree (``firmware/`` in the repository, the one that is flashed) is installed as the package
``omnihoming_fw``: a wheel carries a copy of it (setup.py), an editable install maps the name onto
the checkout's ``firmware/``. Run from a source tree without any install, the checkout's
``firmware/`` is registered under that name here, before anything is imported from it. The
package name is the host's business: the firmware never names it (a module that needs its
sibling imports it flat, as the board does, or relatively when it runs inside this package).
"""

import importlib.util
import sys
import types
from pathlib import Path


def _installed_tree():
    """The directory of the installed ``omnihoming_fw`` (the one holding main.py), or None."""
    try:
        spec = importlib.util.find_spec("omnihoming_fw")
    except (ImportError, ValueError):
        return None
    for entry in (spec.submodule_search_locations or []) if spec else []:
        if (Path(entry) / "main.py").is_file():
            return Path(entry).resolve()
    return None


_CHECKOUT_TREE = Path(__file__).resolve().parents[2] / "firmware"

#: The firmware tree, as flashed to the board: the installed package's (a wheel's copy, or the
#: checkout's ``firmware/`` for an editable install).
FIRMWARE_DIR = _installed_tree() or _CHECKOUT_TREE

if "omnihoming_fw" not in sys.modules and _installed_tree() is None:
    _pkg = types.ModuleType("omnihoming_fw", "The firmware tree, imported under CPython.")
    _pkg.__path__ = [str(FIRMWARE_DIR)]
    sys.modules["omnihoming_fw"] = _pkg

# The firmware modules the host uses (each imports under CPython; none touches hardware there).
from omnihoming_fw import edges, wire  # noqa: E402  (edge detection; the board's link codec)
from omnihoming_fw.boards.rp2040 import ramp  # noqa: E402  (the stepper's acceleration ramp)
from omnihoming_fw.boards.virtual import sensors, world  # noqa: E402  (the virtual board's room)
from omnihoming_fw.main import BOARD_BY_PLATFORM  # noqa: E402  (sys.platform -> board kind)

# ... and the names of theirs the host uses most, by their own names
Noise = sensors.Noise  # the virtual board's xorshift32 stream
ROBOT_RADIUS_MM = world.ROBOT_RADIUS_MM
World = world.World  # the virtual room: walls, boxes, people, light; the ray caster
WorldError = world.WorldError

__all__ = ["BOARD_BY_PLATFORM", "FIRMWARE_DIR", "Noise", "ROBOT_RADIUS_MM", "World", "WorldError",
           "edges", "ramp", "sensors", "wire", "world"]
