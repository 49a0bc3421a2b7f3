"""``homing selftest``: the board's self-test (firmware/selftest.py) run through the REPL path that
flashing uses, on a virtual board started as a user starts one; the board serves the link again
afterwards. The RP2040's checks on its pin-level fakes are in tests/test_rp2040_hw.py.
"""

import json
import subprocess
import sys

import pytest

from omnihoming.link.ports import first_contact

#: every test here takes seconds: left out of `make test-fast` (README, under "Layout")
pytestmark = pytest.mark.slow


def _selftest(*args):
    return subprocess.run([sys.executable, "-m", "omnihoming", "selftest", *args],
                          capture_output=True, text=True, timeout=120)


def test_selftest_on_a_virtual_board_reports_its_sensors_and_leaves_it_serving(start_board):
    _proc, device = start_board()
    first_contact(device).close()
    r = _selftest("--port", device, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["board"] == "virtual" and rep["port"] == device
    names = [c[0] for c in rep["checks"]]
    assert names == ["heap", "adc", "line", "index", "motor", "sonar", "timing"]
    assert all(c[1] == "ok" for c in rep["checks"]), rep["checks"]
    f = rep["figures"]
    # 36 sample steps of the virtual table's 500 µs each, on its simulated clock
    assert f["move_us"] == 36 * 500 and f["step_period_us"] == 500
    # the table boots on its index mark (sample 0); the default world has a wall within 10 m
    assert f["index_at_rest"] is True
    assert 0 < f["sonar_mm"] <= 10000 and 0 <= f["line_min"] <= f["line_max"] <= 4095
    # reset after the test: the link answers again
    dev = first_contact(device, boot_s=15.0)
    try:
        assert dev.info["board"] == "virtual"
    finally:
        dev.close()


def test_selftest_text_report_names_every_check(start_board):
    _proc, device = start_board()
    first_contact(device).close()
    r = _selftest("--port", device)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("omnihoming selftest: board virtual on %s" % device)
    assert [ln.split()[0] for ln in lines[1:-1]] == ["heap", "adc", "line", "index", "motor",
                                                     "sonar", "timing"]
    assert lines[-1].strip().startswith("figures: ")


def test_selftest_without_a_board_says_so():
    r = _selftest("--port", "/dev/no-such-board")
    assert r.returncode == 1
    assert "no-such-board" in r.stderr and "Traceback" not in r.stderr
