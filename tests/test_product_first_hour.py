"""A user's first hour, as separate processes (the README run literally is test_product_readme.py):
every subcommand walked through its error paths, each ending in a documented status with the
cause named.

One ``homing board`` serves the module. The error walk runs many short commands, so they go through
a small fork server: one Python process imports the package once, then forks a child per command
line that runs the CLI's entry point (``omnihoming.cli.main``) with its own stdout/stderr files,
working directory and environment, and exits with its status, as the ``homing`` script does.
"""

import json
import os
import re
import shlex
import signal
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import HOMING, run_homing

from omnihoming.errors import EXIT_STATUSES, exit_status_text

REPO = Path(__file__).resolve().parents[1]
DOCUMENTED = {status for status, _ in EXIT_STATUSES}

_SERVER = textwrap.dedent(r"""
    import json, os, sys, traceback
    import omnihoming.cli as cli
    for _name in cli.COMMANDS:  # every handler and its heavy imports, once, before any fork
        cli._load(_name)
    import omnihoming.acquire, omnihoming.homing, omnihoming.rig.connect, omnihoming.rig.flash
    import omnihoming.places, omnihoming.scanfile, omnihoming.method.solve
    for line in sys.stdin:
        req = json.loads(line)
        sys.stdout.flush()
        pid = os.fork()
        if pid == 0:
            code = 70
            try:
                os.chdir(req["cwd"])
                os.environ.clear()
                os.environ.update(req["env"])
                for fd, path, flags in ((0, req["stdin"], os.O_RDONLY),
                                        (1, req["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                                        (2, req["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)):
                    os.dup2(os.open(path, flags, 0o644), fd)
                try:
                    code = cli.main(req["argv"])
                except SystemExit as exc:  # argparse's own exits, as the script's would be
                    code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
                try:
                    sys.stdout.flush()
                except Exception:  # the interpreter's last flush failing: what a user would see
                    traceback.print_exc()
                    code = 120
            except BaseException:
                traceback.print_exc()
            finally:
                try:
                    sys.stderr.flush()
                finally:
                    os._exit(code)
        _, status = os.waitpid(pid, 0)
        sys.stdout.write(json.dumps({"status": os.waitstatus_to_exitcode(status)}) + "\n")
        sys.stdout.flush()
""")


class Cli:
    """``run(*argv, env=…, cwd=…, stdout=path) -> (status, stdout, stderr)`` through the server."""

    def __init__(self, work):
        self.work = work
        self.proc = subprocess.Popen([sys.executable, "-c", _SERVER], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)
        self.n = 0

    def run(self, *argv, env=None, cwd=None, stdout=None, stdin=os.devnull):
        self.n += 1
        out = stdout or str(self.work / ("out%d" % self.n))
        err = str(self.work / ("err%d" % self.n))
        base = {k: v for k, v in os.environ.items() if k not in ("HOMING_PORT", "HOMING_DB")}
        base["HOMING_DB"] = str(self.work / "default-library.sqlite")
        base.update(env or {})
        req = {"argv": [str(a) for a in argv], "env": base, "cwd": str(cwd or self.work),
               "out": out, "err": err, "stdin": stdin}
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        status = json.loads(self.proc.stdout.readline())["status"]
        text = Path(out).read_text(errors="replace") if stdout is None else ""
        return status, text, Path(err).read_text(errors="replace")

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=10)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("first-hour")


@pytest.fixture(scope="module")
def board(work):
    """One `homing board` for the module, started as a user starts one; its device path."""
    proc = subprocess.Popen(HOMING + ["board", "--dir", str(work / "board")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    device = proc.stdout.readline().strip()
    assert device.startswith("/dev/"), proc.stderr.read()
    yield device
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def cli(work):
    c = Cli(work)
    yield c
    c.close()


def test_readme_and_help_carry_the_one_exit_status_table():
    text = (REPO / "README.md").read_text()
    rows = re.findall(r"^\| (\d+) \| (.+?) \|$", text, re.M)
    assert [(int(s), m) for s, m in rows] == list(EXIT_STATUSES)
    out = run_homing("--help").stdout
    assert exit_status_text() in out


# --- every subcommand through its error paths ------------------------------------------------------


@pytest.fixture(scope="module")
def files(work, board, cli):
    """Inputs a user gets wrong: one good scan (from the board) and variations on it."""
    d = work / "files"
    d.mkdir()
    status, _, err = cli.run("scan", "--port", board, "-o", d / "good.json", "--raw")
    assert status == 0, err
    good = json.loads((d / "good.json").read_text())
    f = {"good": d / "good.json", "missing": d / "missing.json", "dir": d}

    def put(name, text):
        f[name] = d / name
        f[name].write_text(text)

    put("notjson", "{not json")
    put("list", "[1, 2]")
    big = json.loads(json.dumps(good))
    big["features"][0]["r_mm"] = "BIG"
    put("bigint", json.dumps(big).replace('"BIG"', "1" + "0" * 400))  # beyond any float
    feature_g = json.loads(json.dumps(good))
    feature_g["features"][0]["g"] = 1e308
    put("g1e308", json.dumps(feature_g))
    pose = json.loads(json.dumps(good))
    pose["meta"]["pose"] = {"x_mm": 1e308, "y_mm": 0}
    put("pose1e308", json.dumps(pose))
    count = json.loads(json.dumps(good))
    count["intensity"] = {"step_deg": 0.00036, "samples": [1] * 10}
    del count["features"]
    put("count", json.dumps(count))
    put("large", '{"format": "omniscan/1", "pad": "%s"}' % ("x" * (5 * 1024 * 1024)))
    put("badworld", json.dumps({"format": "omniworld/1", "walls": [{"from": [0, 0], "to": [0, 0]}]}))
    put("listworld", "[1]")
    put("capture", "")
    put("afile", "not a directory")
    os.mkfifo(d / "fifo")
    f["fifo"] = d / "fifo"
    os.symlink(d / "link-target.json", d / "link.json")
    f["link"] = d / "link.json"
    garbage = d / "garbage.sqlite"
    garbage.write_bytes(b"\x00garbage" * 64)
    f["garbage"] = garbage
    return f


def _error_cases(f, board):
    """(argv, env) of wrong things a user does, over every subcommand."""
    gone = "/dev/pts/987654"  # a board that has vanished: its device is gone
    db = ["--db", f["dir"] / "lib.sqlite"]
    nums = ["nan", "inf", "-inf", "1e300", "-5", "0"]
    cases = [
        ([], {}), (["--no-such"], {}), (["nosuchcommand"], {}),
        (["board", "--world", f["missing"]], {}), (["board", "--world", f["dir"]], {}),
        (["board", "--world", f["badworld"]], {}), (["board", "--world", f["listworld"]], {}),
        (["board", "--heap", "8K"], {}), (["board", "--heap", "lots"], {}),
        (["board", "--firmware", "/nonexistent"], {}), (["board", "--replay", f["notjson"]], {}),
        (["board", "--pose", "inf,1"], {}), (["board", "--seed", "nan"], {}),
        (["board", "--dir", f["afile"]], {}),
        (["board", "--replay", f["dir"]], {}), (["board", "--world", "/dev/null"], {}),
        (["flash", "--port", gone], {}), (["flash", "--board", "pdp11"], {}),
        (["flash", "--port", "/dev/null"], {}), (["places", "--db", "/dev/null"], {}),
        (["flash", "--port", board, "--board", "rp2040"], {}),
        (["info", "--port", gone], {}), (["info", "--port", f["good"]], {}),
        (["info"], {"HOMING_PORT": gone}),
        (["scan", "-o", f["dir"] / "x.json", "--port", gone], {}),
        (["scan", "-o", f["fifo"], "--port", board], {}),
        (["scan", "-o", "/dev/full", "--port", board], {}),
        (["scan", "-o", f["dir"], "--port", board], {}),
        (["scan", "-o", f["afile"] / "x.json", "--port", board], {}),
        (["scan", "-o", "/proc/x/y.json", "--port", board], {}),
        (["scan"], {}),
        (["solve", f["good"]], {}),
        (["record", "has space", *db], {}), (["record", "dock\n", *db], {}),
        (["record", "x", "--db", f["afile"] / "x.sqlite"], {}),
        (["record", "x", "--db", f["garbage"]], {}),
        (["record", "x", "--db", f["dir"]], {}),
        (["record", "x", *db, "--world", f["badworld"]], {}),
        (["record", "x", *db, "--world", f["dir"]], {}),
        (["record", "x", *db, "--pose", "1,2"], {"HOMING_PORT": board}),
        (["record", "x", *db, "--pose", "1,2", "--port", board], {}),
        (["where", "dock", "--db", f["dir"] / "none.sqlite"], {}),
        (["where", "dock", "--db", f["garbage"]], {}),
        (["where", "nowhere", "--db", f["damaged"]], {}),
        (["where", "bad", "--db", f["damaged"], "--port", gone], {}),
        (["go", "dock", *db, "--port", gone], {}),
        (["route", "a", "b", *db], {}),
        (["places", "--db", f["dir"] / "none.sqlite"], {}),
        (["places", "--db", f["garbage"]], {}), (["places", "--db", f["damaged"], "--delete", "no"], {}),
        (["pose", "--port", gone], {}), (["pose", "--port", board, "--set", "1,2,3"], {}),
        (["decode", f["missing"]], {}), (["decode", f["dir"]], {}),
        (["bench", "--only", ""], {}), (["bench", "--only", ",,"], {}), (["bench", "--only", "x"], {}),
        (["demo", "--out", f["afile"]], {}), (["demo", "--out", "/proc/x"], {}),
        (["demo", "--mode", "nonsense", "--out", f["dir"] / "demo"], {}),
        (["locate", "--scan", f["good"], "--db", f["dir"] / "none.sqlite"], {}),
        (["locate", "--scan", f["missing"], "--db", f["damaged"]], {}),
        (["locate", "--scan", f["notjson"], "--db", f["damaged"]], {}),
        (["locate", "--scan", f["good"], "--db", f["garbage"]], {}),
        (["locate", "--scan", f["good"], "--db", f["damaged"], "--top", "0"], {}),
        (["locate", "--db", f["damaged"], "--port", gone], {}),
        (["record", "--scan", f["missing"], *db], {}), (["record", "--scan", f["notjson"], *db], {}),
        (["record", "two", "--scan", f["good"], f["good"], *db], {}),
        (["record", "x", "--scan", f["good"], "--db", f["garbage"]], {}),
        (["selftest", "--port", gone], {}), (["selftest", "--port", "/dev/null"], {}),
    ]
    for name in ("missing", "dir", "notjson", "list", "bigint", "g1e308", "pose1e308", "count",
                 "large"):
        cases.append((["solve", f[name], f["good"]], {}))
    cases.append((["solve", "/dev/zero", f["good"]], {}))
    for opt in ("--tolerance", "--max-steps", "--motion-noise"):
        for v in nums:
            cases.append((["go", "dock", *db, "%s=%s" % (opt, v)], {}))
    for v in nums + ["0.3", "7"]:
        cases.append((["scan", "-o", f["dir"] / "x.json", "--sonar-step=%s" % v], {}))
    for v in ("inf,1", "nan,nan", "1e300,0", "1", "a,b", "1,2,3", ""):
        cases.append((["where", "dock", *db, "--pose", v], {}))
        cases.append((["pose", "--set", v], {}))
    for cmd in (["solve", f["good"], f["good"], "--json"], ["places", "--db", f["damaged"]],
                ["--help"], ["info", "--port", board, "--json"], ["decode", f["capture"]],
                ["locate", "--scan", f["good"], "--db", f["damaged"], "--json"]):
        cases.append((cmd + ["STDOUT=/dev/full"], {}))
    return cases


@pytest.fixture(scope="module")
def damaged_library(work, files):
    """A library with good rows and rows another tool damaged."""
    from omnihoming.places import PlaceLibrary

    path = files["dir"] / "damaged.sqlite"
    good = json.loads(files["good"].read_text())
    with PlaceLibrary(path) as lib:
        lib.put("dock", good)
        lib.put("desk", good)
    con = sqlite3.connect(path)
    with con:
        con.execute("INSERT INTO places VALUES ('bad', 1, 1, 'not json', '')")
        con.execute("INSERT INTO places VALUES ('alist', 1, 1, '[1, 2]', '')")
        con.execute("INSERT INTO places VALUES ('nulled', 1, 1, 'null', '')")
        con.execute("UPDATE places SET updated_s = 1e20 WHERE name = 'desk'")
    con.close()
    files["damaged"] = path
    return path


@pytest.mark.slow
def test_every_subcommand_wrong_input_ends_in_a_documented_status_naming_the_cause(
        cli, files, board, damaged_library, work):
    bad = []
    for argv, env in _error_cases(files, board):
        stdout = None
        if argv and argv[-1] == "STDOUT=/dev/full":
            argv, stdout = argv[:-1], "/dev/full"
        status, _out, err = cli.run(*argv, env=env, stdout=stdout)
        said = err.strip().splitlines()[-1] if err.strip() else ""
        clean = "Traceback" not in err and "internal error" not in err
        if stdout:  # the result itself cannot be written
            ok = clean and status == 4 and said.startswith("homing: cannot write standard output")
        else:
            ok = clean and status in DOCUMENTED and status not in (0, 70) \
                and (re.match(r"(homing: |usage: |homing \w+: error: )", said) is not None
                     or not argv and err.startswith("usage: homing"))
        if not ok:
            bad.append("homing %s %s -> %d: %s" % (" ".join(map(shlex.quote, map(str, argv))),
                                                    env, status, err.strip()[-400:]))
    assert not bad, "\n".join(bad)


# --- the items one by one ------------------------------------------------------------------------


@pytest.mark.slow
def test_a_board_at_the_repl_is_named_and_plain_flash_recovers_it(cli, board):
    # --board that contradicts the board is refused while it still runs its firmware
    status, _, err = cli.run("flash", "--port", board, "--board", "rp2040")
    assert status == 2 and "says it is virtual" in err
    assert cli.run("info", "--port", board)[0] == 0  # not left at the REPL
    # the board handed to MicroPython's REPL (as an interrupted flash leaves it)
    subprocess.run([sys.executable, "-c", "from omnihoming.link.session import Device\n"
                    "with Device(%r) as d: d.repl()" % board], check=True, timeout=30)
    status, _, err = cli.run("info", env={"HOMING_PORT": board})
    assert status == 1 and "at MicroPython's REPL" in err and "homing flash" in err
    assert "cable" not in err
    status, out, err = cli.run("flash", "--json", env={"HOMING_PORT": board})
    assert status == 0, err
    report = json.loads(out)
    assert report["port"] == board and report["verified"] and report["info"]["board"] == "virtual"
    assert "REPL" in err
    status, out, _ = cli.run("info", "--json", env={"HOMING_PORT": board})
    assert status == 0 and json.loads(out)["port"] == board


@pytest.mark.slow
def test_a_board_that_cannot_start_says_why_before_any_device_path(cli, files, work):
    for option, value, why in (("--world", files["badworld"], "zero-length segment"),
                               ("--heap", "8K", "MemoryError"),
                               ("--firmware", "/nonexistent", "no main.py")):
        status, out, err = cli.run("board", option, value)
        assert status == 2 and out == "" and why in err, (option, out, err)
    # a command that starts its own board refuses the world first
    status, _, err = cli.run("record", "x", "--db", work / "startup.sqlite",
                             "--world", files["badworld"])
    assert status == 2 and "zero-length segment" in err and "cable" not in err


@pytest.mark.slow
def test_homing_board_closed_by_sighup_removes_its_temporary_directory():
    proc = subprocess.Popen(HOMING + ["board"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline().startswith("/dev/")
    said = proc.stderr.readline()
    board_dir = Path(re.search(r"board directory (\S+);", said).group(1))
    assert board_dir.is_dir() and board_dir.name.startswith("omnihoming-board-")
    proc.send_signal(signal.SIGHUP)
    assert proc.wait(timeout=20) == 0
    assert not board_dir.exists()


@pytest.mark.slow
def test_scan_output_is_checked_before_the_scan_and_written_through_links(cli, board, files):
    def last_scan():
        status, out, _ = cli.run("info", "--port", board, "--json")
        assert status == 0
        return json.loads(out)["last_scan_id"]

    before = last_scan()
    for target, why in ((files["fifo"], "is a FIFO"), ("/dev/null", "is a device"),
                        (files["afile"] / "x.json", "Not a directory")):
        status, _, err = cli.run("scan", "--port", board, "-o", target)
        assert status == 2 and why in err
    assert last_scan() == before  # no scan was spent on a path that cannot take it
    assert files["fifo"].exists() and not files["fifo"].is_file()  # left as it was
    status, _, err = cli.run("scan", "--port", board, "-o", files["link"])
    assert status == 0, err
    assert files["link"].is_symlink()  # the link kept, its target written
    assert json.loads(files["link"].resolve().read_text())["format"] == "omniscan/1"


@pytest.mark.slow
def test_numbers_and_scan_files_are_refused_naming_the_option_or_the_limit(cli, files, work):
    for argv, named in ((["go", "x", "--motion-noise", "1e300"], "--motion-noise"),
                        (["go", "x", "--max-steps", "0"], "--max-steps"),
                        (["go", "x", "--tolerance", "nan"], "--tolerance"),
                        (["scan", "-o", "x.json", "--sonar-step", "360"], "at most 10 deg"),
                        (["pose", "--set", "inf,0"], "--set"),
                        (["where", "x", "--pose", "inf,1"], "--pose"),
                        (["solve", files["large"], files["good"]], "4 MiB"),
                        (["solve", files["g1e308"], files["good"]], "'features[0].g': 1e+308 is above 128"),
                        (["solve", files["count"], files["good"]], "'intensity.step_deg'"),
                        (["solve", files["bigint"], files["good"]], "'features[0].r_mm'"),
                        (["solve", files["pose1e308"], files["good"]], "'meta.pose.x_mm'")):
        status, _, err = cli.run(*argv)
        # short: the usage lines and one error line (go's usage is 7 lines, 330 characters)
        assert status == 2 and named in err and len(err) < 500, (argv, err)
    status, _, err = cli.run("record", "dock\n", "--db", work / "names.sqlite")
    assert status == 2 and "invalid place name 'dock\\n'" in err


@pytest.mark.slow
def test_the_table_columns_are_apart(cli, files):
    status, out, _ = cli.run("solve", files["good"], files["good"], "--table")
    assert status == 0
    head = next(ln for ln in out.splitlines() if ln.startswith("pair (i,j)"))
    assert re.search(r"α \(err\) +singleton:", head) and re.search(r"α \(err\) +fuzzy:", head)


@pytest.mark.slow
def test_pose_options_go_where_the_board_is(cli, board, files, work):
    status, out, err = cli.run("pose", "--set", "2900,2500")
    assert status == 0 and out.strip() == "2900,2500,0" and "fresh virtual board" in err
    # --pose describes a fresh virtual board: refused, not ignored, when $HOMING_PORT names one
    status, _, err = cli.run("record", "spot", "--db", work / "pose.sqlite", "--pose", "2900,2500",
                             env={"HOMING_PORT": board})
    assert status == 2 and "$HOMING_PORT names %s" % board in err and "--port virtual" in err
    # --port virtual takes --pose and --world: a fresh board of that world at that pose
    status, out, err = cli.run("record", "spot", "--db", work / "pose.sqlite", "--port", "virtual",
                               "--pose", "2900,2500", "--json")
    assert status == 0, err
    assert json.loads(out)["pose"] == {"x_mm": 2900, "y_mm": 2500, "heading_deg": 0.0}


# --- the place library ---------------------------------------------------------------------------

_LOCKER = """
import sqlite3, sys
con = sqlite3.connect(sys.argv[1], isolation_level=None)
con.execute("BEGIN EXCLUSIVE")
print("locked", flush=True)
sys.stdin.read()  # held until the test closes our stdin
"""


def _lock(path):
    proc = subprocess.Popen([sys.executable, "-c", _LOCKER, str(path)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline() == "locked\n"
    return proc


def _unlock(proc):
    proc.stdin.close()
    proc.wait(timeout=10)


def _library_with_dock(path, files):
    from omnihoming.places import PlaceLibrary

    with PlaceLibrary(path) as lib:
        lib.put("dock", json.loads(files["good"].read_text()))


def _last_scan(cli, board):
    status, out, _ = cli.run("info", "--port", board, "--json")
    assert status == 0
    return json.loads(out)["last_scan_id"]


@pytest.mark.slow
def test_a_busy_library_is_waited_for_then_named_busy_not_corrupt(cli, board, files, work):
    lib = work / "busy.sqlite"
    _library_with_dock(lib, files)
    locker = _lock(lib)
    try:
        status, _, err = cli.run("places", "--db", lib, env={"HOMING_DB_WAIT_S": "0.6"})
        assert status == 2 and "waiting" in err and "is busy" in err and "corrupt" not in err
        before = _last_scan(cli, board)
        status, _, err = cli.run("record", "desk", "--db", lib, "--port", board,
                                 env={"HOMING_DB_WAIT_S": "0.6"})
        assert status == 2 and "is busy" in err
        assert _last_scan(cli, board) == before  # refused before a scan was spent
    finally:
        _unlock(locker)
    status, out, _ = cli.run("places", "--db", lib)
    assert status == 0 and "dock" in out


_CREATOR = """
import json, sys
from omnihoming.places import PlaceLibrary
with PlaceLibrary(sys.argv[1]) as lib:
    lib.put(sys.argv[2], {"format": "omniscan/1", "features": []})
"""


@pytest.mark.slow
def test_ten_processes_creating_one_library_all_succeed(work):
    # The library's own creation path, in ten processes at once (no CLI command creates a library
    # without a scan, and ten virtual boards would cost more than the race needs).
    lib = work / "created-at-once.sqlite"
    procs = [subprocess.Popen([sys.executable, "-c", _CREATOR, str(lib), "p%d" % i],
                              stderr=subprocess.PIPE, text=True) for i in range(10)]
    errors = [p.communicate(timeout=60)[1] for p in procs]
    assert [p.returncode for p in procs] == [0] * 10, errors
    out = run_homing("places", "--db", lib, "--json").stdout
    assert sorted(p["name"] for p in json.loads(out)["places"]) == sorted("p%d" % i for i in range(10))


@pytest.fixture
def read_only_dir(work):
    """A directory on a read-only filesystem (a read-only bind mount), holding a library."""
    src, mnt = work / "ro-src", work / "ro"
    src.mkdir(exist_ok=True)
    mnt.mkdir(exist_ok=True)
    proc = subprocess.run(["mount", "--bind", "-o", "ro", str(src), str(mnt)], capture_output=True)
    if proc.returncode != 0:
        pytest.skip("cannot make a read-only mount here: %s" % proc.stderr.decode().strip())
    yield src, mnt
    subprocess.run(["umount", str(mnt)], check=True)


@pytest.mark.slow
def test_a_read_only_library_is_named_before_any_scan(cli, board, files, read_only_dir):
    src, mnt = read_only_dir
    _library_with_dock(src / "lib.sqlite", files)
    before = _last_scan(cli, board)
    status, _, err = cli.run("record", "desk", "--db", mnt / "lib.sqlite", "--port", board)
    assert status == 2 and "read-only" in err and "corrupt" not in err
    status, _, err = cli.run("record", "desk", "--db", mnt / "new.sqlite", "--port", board)
    assert status == 2 and "cannot create" in err and "read-only" in err
    assert _last_scan(cli, board) == before
    status, out, _ = cli.run("places", "--db", mnt / "lib.sqlite")  # reading still works
    assert status == 0 and "dock" in out


@pytest.mark.slow
def test_a_write_that_fails_after_the_scan_saves_the_scan_and_says_where(cli, board, files, work):
    lib = work / "refusing.sqlite"
    _library_with_dock(lib, files)
    con = sqlite3.connect(lib)
    with con:  # another tool's trigger: the library opens and locks fine, but refuses the row
        con.execute("CREATE TRIGGER no_more BEFORE INSERT ON places "
                    "BEGIN SELECT RAISE(ABORT, 'quota reached'); END")
    con.close()
    status, _, err = cli.run("record", "desk", "--db", lib, "--port", board, cwd=work)
    assert status == 2 and "quota reached" in err, err
    saved = Path(re.search(r"the scan just taken is saved in (\S+)", err).group(1))
    assert saved.parent == work and saved.name.startswith("desk-")
    status, out, _ = cli.run("solve", saved, files["good"], "--json")
    assert status == 0 and json.loads(out)["features"]["current"] > 0  # a whole, usable scan


@pytest.mark.slow
def test_damaged_rows_are_listed_and_named_and_the_others_stay_usable(cli, board, damaged_library):
    status, out, err = cli.run("places", "--db", damaged_library)
    assert status == 0
    listed = [ln.split()[0] for ln in out.splitlines()[1:]]
    assert listed == ["alist", "bad", "desk", "dock", "nulled"]
    for name, why in (("bad", "not JSON"), ("alist", "a JSON list"), ("nulled", "NoneType"),
                      ("desk", "1e+20 is not a time")):
        assert re.search(r"place '%s' .* is damaged: .*%s" % (name, re.escape(why)), err), err
    status, out, err = cli.run("where", "dock", "--db", damaged_library, "--port", board, "--json")
    assert status == 0 and json.loads(out)["place"] == "dock", err
    status, _, err = cli.run("where", "alist", "--db", damaged_library, "--port", board)
    assert status == 2 and "place 'alist' is damaged" in err


@pytest.mark.slow
def test_an_empty_file_reads_as_an_empty_library_and_stays_empty(cli, work):
    empty = work / "empty.sqlite"
    empty.write_bytes(b"")
    status, out, _ = cli.run("places", "--db", empty)
    assert status == 0 and out.startswith("no places in")
    status, _, err = cli.run("where", "dock", "--db", empty)
    assert status == 2 and "the library is empty" in err
    assert empty.stat().st_size == 0
