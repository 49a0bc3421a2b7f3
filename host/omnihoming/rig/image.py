"""The firmware image a board runs: every firmware module compiled by ``mpy-cross`` for the board's
CPU (``main.py`` stays source, as boards run ``main.py``), plus the board's data files.

``write_factory_image`` populates a virtual board's filesystem (its first start, ``--factory-reset``);
``build_image`` makes the image ``homing flash`` copies to a board of either kind.
"""

import shutil
import subprocess
from pathlib import Path

from omnihoming.errors import BadInput, DeviceError
from omnihoming.fw import FIRMWARE_DIR

#: Written last by write_factory_image: the list of the image's files (present = image complete).
FACTORY_STAMP = ".factory_image"

#: mpy-cross architecture for each board kind: native/viper code must match the board's CPU.
MARCH = {"virtual": "x64", "rp2040": "armv6m"}


def image_sources(firmware_dir=FIRMWARE_DIR, kind="virtual"):
    """The firmware files that make up a board's image, as paths relative to ``firmware_dir``.

    Everything under ``firmware/`` that is a module, except the other boards' wiring packages.
    """
    firmware_dir = Path(firmware_dir)
    out = []
    for path in sorted(firmware_dir.rglob("*.py")):
        rel = path.relative_to(firmware_dir)
        if "__pycache__" in rel.parts or rel.parts[0] == "tests":
            continue
        if rel.parts[0] == "boards" and len(rel.parts) > 2 and rel.parts[1] != kind:
            continue
        out.append(rel)
    return out


def mpy_cross_exe():
    import mpy_cross  # the PyPI package ships the binary

    mpy_cross.fix_perms()
    return mpy_cross.mpy_cross


def write_factory_image(board_dir, firmware_dir=FIRMWARE_DIR, kind="virtual", march="x64"):
    """Populate ``board_dir`` with the firmware compiled by mpy-cross; return the files written.

    ``main.py`` is copied as source (a board runs ``main.py``); every other module becomes ``.mpy``
    for the unix port's architecture (``-march=x64``, so viper code is native in the image).
    """
    board_dir = Path(board_dir)
    firmware_dir = Path(firmware_dir)
    written = []
    stamp = board_dir / FACTORY_STAMP
    if stamp.exists():
        stamp.unlink()
    for rel in image_sources(firmware_dir, kind):
        src = firmware_dir / rel
        if rel == Path("main.py"):
            dst = board_dir / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)
        else:
            dst = board_dir / rel.with_suffix(".mpy")
            dst.parent.mkdir(parents=True, exist_ok=True)
            # -s: the source name recorded in tracebacks is the module's path in the image.
            proc = subprocess.run([mpy_cross_exe(), "-march=%s" % march, "-s", str(rel),
                                   "-o", str(dst), str(src)], capture_output=True, text=True)
            if proc.returncode != 0:
                raise DeviceError("mpy-cross failed on %s: %s" % (rel, proc.stderr.strip()))
        written.append(dst.relative_to(board_dir))
    stamp.write_text("\n".join(str(p) for p in written) + "\n")
    return written


def build_image(kind, out_dir, firmware_dir=FIRMWARE_DIR):
    """Compile the firmware for ``kind`` into ``out_dir``; return the image's relative paths."""
    if kind not in MARCH:
        raise BadInput("unknown board kind %r (known: %s)" % (kind, ", ".join(MARCH)))
    out_dir = Path(out_dir)
    files = [Path(p) for p in write_factory_image(out_dir, firmware_dir, kind=kind,
                                                  march=MARCH[kind])]
    (out_dir / FACTORY_STAMP).unlink(missing_ok=True)  # the stamp is the launcher's, not firmware
    for data in sorted((Path(firmware_dir) / "boards" / kind).glob("*.json")):
        rel = data.relative_to(firmware_dir)
        (out_dir / rel).parent.mkdir(parents=True, exist_ok=True)
        (out_dir / rel).write_bytes(data.read_bytes())
        files.append(rel)
    return sorted(files)
