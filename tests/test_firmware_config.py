"""The board's one configuration surface: config.resolve(FW_CONFIG) at boot (main.settings), read
by the scanner and the service and nowhere else. Every name in config.SETTINGS, overridden by a
board's FW_CONFIG, must change what the board does; each case below watches one effect on a small
fake board (360 samples of 1°, a bright panel over samples 90..179, the index at sample 5), scanned
under the unix port by the Scanner main.make_service builds (tests/mpy_lib/cases_firmware_config.py).
"""

import pytest

from conftest import run_case

PROBE = "cases_firmware_config"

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
    return run_case(PROBE, "runs", cases=cases)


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
    out = run_case(PROBE, "refusals",
                   configs=[{"SONAR_MAX_MM ": 1}, {"FW_MAJOR": 2}, {"SONAR_MAX_MM": "4000"}])
    assert out == ["FW_CONFIG: unknown setting SONAR_MAX_MM ", "FW_CONFIG: unknown setting FW_MAJOR",
                   "FW_CONFIG: SONAR_MAX_MM = '4000' is not an integer"]
