"""The virtual board's link service on stdin/stdout until the host sends REPL or the stream
closes; the exit status is the service's (service.EXIT_REPL or service.EXIT_EOF). Test and tool
only: the board's own ``main.py`` does the same (after reserving its buffers) and returns instead.

``micropython serve_virtual.py [FAULTS]`` (the firmware tree and this folder on MICROPYPATH, the
rig in ``OMNIHOMING_RIG``) — tools/fuzz_board.py's service under hostile input, and the runtime
tests' board (tests/test_firmware_runtime.py). FAULTS, a JSON object, changes the rig before the
service starts (each key optional):

- ``clock_now_us``: the simulated clock's time (near 2**30 µs: a scan across the ticks' wrap);
- ``index_present``: false — the index sensor never fires;
- ``lose_every``: every n-th step of the turntable does not move;
- ``sonar_dead``: true — the sonar never answers;
- ``sonar_cycle_us``: the sonar driver claims this cycle, whatever the range;
- ``line_fails_at``: the line sensor's n-th read raises ValueError("adc gone"), and every other
  read is 1000 counts (a flat profile: no edges).
"""

import json
import sys

import main
from boards.virtual import hw


class FailingLine:
    """A line sensor whose ``fail_at``-th read raises; flat at 1000 counts otherwise."""

    def __init__(self, fail_at):
        self.n = 0
        self.fail_at = fail_at

    def read(self):
        self.n += 1
        if self.n == self.fail_at:
            raise ValueError("adc gone")
        return 1000


def apply_faults(faults):
    if "clock_now_us" in faults:
        hw.clock.now_us = faults["clock_now_us"]
    if "index_present" in faults:
        hw.turntable.index_present = faults["index_present"]
    if "lose_every" in faults:
        hw.turntable.lose_every = faults["lose_every"]
    if "sonar_dead" in faults:
        hw.sonar.dead = faults["sonar_dead"]
    if "sonar_cycle_us" in faults:
        cycle = faults["sonar_cycle_us"]
        hw.sonar.cycle_us = lambda max_mm: cycle
    if "line_fails_at" in faults:
        hw.line = FailingLine(faults["line_fails_at"])


apply_faults(json.loads(sys.argv[1]) if len(sys.argv) > 1 else {})
sys.exit(main.make_service(hw).run())
