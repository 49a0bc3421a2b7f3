"""The board's one configuration surface: config.resolve(FW_CONFIG) at boot (main.settings), read
by the scanner and the service and nowhere else. Every name in config.SETTINGS, overridden by a
board's FW_CONFIG, must change what the board does; each case below watches one effect on a small
fake board (360 samples of 1°, a bright panel over samples 90..179, the index at sample 5).
"""

import json

import pytest

from conftest import run_micropython

BOARD = """
import json, config, main, scanner, wire
from fakehw import FakeClock

class TT:
    def __init__(self, clock, late=0, index=True):
        self.clock, self.pos, self.late, self.index = clock, 0, late, index
        self.samples_per_rev = 360
        self.motor_steps_per_rev = 360
        self.step_period_us = 100
    def advance(self):
        self.pos += 1
        self.clock.advance(100)
    def at_index(self):
        # the mark at sample 5, then (a motor losing steps) `late` samples after each revolution
        p = self.pos - 5
        return self.index and (p == 0 or (p >= 360 and (p - self.late) % 360 == 0))

class Line:
    def __init__(self, tt):
        self.tt = tt
    def read(self):
        p = (self.tt.pos - 5) % 360
        return 3000 if 90 <= p < 180 else 1000

class Sonar:
    def __init__(self):
        self.max_seen = 0
    def cycle_us(self, max_mm):
        return 0
    def fire(self, max_mm):
        self.max_seen = max_mm
    def echo_mm(self):
        return 1000

class Tx:
    def __init__(self):
        self.progress_frames = 0
    def progress(self, *a):
        self.progress_frames += 1
    def log(self, *a):
        pass

class Board:
    pass

def board(fw, late=0, index=True):
    b = Board()
    b.clock = FakeClock()
    b.turntable = TT(b.clock, late, index)
    b.line = Line(b.turntable)
    b.sonar = Sonar()
    b.pose = None
    b.BOARD_KIND = 1
    b.FW_CONFIG = fw
    return b

def scan(fw, args=(0, 0, 0, 0), late=0, index=True):
    b = board(fw, late, index)
    cfg = main.settings(b)
    tx = Tx()
    sc = scanner.Scanner(b, tx, lambda: False, cfg, main.detector_factory(cfg))
    out = {"check": sc.check(*args)}
    if out["check"]:
        return out
    try:
        sc.prepare(1)
        sc.acquire()
        sc.process()
        out["fault"] = None
    except scanner.ScanFault as e:
        out["fault"] = [e.code, e.detail]
    det = sc.detector
    fig = sc.figures()
    out.update({"pings": fig["pings"], "tof_limit_ms": fig["tof_limit_ms"],
                "lost": fig["lost_steps"], "progress": tx.progress_frames,
                "max_mm": b.sonar.max_seen, "features": sc.n_features,
                "max_features": fig["max_features"],
                "viper": det.use_viper if det else None})
    return out

CASES = CASES_HERE
print(json.dumps({"settings": list(config.SETTINGS),
                  "runs": [[scan({}, *c[2:]), scan(c[0], *c[2:])] for c in CASES]}))
"""

# (FW_CONFIG, what changes, scan args...) — one case per setting, in config.SETTINGS order
CASES = [
    ({"SONAR_STEP_DDEG": 20}, "pings"),
    ({"SONAR_MIN_STEP_DDEG": 20}, "check", (10, 0, 0, 0)),
    ({"SONAR_MAX_MM": 2000}, "max_mm"),
    ({"AIR_TEMP_C": 40}, "tof_limit_ms"),
    ({"PROGRESS_MIN_DDEG": 90}, "progress", (0, 0, 0, 10)),
    ({"INDEX_SEARCH_REVS": 3}, "fault", (0, 0, 0, 0), 0, False),
    ({"LOST_STEPS_TOLERANCE": 5}, "fault", (0, 0, 0, 0), 3),
    ({"LOST_STEPS_WINDOW": 2}, "fault", (0, 0, 0, 0), 3),
    ({"EDGE_THRESHOLD_Q8": 8}, "features"),
    ({"LOWPASS_HALF_WIDTH": 1}, "features"),
    ({"MAX_FEATURES": 1}, "max_features"),
    ({"EDGE_VIPER": False}, "viper"),
]


@pytest.fixture(scope="module")
def runs():
    cases = [[c[0], c[1]] + [list(a) if isinstance(a, tuple) else a for a in c[2:]] for c in CASES]
    out = run_micropython(BOARD.replace("CASES_HERE", json.dumps(cases)
                                        .replace("false", "False").replace("true", "True")))
    return json.loads(out.stdout.decode().strip().splitlines()[-1])


def test_every_setting_has_a_case(runs):
    assert [next(iter(c[0])) for c in CASES] == runs["settings"]


@pytest.mark.parametrize("k", range(len(CASES)), ids=[next(iter(c[0])) for c in CASES])
def test_an_override_takes_effect(runs, k):
    default, overridden = runs["runs"][k]
    key = CASES[k][1]
    assert default[key] != overridden[key], (CASES[k][0], default[key])
    expected = {
        # 1° sonar by default: 360 pings; 2°: 180
        "pings": (360, 180),
        # SONAR_MIN_STEP_DDEG 20 refuses a 1° sonar step: NAK BAD_FIELD (2)
        "check": (0, 2),
        "max_mm": (10000, 2000),
        # 40 °C: 343 + 0.6 × 20 = 355 m/s, a round trip to 10 m of round(2e7 / 355) = 56338 µs
        # instead of 58309 (config.sound_mm_per_s)
        "tof_limit_ms": (360 * 58309 // 1000, 360 * 56338 // 1000),
        # PROGRESS at the start, every max(10 ddeg asked, PROGRESS_MIN_DDEG) — 1 sample of 1°,
        # or 9 with 90 — and the processing phase's two: 1 + 360 + 2 vs 1 + 40 + 2
        "progress": (363, 43),
        # no index at all: the search gives up after INDEX_SEARCH_REVS revolutions of 360 samples
        "fault": None,
        # the panel's 2000-count step low-passed over 9 samples (h = 4) stays under the default
        # threshold at 360 samples; a threshold of 8 (Q8) or a 3-sample filter (h = 1) finds its
        # two edges
        "features": (0, 2),
        "max_features": (64, 1),
        "viper": (True, False),
    }[key]
    if expected is not None:
        assert (default[key], overridden[key]) == expected


def test_index_and_lost_step_settings_give_the_documented_faults(runs):
    by_name = {next(iter(c[0])): runs["runs"][k] for k, c in enumerate(CASES)}
    # wire.ERR_INDEX_NOT_FOUND = 2, ERR_LOST_STEPS = 3 (protocol/PROTOCOL.md)
    assert [r["fault"] for r in by_name["INDEX_SEARCH_REVS"]] == [[2, 720], [2, 1080]]
    # the mark 3 samples late: beyond the default tolerance (1), within 5
    assert [r["fault"] for r in by_name["LOST_STEPS_TOLERANCE"]] == [[3, 3], None]
    assert by_name["LOST_STEPS_TOLERANCE"][1]["lost"] == 3
    # looked for 36 samples past the revolution by default (found, 3 late), only 2 with the override
    assert [r["fault"] for r in by_name["LOST_STEPS_WINDOW"]] == [[3, 3], [2, 362]]


def test_unknown_or_non_integer_settings_are_refused():
    out = run_micropython("""
import config
for fw in ({"SONAR_MAX_MM ": 1}, {"FW_MAJOR": 2}, {"SONAR_MAX_MM": "4000"}):
    try:
        config.resolve(fw)
        print("accepted")
    except ValueError as e:
        print(e)
""").stdout.decode().splitlines()
    assert out == ["FW_CONFIG: unknown setting SONAR_MAX_MM ", "FW_CONFIG: unknown setting FW_MAJOR",
                   "FW_CONFIG: SONAR_MAX_MM = '4000' is not an integer"]
