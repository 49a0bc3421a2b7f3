"""Every firmware file compiles for the RP2040 (mpy-cross -march=armv6m), and native/viper code
built for armv6m is refused, not run, by a port of another architecture.

.mpy header (py/persistentcode.h, mpy v6): byte 0 'M', byte 1 the version (6), byte 2 =
arch << 2 | sub-version, arch 0 = none (bytecode only), 2 = x64, 4 = armv6m. A file with native or
viper code must carry armv6m; a bytecode-only file carries none and runs anywhere.
"""

import platform
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from conftest import FIRMWARE_DIR, MPY_TEST_LIB, micropython_exe

MPY_CROSS = str(Path(sys.executable).with_name("mpy-cross"))
ARCH_NONE, ARCH_X64, ARCH_ARMV6M = 0, 2, 4
FIRMWARE_FILES = sorted(p.relative_to(FIRMWARE_DIR).as_posix() for p in FIRMWARE_DIR.rglob("*.py"))


def mpy_cross(src, out, march="armv6m"):
    cmd = [MPY_CROSS] + (["-march=" + march] if march else []) + ["-o", str(out), str(src)]
    return subprocess.run(cmd, capture_output=True, timeout=60)


def uses_native(path):
    text = path.read_text(encoding="utf-8")
    return "@micropython.viper" in text or "@micropython.native" in text or "@micropython.asm_thumb" in text


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """All firmware files compiled in parallel once: {relative path: (returncode, stderr, header)}."""
    out_dir = tmp_path_factory.mktemp("mpy")

    def one(rel):
        out = out_dir / (rel.replace("/", "__") + ".mpy")
        proc = mpy_cross(FIRMWARE_DIR / rel, out)
        header = out.read_bytes()[:3] if proc.returncode == 0 else b""
        return rel, (proc.returncode, proc.stderr.decode(errors="replace"), header)

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(one, FIRMWARE_FILES))


def test_firmware_tree_is_not_empty():
    # the drivers alone are seven modules; an empty list would make the test below vacuous
    assert "boards/rp2040/hw.py" in FIRMWARE_FILES and len(FIRMWARE_FILES) >= 7


@pytest.mark.slow
@pytest.mark.parametrize("rel", FIRMWARE_FILES)
def test_firmware_file_compiles_for_armv6m(compiled, rel):
    rc, err, header = compiled[rel]
    assert rc == 0, "mpy-cross -march=armv6m %s failed:\n%s" % (rel, err)
    assert header[:2] == b"M\x06"
    arch = header[2] >> 2
    if uses_native(FIRMWARE_DIR / rel):
        assert arch == ARCH_ARMV6M, "%s has native code but its .mpy arch is %d" % (rel, arch)
    else:
        assert arch in (ARCH_NONE, ARCH_ARMV6M)


#: a viper function (tests/mpy_lib/viper_add.py), compiled as ``vip`` for each architecture
VIPER_SRC = (MPY_TEST_LIB / "viper_add.py").read_text()


def _import_add(mpy_dir):
    # tests/mpy_lib/probe_vip.py: import vip from mpy_dir, print vip.add(2, 3)
    return subprocess.run([micropython_exe(), "-m", "probe_vip"], capture_output=True, timeout=60,
                          env={"MICROPYPATH": "%s:%s" % (mpy_dir, MPY_TEST_LIB)})


def test_viper_for_armv6m_is_refused_by_the_x64_port(tmp_path):
    (tmp_path / "vip.py").write_text(VIPER_SRC)
    arm = tmp_path / "arm"
    arm.mkdir()
    assert mpy_cross(tmp_path / "vip.py", arm / "vip.mpy").returncode == 0
    assert (arm / "vip.mpy").read_bytes()[2] >> 2 == ARCH_ARMV6M
    proc = _import_add(arm)
    assert proc.returncode != 0
    assert b"incompatible .mpy arch" in proc.stdout + proc.stderr   # the unix port prints tracebacks on stdout


@pytest.mark.slow
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="control needs an x64 host")
def test_viper_for_the_host_arch_runs(tmp_path):
    # control: the same source built for x64 imports and computes, so the refusal above is the arch
    (tmp_path / "vip.py").write_text(VIPER_SRC)
    x64 = tmp_path / "x64"
    x64.mkdir()
    assert mpy_cross(tmp_path / "vip.py", x64 / "vip.mpy", march="x64").returncode == 0
    proc = _import_add(x64)
    assert proc.returncode == 0 and proc.stdout.strip() == b"5"


def test_viper_without_an_arch_does_not_compile(tmp_path):
    # so a build that forgets -march fails loudly instead of shipping bytecode-only stand-ins
    (tmp_path / "vip.py").write_text(VIPER_SRC)
    proc = mpy_cross(tmp_path / "vip.py", tmp_path / "vip.mpy", march=None)
    assert proc.returncode != 0 and b"invalid arch" in proc.stderr
