"""The board's own modules, loaded by the host from the firmware tree.

The firmware's plain-integer modules (edge detection, the link codec, the virtual world) import
under CPython, so the host runs *the same code* the board runs instead of a second copy. The tree
(``firmware/`` in the repository, the one that is flashed) is installed as the package
``omnihoming_fw``: a wheel carries a copy of it (setup.py), an editable install maps the name onto
the checkout's ``firmware/``. Either way::

    from omnihoming.fw import FIRMWARE_DIR
    import omnihoming_fw.edges as edges

Run from a source tree without any install, the checkout's ``firmware/`` is registered under that
name here.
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
