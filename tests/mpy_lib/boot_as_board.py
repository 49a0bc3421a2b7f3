"""The board's boot as a board runs it, for tests/test_firmware_boot.py: ``micropython
PATH/boot_as_board.py`` in a board directory (``MICROPYPATH=:.frozen:lib``, as the launcher sets
it) says it runs (one ``R`` on stdout), then runs that directory's ``main.py`` as ``__main__``.

The port puts this file's folder first on ``sys.path`` where a program given with ``-c`` has the
current directory: the board directory goes back there, so that ``main.py`` finds the board's own
modules (``lib``, ``.frozen``) and none of this folder's fakes.
"""

import sys

sys.path[0] = ""
sys.stdout.write("R")
exec(open("main.py").read())
