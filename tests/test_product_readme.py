"""The README, followed literally from a fresh clone: every shell block and the Python example run
as one script, in order, as a new user types them — the PATH step included.

The clone is a copy of the checkout's files (``git ls-files``: tracked and new, not ignored). Its
``.venv`` is made the way ``make install`` makes it but without the network: a fresh venv gets the
package built from the clone as a wheel, and this venv's installed dependencies through a ``.pth``
line (as tests/test_product_wheel.py does; ``make wheel-check`` is the full install); its stamp then
tells ``make install`` that it is done, so the README's ``make install`` runs and finds nothing to
do. The script's PATH has no ``homing`` on it until the README's ``. .venv/bin/activate``; HOME is
new (the default place library is under it); no ``$HOMING_PORT``, no ``$HOMING_DB``.

The README's ``.venv/bin/homing board`` runs as the README says, in a terminal of its own: here a
process beside the script, whose first line is the device path that the ``export HOMING_PORT=``
line then takes. The lines not run are ``make test``, ``make test-fast`` and ``make test-loaded``:
they run the suite this test is part of.
"""

import json
import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

from conftest import wheel_venv

#: a fresh clone's venv and the whole README: about two minutes, left out of `make test-fast`
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
NOT_RUN = {"make test", "make test-fast", "make test-loaded"}  # the suite this test is part of


def blocks(text):
    """The README's code blocks in order: ("sh", [command lines]) or ("python", source). In a
    block with ``$ `` prompts only the prompted lines are commands (the rest is their output)."""
    out = []
    for lang, body in re.findall(r"^```(sh|python)\n(.*?)^```", text, re.M | re.S):
        if lang == "python":
            out.append(("python", body))
            continue
        lines = body.splitlines()
        if any(ln.startswith("$ ") for ln in lines):
            lines = [ln[2:] for ln in lines if ln.startswith("$ ")]
        out.append(("sh", [ln for ln in lines if ln.strip()]))
    return out


def _command(line):
    return line.split("#", 1)[0].strip()


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    work = tmp_path_factory.mktemp("readme")
    src = work / "omnihoming"
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
                           cwd=REPO, capture_output=True, check=True).stdout.decode().split("\0")
    for name in filter(None, files):
        if (REPO / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, src / name)
    env_dir = src / ".venv"
    wheel_venv(src, work, env_dir)
    shutil.rmtree(src / "build", ignore_errors=True)
    (env_dir / ".installed").touch()  # what `make install` leaves: newer than pyproject/setup.py
    home = work / "home"
    home.mkdir()
    return src, home


def _user_env(home):
    """A new user's environment: no homing on PATH (no venv's bin), a new HOME, no HOMING_*, and
    no outer make's flags (under ``make -s test`` MAKEFLAGS carries ``s`` into the README's own
    ``make install``, which then prints nothing — not what a user at a shell sees)."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("HOMING_") and k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME",
                                                        "MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    env["PATH"] = os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep)
                                  if d and not (Path(d) / "homing").exists()
                                  and not (Path(d) / "activate").exists())
    env["HOME"] = str(home)
    return env


def test_the_readme_blocks_are_what_this_test_runs():
    got = blocks((REPO / "README.md").read_text())
    sh = [_command(ln) for kind, lines in got if kind == "sh" for ln in lines]
    assert sh[:3] == ["make install", ". .venv/bin/activate", "homing demo"]
    assert [c for c in sh if c in NOT_RUN] == ["make test", "make test-fast", "make test-loaded"]
    assert ".venv/bin/homing board" in sh and any(c.startswith("export HOMING_PORT=") for c in sh)
    assert sum(1 for kind, _ in got if kind == "python") == 1
    # every picture the README shows is in the clone
    for img in re.findall(r"!\[[^]]*\]\(([^)]+)\)", (REPO / "README.md").read_text()):
        assert (REPO / img).is_file(), img


@pytest.mark.timeout(1800)  # the demo and the walkthrough: 95 s here alone, 5+ min at a load of 30
def test_the_readme_runs_as_written_from_a_fresh_clone(clone):
    src, home = clone
    env = _user_env(home)
    assert shutil.which("homing", path=env["PATH"]) is None  # the PATH step is the README's
    board = None
    script = ["set -e"]
    try:
        for kind, body in blocks((src / "README.md").read_text()):
            if kind == "python":
                script.append("python - <<'README_PYTHON'\n%sREADME_PYTHON" % body)
                continue
            for line in body:
                cmd = _command(line)
                if cmd in NOT_RUN:
                    continue
                if cmd == ".venv/bin/homing board":  # its own terminal: beside the script
                    board = subprocess.Popen(["sh", "-c", cmd], cwd=src, env=env, text=True,
                                             stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                             start_new_session=True)
                    device = board.stdout.readline().strip()
                    assert device.startswith("/dev/"), board.stderr.read()
                    continue
                if cmd.startswith("export HOMING_PORT="):
                    assert board is not None, "the README exports HOMING_PORT before a board runs"
                    cmd = "export HOMING_PORT=%s" % device  # the path it printed
                script.append(cmd)
        (src.parent / "readme.sh").write_text("\n".join(script) + "\n")
        proc = subprocess.run(["bash", "-x", str(src.parent / "readme.sh")], cwd=src, env=env,
                              capture_output=True, text=True, timeout=1200)
    finally:
        if board is not None:
            os.killpg(board.pid, signal.SIGINT)
            try:
                board.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(board.pid, signal.SIGKILL)
                board.wait()
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    out = proc.stdout
    assert "Nothing to be done" in out or "is up to date" in out  # make install: already done
    # the demo ran from the activated venv and homed twice; its pictures are there
    assert out.count("arrived after") == 2
    assert (src / "demo-out" / "homing-path-turned.png").is_file()
    # the walkthrough on the one board: info names it, flash used it (no fresh board)
    info = json.loads(next(ln for ln in out.splitlines() if ln.startswith('{"')))
    assert info["port"] == device and info["board"] == "virtual"
    assert "%s: " % device in out and "a fresh virtual board" not in proc.stderr
    assert "arrived at dock" in out
    assert json.loads((src / "here.json").read_text())["range"]["samples_mm"]
    there = json.loads((src / "there.json").read_text())["meta"]["pose"]
    assert (there["x_mm"], there["y_mm"]) == (2900, 2500)
    assert "final" in out and "truth" in out  # the --table, with errors
    # ... in the target scan's frame: there.json (the target) was scanned after `go dock` turned
    # the robot (`pose --set X,Y` keeps the heading), the case a world-frame truth got wrong by
    # that heading; the robust answer's α error is small
    assert abs((there["heading_deg"] + 180.0) % 360.0 - 180.0) > 5.0
    m = re.search(r"^robust +\S+ \(\s*[+-][\d.]+\) +[\d.]+° \(\s*([+-][\d.]+)°\)", out, re.M)
    assert m and abs(float(m.group(1))) < 5.0, out
    for name in ("where", "go", "scan", "solve", "locate", "route"):
        assert (src / ("%s.png" % name)).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    # the Python example: its answers, and the place it stored beside the walkthrough's
    assert re.search(r"^\d+ mm at \d+\.\d deg \(target frame\)", out, re.M)
    assert re.search(r"^dock: \d+ mm ± \d+ mm$", out, re.M)
    assert "['api', 'dock', 'here', 'there']" in out
    assert (home / ".local" / "share" / "omnihoming" / "places.sqlite").is_file()
