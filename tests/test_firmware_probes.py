"""Every MicroPython program the tests and the bench run is a file the board's compiler accepts:
tests/mpy_lib/*.py and host/omnihoming/bench/probes/*.py compiled by mpy-cross (x64, the unix
port's architecture, so that viper code is compiled too), as no string program could be. A syntax
error in a probe shows here, by its file and line, not only when the test or the bench that runs
it does."""

import subprocess
from pathlib import Path

import pytest

from omnihoming.rig.image import mpy_cross_exe

REPO = Path(__file__).resolve().parents[1]
PROBES = sorted(REPO.glob("tests/mpy_lib/*.py")) + sorted(REPO.glob("host/omnihoming/bench/probes/*.py"))


def compile_errors(path, out):
    """What mpy-cross says about ``path`` (empty when it compiles)."""
    proc = subprocess.run([mpy_cross_exe(), "-march=x64", "-o", str(out), str(path)],
                          capture_output=True, text=True, timeout=60)
    return "" if proc.returncode == 0 else (proc.stderr + proc.stdout).strip() or "exit %d" % proc.returncode


def test_there_are_probes():
    # the tests' cases and the bench's probes (a glob that found nothing would check nothing)
    names = {p.name for p in PROBES}
    assert {"cases.py", "cases_wire.py", "serve_virtual.py", "virtual_heap.py"} <= names


@pytest.mark.parametrize("path", PROBES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_probe_compiles_for_the_board(path, tmp_path):
    assert compile_errors(path, tmp_path / "probe.mpy") == ""


def test_a_probe_that_does_not_compile_is_caught(tmp_path):
    planted = tmp_path / "planted.py"
    planted.write_text("x = 1\ndef run(:\n    pass\n")
    said = compile_errors(planted, tmp_path / "planted.mpy")
    assert "SyntaxError" in said and "line 2" in said
