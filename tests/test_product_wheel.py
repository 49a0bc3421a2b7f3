"""A built wheel carries the firmware: installed into a fresh venv, outside the checkout, it builds
a board's image from its own copy of the tree, runs the virtual board and flashes it.

The fresh venv gets the wheel alone (``--no-deps``) and borrows this venv's installed dependencies
through a ``.pth`` line, so the test takes seconds; ``make wheel-check`` (run by ``make test``)
does the full install with every pinned dependency and runs ``homing demo``.
"""

import json
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from conftest import WHEEL_BUILD_OUTPUT, wheel_venv

#: every test here takes seconds: left out of `make test-fast` (README, under "Layout")
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(REPO / name, src / name)
    for name in ("host", "firmware"):
        shutil.copytree(REPO / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc",
                                                                               "*.egg-info"))
    env_dir = work / "venv"
    wheel, site = wheel_venv(src, work, env_dir)
    run_dir = work / "elsewhere"
    run_dir.mkdir()
    return wheel, env_dir, site, run_dir


def _run(env_dir, run_dir, *args, timeout=120):
    env = {k: v for k, v in os.environ.items() if k not in ("HOMING_PORT", "PYTHONPATH")}
    env["HOMING_DB"] = str(run_dir / "places.sqlite")
    return subprocess.run([str(env_dir / "bin" / "homing"), *args], cwd=run_dir, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_the_wheel_carries_the_firmware_tree_and_its_data(installed):
    wheel, _env, _site, _run_dir = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    fw_files = {p.relative_to(REPO / "firmware").as_posix()
                for p in (REPO / "firmware").rglob("*")
                if p.is_file() and "__pycache__" not in p.parts and ".ruff_cache" not in p.parts
                and p.suffix != ".pyc"}
    # every file of the flashed tree, modules and data (worlds, board descriptions) alike
    assert {"omnihoming_fw/" + f for f in fw_files} <= names
    assert "omnihoming_fw/boards/virtual/worlds/default.json" in names


def test_an_installed_wheel_runs_and_flashes_the_virtual_board_from_its_own_tree(installed):
    _wheel, env_dir, site, run_dir = installed
    where = subprocess.run([str(env_dir / "bin" / "python"), "-c",
                            "from omnihoming.fw import FIRMWARE_DIR; print(FIRMWARE_DIR)"],
                           cwd=run_dir, capture_output=True, text=True, check=True)
    assert Path(where.stdout.strip()) == (site / "omnihoming_fw").resolve()

    out = _run(env_dir, run_dir, "scan", "--port", "virtual", "-o", "here.json")
    assert out.returncode == 0, out.stderr
    doc = json.loads((run_dir / "here.json").read_text())
    assert doc["format"] == "omniscan/1" and doc["meta"]["board"] == "virtual" and doc["features"]

    flashed = _run(env_dir, run_dir, "flash", "--port", "virtual", "--json")
    assert flashed.returncode == 0, flashed.stderr
    report = json.loads(flashed.stdout)
    assert report["verified"] and report["info"]["board"] == "virtual"
    assert "Traceback" not in out.stderr + flashed.stderr


def test_the_build_is_quiet_and_ships_the_worlds(installed):
    wheel = installed[0]
    # setuptools' 40-line "Package would be ignored" warning for the worlds folder came through
    # pip's --quiet while that folder was data of its parent package, not a package of its own
    said = WHEEL_BUILD_OUTPUT[str(wheel)]
    assert "would be ignored" not in said, said[-2000:]
    shipped = {Path(n).name for n in zipfile.ZipFile(wheel).namelist()
               if n.startswith("omnihoming_fw/boards/virtual/worlds/")}
    assert shipped == {p.name for p in (REPO / "firmware/boards/virtual/worlds").glob("*.json")}


@pytest.mark.timeout(900)  # two builds by pip: a minute here alone, several under load
def test_make_install_s_editable_install_says_nothing_through_quiet(tmp_path):
    # The editable install `make install` runs (its recipe as `make -n` prints it for a clone
    # without .venv, the dependencies left out: this venv has them) into a fresh venv of a copy of
    # the sources. setuptools' "Editable installation ... Please be careful with folders in your
    # working directory" came through pip's --quiet on every `make install`.
    import sys
    import venv

    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md", "Makefile"):
        shutil.copy(REPO / name, src / name)
    for name in ("host", "firmware"):
        shutil.copytree(REPO / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc",
                                                                               "*.egg-info"))
    recipe = subprocess.run(["make", "-n", "install"], cwd=src, capture_output=True, text=True,
                            check=True).stdout.splitlines()
    (line,) = [ln for ln in recipe if "pip install" in ln and " -e " in ln]
    env_dir = tmp_path / "editable"
    venv.create(env_dir, with_pip=False)
    # this venv's pip (the one `make install` upgrades to), installing into the fresh venv
    command = line.replace(".venv/bin/python -m pip", "%s -m pip --python %s"
                           % (sys.executable, env_dir / "bin" / "python"))
    command = command.replace("'.[dev]'", ". --no-deps")
    assert command != line and "--no-deps" in command, line
    done = subprocess.run(["sh", "-c", command], cwd=src, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout + done.stderr == "", (done.stdout + done.stderr)[-2000:]
    found = subprocess.run([str(env_dir / "bin" / "python"), "-c",
                            "import omnihoming; print(omnihoming.__file__)"], cwd=tmp_path,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert Path(found) == src / "host" / "omnihoming" / "__init__.py"  # the editable mapping
