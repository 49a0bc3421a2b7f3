"""The virtual board's link service on stdin/stdout until the host sends REPL or the stream
closes; the exit status is the service's (service.EXIT_REPL or service.EXIT_EOF). Test and tool
only: the board's own ``main.py`` does the same (after reserving its buffers) and returns instead.

``micropython serve_virtual.py`` (the firmware tree and this folder on MICROPYPATH, the rig in
``OMNIHOMING_RIG``) — tools/fuzz_board.py's service under hostile input.
"""

import sys

import main
from boards.virtual import hw

sys.exit(main.make_service(hw).run())
