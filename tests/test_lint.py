"""The whole tree passes the project's lint, MicroPython programs included.

The lint is pyflakes' checks run by ruff (pyproject.toml's [tool.ruff]): undefined and unused names,
redefinitions, shadowing. The MicroPython trees (firmware/, tests/mpy_lib/, the bench's probes) are
plain .py files, so the same lint reads them, with the names MicroPython's compilers bind added by
firmware/ruff.toml, which the other two trees extend.
"""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ruff(*args, stdin=None):
    if importlib.util.find_spec("ruff") is None:
        pytest.fail("ruff is not installed in %s: it is a dev dependency since the lint came "
                    "(pyproject.toml); run make install" % sys.prefix)
    return subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache",
                           "--output-format", "concise", *args],
                          cwd=ROOT, input=stdin, capture_output=True, text=True, timeout=300)


def test_the_tree_passes_the_lint():
    r = _ruff(".")
    assert r.returncode == 0, r.stdout + r.stderr


# A function with viper's pointer casts, as firmware/edges.py writes them (its decorator left out:
# the lint reads names, and the text is no program to run), one of them misspelt.
VIPER = """\
def total(buf, n: int) -> int:
    p = ptr16(buf)
    q = ptr17(buf)
    s = 0
    for i in range(n):
        s += p[i] + q[i]
    return s
"""


@pytest.mark.parametrize("where", ["firmware/planted.py", "tests/mpy_lib/planted.py",
                                   "host/omnihoming/bench/probes/planted.py"])
def test_a_micropython_tree_knows_viper_casts_and_still_finds_an_undefined_name(where):
    r = _ruff("--stdin-filename", where, "-", stdin=VIPER)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "F821 Undefined name `ptr17`" in r.stdout
    assert "ptr16" not in r.stdout


def test_the_host_has_no_micropython_names():
    r = _ruff("--stdin-filename", "host/omnihoming/planted.py", "-", stdin=VIPER)
    assert "F821 Undefined name `ptr16`" in r.stdout
    assert "F821 Undefined name `ptr17`" in r.stdout


def test_an_unused_import_in_a_probe_is_found():
    r = _ruff("--stdin-filename", "tests/mpy_lib/planted.py", "-", stdin="import gc\nimport sys\ngc.collect()\n")
    assert r.returncode == 1
    assert "F401" in r.stdout and "`sys` imported but unused" in r.stdout
