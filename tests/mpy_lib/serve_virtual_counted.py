"""The virtual board's link service on stdin/stdout (as serve_virtual.py) with its pose changes
and its own work counted, for tests/test_firmware_service_work.py: ``hw.pose.set`` and ``hw.work``
(a slice of the render a pose change started) are counted, and the counts go to stderr (stdout is
the binary link): ``info after N slices`` each time INFO is sent, ``set N work N`` at the end.
The exit status is the service's."""

import sys

import main
from boards.virtual import hw

count = {"set": 0, "work": 0}
_set, _work = hw.pose.set, hw.work


def _counted_set(*a):
    count["set"] += 1
    return _set(*a)


def _counted_work():
    count["work"] += 1
    return _work()


hw.pose.set = _counted_set
hw.work = _counted_work
svc = main.make_service(hw)
_info = svc.scanner.send_info


def _counted_info(*a):
    sys.stderr.write("info after %d slices\n" % count["work"])
    _info(*a)


svc.scanner.send_info = _counted_info
rc = svc.run()
sys.stderr.write("set %d work %d\n" % (count["set"], count["work"]))
sys.exit(rc)
