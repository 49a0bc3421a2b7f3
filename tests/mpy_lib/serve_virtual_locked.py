"""One revolution of the virtual board's scanner, as its link service made it, with the heap
locked, while the host's bytes on stdin are answered by the service's per-step poll (frames on
stdout): tests/test_firmware_runtime.py. Prints ``no-alloc`` or ``alloc`` and the samples done to
stderr (stdout is the binary link)."""

import sys

import cases
import main
from boards.virtual import hw

svc = main.make_service(hw)
sc = svc.scanner
sc.check(0, 0, 0, 10)
sc.prepare(1)
print(cases.locked_acquire(sc), sc.figures()["done"], file=sys.stderr)
