"""The virtual world and sensors measure what they should (firmware/boards/virtual/{world,sensors}.py)."""

import json
import math
import struct
from pathlib import Path

import pytest

from omnihoming.evaluation.scenes import scan_at
from omnihoming.fw import edges, sensors, world

from conftest import run_case

PROBE = "cases_virtual_world"  # tests/mpy_lib/cases_virtual_world.py

REPO = Path(__file__).resolve().parents[1]

DEFAULT_WORLD = REPO / "firmware" / "boards" / "virtual" / "worlds" / "default.json"


def _box_room(half_mm=2500.0, east_mm=1500.0, panels_east=None):
    """A square-ish room around the origin; the east wall at x = east_mm runs from south to north."""
    return world.World.from_dict({
        "walls": [
            {"from": [-half_mm, -half_mm], "to": [east_mm, -half_mm], "albedo": 0.5},
            {"from": [east_mm, -half_mm], "to": [east_mm, half_mm], "albedo": 0.5,
             "panels": panels_east or []},
            {"from": [east_mm, half_mm], "to": [-half_mm, half_mm], "albedo": 0.5},
            {"from": [-half_mm, half_mm], "to": [-half_mm, -half_mm], "albedo": 0.5},
        ]})


def _ping_at(rig, sample, max_mm=10000):
    tt = rig.turntable
    while tt.position != sample:
        tt.advance()
    return rig.sonar.ping_mm(max_mm)


def test_wall_at_a_known_distance_gives_that_range_within_noise():
    # facing the east wall square on (theta = 0) at 1500 mm: the nearest echo in the cone is the
    # perpendicular, 1500 mm; noise is 3 mm + 0.5 % = 10.5 mm rms, so 30 pings average within 6 mm
    # (3 standard errors) and none strays beyond 5 sigma (53 mm)
    rig = sensors.Rig(_box_room(), (0, 0), seed=5)
    got = [_ping_at(rig, 0) for _ in range(30)]
    assert all(abs(r - 1500) <= 53 for r in got)
    assert abs(sum(got) / len(got) - 1500) <= 6
    assert len(set(got)) > 3  # there is noise


def test_wide_beam_reports_the_nearest_echo_in_its_cone():
    # at theta = 5 degrees the axis hits the wall at 1500 / cos 5 = 1505.7 mm, but the cone
    # (+-7.5 degrees) contains the perpendicular: the sonar still says ~1500
    rig = sensors.Rig(_box_room(), (0, 0), seed=5)
    assert abs(_ping_at(rig, 50) - 1500) <= 53


def test_sonar_drops_out_at_grazing_incidence():
    # a corridor 600 mm wide and 40 m long: across it (90 degrees) the wall is 300 mm away; at 20
    # degrees the cone meets the walls 62-78 degrees off their normal (> 50): no echo, and nothing
    # else lies within 10 m
    corridor = world.World.from_dict({"walls": [
        {"from": [-20000, -300], "to": [20000, -300]}, {"from": [20000, 300], "to": [-20000, 300]}]})
    rig = sensors.Rig(corridor, (0, 0), seed=2)
    assert abs(_ping_at(rig, 900) - 300) <= 20
    assert _ping_at(rig, 200) == 0
    assert rig.sonar.ping_mm(10000) == 0


def _circ_cdeg(a, b):
    return abs((a - b + 18000) % 36000 - 18000)


@pytest.mark.parametrize("bearing_deg", [25.0, 37.33, -0.3, 0.04])
def test_albedo_edge_at_a_known_bearing_gives_a_feature_within_0_2_degree(bearing_deg):
    # the east wall (x = 1500) turns from dark to light at y = 1500 tan(bearing): seen from the
    # origin that boundary is at exactly bearing_deg; the rest of the room is uniform
    y_mm = 1500.0 * math.tan(math.radians(bearing_deg))
    room = _box_room(panels_east=[[2500.0 + y_mm, 0.2], [5000.0, 0.85]])
    rig = sensors.Rig(room, (0, 0), seed=3)
    intensity, ranges = sensors.simulate_scan(rig)
    feats = edges.extract(intensity, ranges)
    # (bearings near 0 check the wrap: -0.3 degree is reported as 359.7)
    nearest = min(feats, key=lambda f: _circ_cdeg(f[edges.F_THETA], 100 * bearing_deg))
    assert _circ_cdeg(nearest[edges.F_THETA], 100 * bearing_deg) <= 20
    assert nearest[edges.F_G] > 0  # dark (lower theta) to light
    assert abs(nearest[edges.F_R] - 1500 / math.cos(math.radians(bearing_deg))) <= 200


def test_default_world_is_laid_out_like_the_paper():
    # current = target + 670 mm at 244 degrees (paper's experiment), both in free space,
    # 20-40 features from each place
    w = world.World.load(str(DEFAULT_WORLD))
    (xt, yt), (xc, yc) = w.places["target"], w.places["current"]
    assert math.hypot(xc - xt, yc - yt) == pytest.approx(670.0, abs=0.2)
    assert math.degrees(math.atan2(yc - yt, xc - xt)) % 360 == pytest.approx(244.0, abs=0.02)
    for place in ("target", "current"):
        assert w.clearance_mm(*w.places[place]) > 300
        intensity, ranges = sensors.simulate_scan(sensors.Rig(w, w.places[place], seed=1))
        assert 20 <= len(edges.extract(intensity, ranges)) <= 40


def test_simulated_clock_follows_the_physics():
    # one revolution: 3600 steps of step_period_us plus 360 pings, each the echo's flight time
    # (r * 5.831 us/mm) or, with no echo, the flight time of max_mm
    rig = sensors.Rig(_box_room(), (0, 0), seed=1, step_period_us=500)
    t0 = rig.clock.now_us
    intensity, ranges = sensors.simulate_scan(rig)
    tof = sum((r if r else 10000) * sensors.TOF_US_PER_M // 1000 for r in ranges)
    assert rig.clock.now_us - t0 == 3600 * 500 + tof
    assert rig.turntable.at_index()


def test_ticks_diff_across_the_wrap():
    clock = sensors.SimClock(start_us=(1 << 30) - 100)
    a = clock.ticks_us()
    clock.sleep_us(250)
    b = clock.ticks_us()
    assert b < a  # wrapped
    assert clock.ticks_diff(b, a) == 250 and clock.ticks_diff(a, b) == -250


@pytest.mark.slow
def test_same_seed_same_first_scan_later_scans_fresh_noise_under_micropython():
    # (tests/mpy_lib/cases_virtual_world.py scan_crcs: per seed, the CRCs of two scans)
    first = run_case(PROBE, "scan_crcs", world_path=str(DEFAULT_WORLD), seeds=[1, 2])
    again = run_case(PROBE, "scan_crcs", world_path=str(DEFAULT_WORLD), seeds=[1, 2])
    assert first == again                         # fresh board, same arguments: bit for bit
    (s1a, s1b), (s2a, _) = first
    assert s1a != s1b                             # the second scan draws fresh noise
    assert s1a != s2a                             # another seed, another scan


@pytest.mark.slow
def test_per_step_sensor_calls_allocate_nothing_under_micropython():
    assert run_case(PROBE, "sensor_steps_allocation", world_path=str(DEFAULT_WORLD)) == "no allocation"


def test_line_sensor_counts_are_12_bit_and_avoid_the_e11_neighbourhood():
    # within ADC_SPIKE_BAND of 512/1536/2560/3584 a reading becomes the code itself (erratum E11)
    rig = sensors.Rig(world.World.load(str(DEFAULT_WORLD)), None, seed=4)
    intensity, _ = sensors.simulate_scan(rig)
    assert 0 <= min(intensity) and max(intensity) <= 4095
    for v in intensity:
        c = (v & ~0x3FF) | 0x200
        assert v == c or abs(v - c) > sensors.ADC_SPIKE_BAND


def test_replay_rig_returns_the_recording_resampled_to_the_boards_steps():
    # a recording at 0.2 degree (1800 samples) is interpolated linearly to 3600 steps: board step
    # 2k is sample k, step 2k+1 the mean of samples k and k+1; ranges are the nearest sample
    rec = [(k * 37) % 4096 for k in range(1800)]
    rng = [1000 + k for k in range(360)]
    rig = sensors.replay_rig(rec, 2, rng, 10)
    got, ranges = sensors.simulate_scan(rig)
    for k in (0, 1, 500, 1799):
        assert got[2 * k] == rec[k]
        assert got[2 * k + 1] == (rec[k] + rec[(k + 1) % 1800] + 1) // 2
    assert list(ranges) == rng


def test_replay_image_file_is_read_into_arrays(tmp_path):
    # the launcher's image: <4sHHHH> "OMRP", counts, steps in 0.1 degree, then u16 little-endian
    rec = [(k * 11) % 4096 for k in range(3600)]
    rng = [0 if k % 50 == 0 else 2000 + k for k in range(360)]
    path = tmp_path / "replay.bin"
    path.write_bytes(struct.pack("<4sHHHH", b"OMRP", 3600, 360, 1, 10)
                     + struct.pack("<3600H", *rec) + struct.pack("<360H", *rng))
    rig = sensors.load_replay_bin(str(path))
    got, ranges = sensors.simulate_scan(rig)
    assert list(got) == rec and list(ranges) == rng
    path.write_bytes(b"OMRP\x10\x0e")
    with pytest.raises(ValueError, match="replay"):
        sensors.load_replay_bin(str(path))


@pytest.mark.parametrize("bad, field", [
    ({"walls": [{"from": [0, 0], "to": [0, 0]}]}, "zero-length"),
    ({"walls": [{"from": [0, 0], "to": [1000, "x"]}]}, r"walls\[0\].to\[1\]"),
    ({"walls": [{"from": [0, 0], "to": [1000, 0], "albedo": 2}]}, "albedo"),
    ({"walls": [{"from": [0, 0], "to": [1000, 0], "panels": [[-5, 0.5]]}]}, r"panels\[0\]"),
    ({"boxes": [{"center": [0, 0], "size": [0, 10]}]}, "size"),
    ({"format": "omniworld/9", "walls": []}, "format"),
    ({}, "no walls"),
])
def test_bad_world_files_are_refused_naming_the_field(bad, field):
    with pytest.raises(world.WorldError, match=field):
        world.World.from_dict(bad)


def test_the_noise_stream_is_xorshift32_seeded_apart():
    # xorshift32 (13, 17, 5) from state 1, by hand: 1 ^ 1<<13 = 8193; 8193 >> 17 = 0, so 8193;
    # 8193 ^ 8193<<5 = 8193 ^ 262176 = 270369
    assert sensors.xorshift32(1) == 270369
    # the top bit survives the 32-bit mask: 0x80000000 ^ (<<13 masked: 0) = 0x80000000;
    # ^ >>17 = 0x80004000; ^ <<5 (0x00080000, masked) = 0x80084000
    assert sensors.xorshift32(0x80000000) == 0x80084000
    # a stream is xorshift32 from its (mixed, never zero) seed, after four warm-up draws
    for seed in (0, 1, 2, 0xFFFFFFFF):
        n = sensors.Noise(seed)
        state = n.state
        assert state != 0 and [n.next() for _ in range(3)] == [
            sensors.xorshift32(state), sensors.xorshift32(sensors.xorshift32(state)),
            sensors.xorshift32(sensors.xorshift32(sensors.xorshift32(state)))]
    assert sensors.Noise(1).state != sensors.Noise(2).state  # small seeds start far apart
    # the Gaussian draw: the Irwin-Hall sum of 4 x 12 bits, centred on 8190, in 1/1000 sigma
    g = [sensors.Noise(7).gauss_x1000() for _ in range(1)] + [
        x for n in [sensors.Noise(8)] for x in (n.gauss_x1000() for _ in range(4000))]
    assert all(-3465 <= x <= 3465 for x in g)  # |4 * 4095 - 8190| * 1000 // 2365 = 3463
    mean = sum(g) / len(g)
    sd = (sum((x - mean) ** 2 for x in g) / len(g)) ** 0.5
    assert abs(mean) < 60 and 930 < sd < 1070

@pytest.mark.slow
def test_board_rig_drops_the_ray_caster_between_renders_under_micropython():
    # make_rig (what hw.py calls) renders, then forgets world.py; a pose change loads it again
    assert run_case(PROBE, "rig_drops_ray_caster", world_path=str(DEFAULT_WORLD)) == \
        [True, True, True, [3500, 2500, 0]]


def test_replay_of_a_16_bit_recording_matches_the_hosts_extraction():
    # a 16-bit sensor's recording (values up to 65535) is shifted into 12 bits identically by the
    # replay rig and by edges.extract: the board's view of it gives the host's features
    rec = [(60000 if (k // 400) % 2 else 9000) + (k * 13) % 50 for k in range(3600)]
    rng = [1500 + 10 * (k // 30) for k in range(360)]
    assert edges.counts_shift(max(rec)) == 4   # 65535 >> 4 = 4095
    got, ranges = sensors.simulate_scan(sensors.replay_rig(rec, 1, rng, 10))
    assert max(got) <= 4095
    host = edges.extract(rec, rng)
    # steps at 400, 800, ..., 3200 samples (3599 and 0 are both low): 8 edges
    assert len(host) == 8 and edges.extract(list(got), list(ranges)) == host


def test_illumination_drifts_once_per_revolution_within_its_bounds():
    rig = sensors.Rig(_box_room(), (0, 0), seed=9)
    seen = set()
    for _ in range(6):
        g, o = rig.gain_q12, rig.offset_counts
        for _ in range(3599):          # within a revolution the light holds still
            rig.turntable.advance()
            assert (rig.gain_q12, rig.offset_counts) == (g, o)
        rig.turntable.advance()          # passing the index: a new revolution, new light
        seen.add((g, o))
        assert abs(g - 4096) <= 4096 * sensors.GAIN_DRIFT_PERMILLE // 1000 + 1
        assert abs(o) <= sensors.OFFSET_DRIFT_COUNTS
    assert len(seen) == 6


def test_plain_room_gives_edges_only_at_its_corners():
    # a uniform room (one albedo everywhere) seen off-centre: shading varies smoothly along each
    # wall (|cos incidence|) and jumps only where two walls meet, so the only features are the four
    # corners, at the bearings atan2(corner - pose); nothing along the walls passes the threshold
    room = _box_room(half_mm=2500.0, east_mm=2500.0)
    pose = (600.0, -400.0)
    intensity, ranges = sensors.simulate_scan(sensors.Rig(room, pose, seed=8))
    feats = edges.extract(intensity, ranges)
    corners = [(2500, -2500), (2500, 2500), (-2500, 2500), (-2500, -2500)]
    want = sorted(round(math.degrees(math.atan2(cy - pose[1], cx - pose[0])) % 360 * 100)
                  for cx, cy in corners)
    assert len(feats) == 4
    for f, t in zip(feats, want):
        assert _circ_cdeg(f[edges.F_THETA], t) <= 20


def test_replay_from_an_omniscan_file(tmp_path):
    # the raw profiles of an omniscan/1 file come back sample for sample; a file without them is
    # refused naming the replay
    rec = [(k * 7) % 4000 for k in range(3600)]
    rng = [1000 + 3 * k for k in range(360)]
    path = tmp_path / "scan.json"
    path.write_text(json.dumps({"format": "omniscan/1",
                                "intensity": {"step_deg": 0.1, "samples": rec},
                                "range": {"step_deg": 1.0, "max_mm": 10000, "samples_mm": rng}}))
    got, ranges = sensors.simulate_scan(sensors.load_replay_json(str(path)))
    assert list(got) == rec and list(ranges) == rng
    path.write_text(json.dumps({"format": "omniscan/1", "features": []}))
    with pytest.raises(ValueError, match="replay"):
        sensors.load_replay_json(str(path))


@pytest.mark.parametrize("heading_deg", [37.5, 359.9])
def test_a_turned_rig_renders_the_heading_zero_scan_turned_back(heading_deg):
    # sample k of a rig turned to heading h looks along the world bearing h + k * 0.1 degree, so for
    # h a whole number of samples (375 / 3599 line samples, 75 / 719.8 sonar rays) the clean profiles
    # are the heading-0 ones rolled by -h: equal up to the float rounding of the ray angles (one
    # count of 12 bits, or a ray landing on the other side of a surface's end: rare, few samples)
    w = world.World.load(str(DEFAULT_WORLD))
    straight = sensors.Rig(w, (2600, 2700), seed=3)
    turned = sensors.Rig(w, (2600, 2700), seed=3, heading_cdeg=int(round(heading_deg * 100)))
    n = len(straight.line_clean)
    k = int(round(heading_deg * 10))
    line_diff = [abs(turned.line_clean[i] - straight.line_clean[(i + k) % n]) for i in range(n)]
    assert sum(d > 1 for d in line_diff) <= 3
    m = len(straight.sonar_clean)
    ks = heading_deg * m / 360.0
    if abs(ks - round(ks)) < 1e-9:
        ks = int(round(ks))
        son_diff = [turned.sonar_clean[i] != straight.sonar_clean[(i + ks) % m] for i in range(m)]
        assert sum(son_diff) <= 2


def test_scan_at_a_heading_sees_every_feature_turned_by_minus_the_heading():
    # a heading that is no whole number of samples (123.45 degrees): every heading-0 feature
    # appears at theta - h within the detector's own scatter (0.05 degree: sub-ray rendering and
    # fresh sensor noise); the heading is recorded in the scan's pose

    w = world.World.load(str(DEFAULT_WORLD))
    h = 123.45
    s0 = scan_at(w, (2600, 2700), noise_seed=11)
    sh = scan_at(w, (2600, 2700), noise_seed=11, heading_deg=h)
    assert sh.meta["pose"]["heading_deg"] == h and s0.meta["pose"]["heading_deg"] == 0.0
    strong = [f for f in s0.features if abs(f.g) > 1.0]
    assert len(strong) >= 8
    hits = 0
    for f in strong:
        want = (f.theta_deg - h) % 360.0
        d = min(abs((g.theta_deg - want + 180.0) % 360.0 - 180.0) for g in sh.features)
        hits += d <= 0.05
    assert hits >= 0.9 * len(strong)
