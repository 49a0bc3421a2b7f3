"""What a command leaves behind and where it says it: results on stdout, progress on stderr (a bar
on a terminal, quiet when piped, JSON events with --json), no file made by a refused command."""

import io
import json

import pytest

from conftest import run_homing

from omnihoming import progress


def _events(stderr):
    out = []
    for line in stderr.splitlines():
        if line.startswith("{"):
            doc = json.loads(line)
            if doc.get("event") == "progress":
                out.append(doc)
    return out


def _scan_file(tmp_path, name="good.json"):
    path = tmp_path / name
    out = run_homing("scan", "--port", "virtual", "-o", path, env={"HOMING_PORT": ""})
    assert out.returncode == 0, out.stderr
    return path


@pytest.mark.slow
def test_a_refused_record_leaves_no_new_library(tmp_path):
    db = tmp_path / "new.sqlite"
    out = run_homing("record", "--scan", tmp_path / "missing.json", "--db", db)
    assert out.returncode == 2 and "missing.json" in out.stderr
    assert not db.exists()  # an empty new .sqlite was left before
    out = run_homing("record", "x", "--port", "/dev/null", "--db", db)
    assert out.returncode == 2 and "not a serial device" in out.stderr
    assert not db.exists()
    out = run_homing("places", "--db", db)  # still no library: named as such
    assert out.returncode == 2 and "no place library" in out.stderr


@pytest.mark.slow
def test_record_prints_its_result_on_stdout_and_reports_progress_with_json(tmp_path):
    good = _scan_file(tmp_path)
    files = [tmp_path / ("p%d.json" % i) for i in range(5)]
    for f in files:
        f.write_text(good.read_text())
    db = tmp_path / "lib.sqlite"
    out = run_homing("record", "--scan", *files, "--db", db)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("recorded 5 places from files (%s)" % db)
    assert "recorded" not in out.stderr and _events(out.stderr) == []  # piped: quiet
    out = run_homing("record", "--scan", *files, "--db", db, "--replace", "--json")
    assert out.returncode == 0, out.stderr
    assert len(json.loads(out.stdout)["places"]) == 5
    events = [e for e in _events(out.stderr) if e["task"] == "reading scan files"]
    assert events[0]["done"] == 0 and events[-1] == {
        "event": "progress", "task": "reading scan files", "done": 5, "total": 5, "unit": "file",
        "end": True}


@pytest.mark.slow
def test_scan_to_an_empty_name_says_so(tmp_path):
    out = run_homing("scan", "-o", "", "--port", "virtual")
    assert out.returncode == 2 and "-o '': an empty file name" in out.stderr
    assert "directory" not in out.stderr


@pytest.mark.slow
def test_go_reports_each_scan_with_its_step_number(tmp_path):
    db = tmp_path / "lib.sqlite"
    env = {"HOMING_PORT": ""}
    assert run_homing("record", "dock", "--db", db, "--pose", "2600,2700,0", env=env).returncode == 0
    out = run_homing("go", "dock", "--db", db, "--pose", "2300,2400,90", "--json", env=env)
    steps = json.loads(out.stdout)["steps"]
    assert len(steps) >= 2, out.stderr
    tasks = [e["task"] for e in _events(out.stderr) if e.get("end")]
    # every scan's progress names its step: the first (taken to locate the robot), then each one
    assert tasks == ["step %d: scan" % (k + 1) for k in range(len(steps))]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_bar_on_a_terminal_quiet_when_piped_and_json_with_json(monkeypatch):
    term = _Terminal()
    monkeypatch.setattr("sys.stderr", term)
    with progress.stage("step 2"):
        with progress.task("scan", total=100, unit="%") as bar:
            bar.update(25)
    shown = term.getvalue()
    assert "\rstep 2: scan:   0%|" in shown and "/100 [" in shown  # tqdm's bar, labelled
    piped = io.StringIO()
    monkeypatch.setattr("sys.stderr", piped)
    with progress.task("scan", total=4) as t:
        t.update(4)
    assert piped.getvalue() == ""
    progress.events(True)
    try:
        with progress.stage("leg 1/2"), progress.stage("step 3"):
            with progress.task("scan", total=100, unit="%") as t:
                t.update(100)
    finally:
        progress.events(False)
    got = [json.loads(line) for line in piped.getvalue().splitlines()]
    assert got[0] == {"event": "progress", "task": "leg 1/2: step 3: scan", "done": 0,
                      "total": 100, "unit": "%"}
    assert got[-1]["done"] == 100 and got[-1]["end"] is True


def test_the_demo_names_its_stage_in_its_progress(capsys):
    from omnihoming.commands import demo

    assert demo.STAGES[0] == "flash" and demo.STAGES[-1] == "pictures"
    assert len(demo.STAGES) == 3 + len(demo.EXPERIMENTS)
    piped = io.StringIO()
    progress.events(True)
    try:
        import sys
        old, sys.stderr = sys.stderr, piped
        try:
            with demo._stage("experiment turned"), progress.stage("step 2"):
                progress.task("scan", total=100, unit="%").close()
        finally:
            sys.stderr = old
    finally:
        progress.events(False)
    n = len(demo.STAGES)
    assert "demo: demo %d/%d: experiment turned" % (n - 1, n) in piped.getvalue()
    assert _events(piped.getvalue())[-1]["task"] == "demo %d/%d: step 2: scan" % (n - 1, n)
