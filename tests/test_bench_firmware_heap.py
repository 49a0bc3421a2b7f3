"""The RP2040 heap figures the bench cites do not depend on where the checkout lies.

The unix port keeps every ``sys.path`` entry and each imported module's file name on the heap, so
a probe read from the checkout's tests/mpy_lib measures the checkout's path length too.
``bench.firmware._rp2040_heap`` runs the probe and its fakes from copies inside its temporary
image, whose name has a fixed length. The smallest-heap probe (``_BootProbe``) runs compiled
``.mpy`` files, each carrying its source's name: compiled with the bare file name, so that the
checkout's path is not among what the fakes hold before the boot."""

import shutil
import subprocess
import tempfile
from pathlib import Path

from omnihoming.bench import firmware
from omnihoming.fw import FIRMWARE_DIR
from omnihoming.rig.image import write_factory_image
from omnihoming.rig.virtual import default_world

LIB = Path(__file__).resolve().with_name("mpy_lib")


def _lib_at(root, depth):
    """A copy of the probe's files under ``root`` at a path ``depth`` characters longer."""
    where = Path(root) / ("d" * depth) / "mpy_lib"
    where.mkdir(parents=True)
    for name in firmware.HEAP_PROBE_FILES:
        shutil.copyfile(LIB / name, where / name)
    return where


def _probe_read_from(lib):
    """The probe run the way it was before: read from ``lib`` itself (its path on MICROPYPATH)."""
    d = tempfile.mkdtemp(prefix="omnihoming-test-heap-")
    try:
        write_factory_image(d, kind="rp2040", march="x64")
        shutil.copyfile(FIRMWARE_DIR / "boards" / "rp2040" / "board.json",
                        Path(d) / "boards" / "rp2040" / "board.json")
        return firmware.run_probe(lib / "probe_rp2040_heap.py", [], [d], 600, "rp2040 heap",
                                  stdin=subprocess.DEVNULL, cwd=d)
    finally:
        shutil.rmtree(d, ignore_errors=True)


def test_heap_figures_are_the_same_from_a_short_and_a_long_checkout_path(tmp_path):
    short, long = _lib_at(tmp_path / "s", 1), _lib_at(tmp_path / "l", 60)
    a, b = firmware._rp2040_heap(short), firmware._rp2040_heap(long)
    assert a["peak"] == b["peak"]
    assert a["breakdown"] == b["breakdown"]
    # the setup can tell: read from the libraries themselves, the two paths' peaks differ
    assert _probe_read_from(short)["peak"] != _probe_read_from(long)["peak"]


def _boot_at(lib, heap_k):
    probe = firmware._BootProbe(lib)
    try:
        return probe.run(heap_k)
    finally:
        probe.close()


def test_the_smallest_heap_figures_are_the_same_from_a_short_and_a_long_checkout_path(tmp_path):
    short, long = tmp_path / "s" / "mpy_lib", tmp_path / "l" / ("d" * 60) / "mpy_lib"
    for where in (short, long):
        shutil.copytree(LIB, where)
    a, b = _boot_at(short, 256), _boot_at(long, 256)
    # what the fakes and the probe hold before the boot is subtracted from the usable heap to give
    # the firmware's share (bench.firmware._min_heap_figures): with the sources' full names
    # embedded it was 41,120 against 41,376 bytes for a 36- and a 95-character path
    # (the scan's peak is not compared: at 256K, where little is collected, it varies from run to
    # run of one image, 114,720 or 116,032 bytes in five runs, with the garbage a collection finds)
    assert a["scanned"] and b["scanned"]
    assert (a["base"], a["usable"]) == (b["base"], b["usable"])


def _virtual_at(monkeypatch, root, depth):
    """The bench's virtual-board figures with the default world and the bench's probes read from
    copies under ``root`` at a path ``depth`` characters longer (as from a checkout lying there):
    (the scan's heap peak, the heap breakdown)."""
    where = Path(root) / ("d" * depth)
    shutil.copytree(Path(firmware.PROBES), where / "probes")
    shutil.copyfile(default_world(), where / "default.json")
    monkeypatch.setattr(firmware, "PROBES", where / "probes")
    monkeypatch.setattr(firmware, "default_world", lambda: where / "default.json")
    result, _raw = firmware._wire()
    return result["end"]["heap_peak"], firmware._breakdown()


def test_the_virtual_boards_heap_figures_are_the_same_from_a_short_and_a_long_checkout_path(
        tmp_path, monkeypatch):
    # the board holds its rig file's world path, and the breakdown probe's folder is on its
    # MICROPYPATH: read from the checkout the peak was 79,360 bytes with a 36-character world path
    # and 79,424 with a 115-character one
    short = _virtual_at(monkeypatch, tmp_path / "s", 1)
    long = _virtual_at(monkeypatch, tmp_path / "l", 80)
    assert short[0] > 0 and short[1]["interpreter_bytes"] > 0
    assert short == long
