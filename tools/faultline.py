"""Outside fault-injecting relay for a serial device (see host/omnihoming/rig/faultline.py).

    .venv/bin/python tools/faultline.py --device /dev/pts/N --flip 0.01 --drop 0.005 --seed 1

Prints its own device path as the first stdout line; relays until interrupted (Ctrl-C / SIGTERM),
then prints what it did (counters, JSON) on stderr.
"""

import sys

from omnihoming.rig.faultline import main

if __name__ == "__main__":
    sys.exit(main())
