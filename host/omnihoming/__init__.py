"""omnihoming: home a robot to places it has scanned (the ``homing`` command's library).

The Python API, each name loaded from its module on first use (``import omnihoming`` imports
nothing else, so the CLI starts fast)::

    from omnihoming import load_scan, solve

    answer = solve(load_scan("there.json"), load_scan("here.json"), mode="robust")
    answer.l_mm, answer.alpha_deg, answer.home_heading_deg, answer.uncertainty["l_sigma_mm"]

Scans: ``load_scan(path)`` / ``save_scan(path, scan)`` read and write omniscan/1 files as a
``Scan`` (its ``features``, raw profiles, ``meta``). ``solve(target, current, mode="fuzzy",
rotation=None)`` → a ``Solution``: ``l_mm`` and ``alpha_deg`` (the vector from the target place
to here, in the target scan's frame), ``rotation_deg`` (φ, the current scan against the target's),
``home_heading_deg`` (the way home in the current scan's frame), ``uncertainty``, ``answerable`` /
``reason``, ``here``, ``pairs``, ``to_json()``. Places: ``PlaceLibrary(path)`` (a context
manager; ``record(name, scan)``, ``scan(name)``, ``names()``, ``delete(name)``; which place is
near a scan: ``omnihoming.locate.locate(library, scan)``). A board: ``open_board(port=None, world=None, pose_mm=None)`` (a context
manager yielding the board a command means: ``port``, else ``$HOMING_PORT``, else the one plugged
in, else a fresh virtual board; ``.device`` is its session), ``take_scan(device, raw=False)`` →
``(Scan, statistics)``, and ``home_to(device, name, target_scan, mover)`` with a
``VirtualMover(device)`` on a virtual board. Every refusal is a ``HomingError`` (``BadInput``,
``DeviceError``, …) whose message names the cause.
"""

import importlib

__version__ = "0.1.0"

#: The public names and the module each is loaded from (on first use: PEP 562 ``__getattr__``).
#: None is a submodule's name: ``omnihoming.locate`` stays the module.
API = {
    "Scan": "omnihoming.scanfile",
    "load_scan": "omnihoming.scanfile",
    "save_scan": "omnihoming.scanfile",
    "solve": "omnihoming.method.solve",
    "Solution": "omnihoming.method.solve",
    "PlaceLibrary": "omnihoming.places",
    "take_scan": "omnihoming.acquire",
    "home_to": "omnihoming.homing",
    "VirtualMover": "omnihoming.homing",
    "HomingError": "omnihoming.errors",
    "BadInput": "omnihoming.errors",
    "DeviceError": "omnihoming.errors",
}
#: Public names whose object has another name in its module.
_RENAMED = {"open_board": ("omnihoming.rig.connect", "board")}

__all__ = sorted(list(API) + list(_RENAMED))


def __getattr__(name):
    if name in API:
        module, attr = API[name], name
    elif name in _RENAMED:
        module, attr = _RENAMED[name]
    else:
        raise AttributeError("module 'omnihoming' has no attribute %r" % name)
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # loaded once
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
