"""Heap in use (after a collection) as the virtual board boots and scans, step by step: what each
module's code and each part's buffers cost on the unix port (code lives in the heap there).

``micropython virtual_heap.py`` (the image's directory on MICROPYPATH, the rig in
``OMNIHOMING_RIG``) prints one JSON line: a list of [step, bytes added since the last step].
"""

import gc
import json

out = []
last = [0]


def m(tag):
    """Record the heap in use after a collection against the step just taken."""
    gc.collect()
    a = gc.mem_alloc()
    out.append((tag, a - last[0]))
    last[0] = a


m("interpreter")
import wire  # noqa: E402,F401

m("wire code")
import edges  # noqa: E402,F401

m("edges code")
import config  # noqa: E402,F401

m("config code")
import scanner  # noqa: E402,F401
import service  # noqa: E402,F401

m("scanner+service code")
import main  # noqa: E402

m("main code")
from boards.virtual import world  # noqa: E402,F401

m("world code")
from boards.virtual import sensors  # noqa: E402,F401

m("sensors code")
from boards.virtual import hw  # noqa: E402

m("rig built and rendered")
svc = main.make_service(hw)
m("service and scan buffers")
sc = svc.scanner
sc.check(0, 0, 0, 0)
sc.prepare(1)
m("detector")
sc.acquire()
sc.process()
m("after a scan")
print(json.dumps(out))
