"""The Python API at the package's top (``from omnihoming import …``): each documented name is the
object of its module, loaded on first use, so ``import omnihoming`` and ``homing --help`` import
none of the method, numpy or matplotlib; the README's example runs against a fresh virtual board."""

import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import omnihoming
from omnihoming.evaluation.scenes import scan_at
from omnihoming.fw import World
from omnihoming.places import PlaceLibrary
from omnihoming.rig.virtual import default_world
from omnihoming.scanfile import save_scan

REPO = Path(__file__).resolve().parents[1]


def _modules_after(code):
    r = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(sorted(sys.modules))"],
                       capture_output=True, text=True, timeout=60, check=True)
    return set(eval(r.stdout.strip().splitlines()[-1]))  # a list of names printed by repr


@pytest.mark.slow
def test_import_omnihoming_loads_nothing_else():
    mods = _modules_after("import omnihoming")
    assert not [m for m in mods if m.startswith("omnihoming.")]
    assert "numpy" not in mods and "matplotlib" not in mods


@pytest.mark.slow
def test_homing_help_imports_no_method_numpy_or_matplotlib():
    r = subprocess.run([sys.executable, "-X", "importtime", "-m", "omnihoming", "--help"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "usage: homing" in r.stdout
    imported = {ln.rsplit("|", 1)[-1].strip() for ln in r.stderr.splitlines() if "|" in ln}
    assert "omnihoming.cli" in imported
    assert not {"numpy", "matplotlib", "omnihoming.method.solve", "omnihoming.plots"} & imported


@pytest.mark.parametrize("name", omnihoming.__all__)
def test_each_name_is_its_modules_object(name):
    module, attr = omnihoming.API.get(name, (None, None)), name
    if name in omnihoming._RENAMED:
        module, attr = omnihoming._RENAMED[name]
    assert getattr(omnihoming, name) is getattr(importlib.import_module(module), attr)
    assert name in dir(omnihoming)


def test_the_documented_names():
    # what the README and the package docstring promise
    assert {"load_scan", "save_scan", "Scan", "solve", "Solution", "PlaceLibrary", "open_board",
            "take_scan", "home_to", "VirtualMover", "HomingError"} <= set(omnihoming.__all__)
    # no public name is also a submodule's (the first loaded would hide the other)
    package = Path(omnihoming.__file__).parent
    assert not {p.stem for p in package.glob("*.py")} & set(omnihoming.__all__)
    assert not {p.name for p in package.iterdir() if p.is_dir()} & set(omnihoming.__all__)
    from omnihoming import open_board
    from omnihoming.rig.connect import board
    assert open_board is board
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        omnihoming.nonsense  # noqa: B018


def readme_example():
    text = (REPO / "README.md").read_text()
    section = text.split("\n## Python API\n", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.mark.slow
def test_the_readme_example_runs(tmp_path):
    w = World.load(str(default_world()))
    save_scan(tmp_path / "there.json", scan_at(w, (2900, 2500), 3))
    save_scan(tmp_path / "here.json", scan_at(w, (2600, 2700), 4))
    db = tmp_path / "places.sqlite"
    with PlaceLibrary(db) as lib:
        lib.record("dock", scan_at(w, (2600, 2700), 5))
    env = {k: v for k, v in os.environ.items() if k != "HOMING_PORT"}
    env["HOMING_DB"] = str(db)
    r = subprocess.run([sys.executable, "-c", readme_example()], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    # there → here: (2600 − 2900, 2700 − 2500) = 361 mm at 146.3° (both at heading 0)
    m = re.match(r"(\d+) mm at (\d+\.\d) deg \(target frame\)", lines[0])
    assert abs(int(m.group(1)) - 361) < 20 and abs(float(m.group(2)) - 146.3) < 3.0
    # the fresh virtual board starts at the world's target, where 'dock' was scanned: a few mm
    m = re.match(r"dock: (\d+) mm ± (\d+) mm$", lines[1])
    assert m and int(m.group(1)) < 30
    assert lines[2] == "['api', 'dock']"
    with PlaceLibrary(db, create=False) as lib:
        assert lib.scan("api").meta["board"] == "virtual"
