"""Make the README's pictures (docs/img/*.png) with the commands' own ``--plot``, as a user would.

    .venv/bin/python tools/readme_pictures.py            # writes docs/img/{scan,solve,where,go,route,locate}.png

Each command runs on a fresh virtual board of the default world (``--pose``), in a temporary
directory with its own place library: the dock recorded at (2600, 2700) heading 90°, a hall at
(1500, 2300); the robot 67 cm from the dock at 244° (the paper's experiment), turned 200°. The
PNGs are reduced to a 48-colour palette (Pillow, which matplotlib brings) to keep them small.
"""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "img"
DOCK, AWAY = "2600,2700,90", "2306,2098,200"
COLOURS = 48


def homing(*argv, cwd, env):
    r = subprocess.run([sys.executable, "-m", "omnihoming", *argv], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        sys.exit("homing %s: exit %d\n%s" % (" ".join(argv), r.returncode, r.stderr))


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        env = {k: v for k, v in os.environ.items() if k != "HOMING_PORT"}
        env["HOMING_DB"] = os.path.join(work, "places.sqlite")
        steps = [
            ("record", "dock", "--pose", DOCK),
            ("record", "hall", "--pose", "1500,2300,0"),
            ("scan", "-o", "dock.json", "--pose", DOCK),
            ("scan", "-o", "here.json", "--raw", "--pose", AWAY, "--plot", "scan.png"),
            ("solve", "dock.json", "here.json", "--mode", "robust", "--plot", "solve.png"),
            ("where", "dock", "--pose", AWAY, "--plot", "where.png"),
            ("go", "dock", "--pose", AWAY, "--plot", "go.png"),
            ("route", "hall", "dock", "--pose", AWAY, "--plot", "route.png"),
            ("locate", "--pose", AWAY, "--plot", "locate.png"),
        ]
        for argv in steps:
            homing(*argv, cwd=work, env=env)
        for name in ("scan", "solve", "where", "go", "route", "locate"):
            img = Image.open(os.path.join(work, name + ".png")).convert("RGB")
            img.quantize(colors=COLOURS).save(OUT / (name + ".png"), optimize=True)
            print("%s: %d bytes" % (OUT / (name + ".png"), (OUT / (name + ".png")).stat().st_size))


if __name__ == "__main__":
    main()
