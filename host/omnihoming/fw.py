"""The board's own modules, loaded by the host from the firmware tree.

The firmware's plain-integer modules (edge detection, the link codec, the virtual world) import
under CPython, so the host runs *the same code* the board runs instead of a second copy. They live in
``firmware/`` (the tree that is flashed) and are importable here as ``omnihoming_fw.<name>``::

    from omnihoming.fw import FIRMWARE_DIR
    import omnihoming_fw.edges as edges
"""

import sys
import types
from pathlib import Path

#: The firmware tree, as flashed to the board (this package is installed editable from the repo).
FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware"

if "omnihoming_fw" not in sys.modules:
    _pkg = types.ModuleType("omnihoming_fw", "The firmware tree, imported under CPython.")
    _pkg.__path__ = [str(FIRMWARE_DIR)]
    sys.modules["omnihoming_fw"] = _pkg
