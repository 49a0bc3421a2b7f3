"""People and light in the virtual world (firmware/boards/virtual/world.py): what the line sensor
and the sonar see of them, and where the robot may stand — on CPython and on the unix port."""

import json
import math

import pytest

from omnihoming.fw import world

from conftest import run_case

BLACK, SPAN = world.LINE_BLACK_COUNTS, world.LINE_SPAN_COUNTS


def _room(**extra):
    """A 5 m square room around the origin (walls at x, y = ±1500 / 2500 mm, albedo 0.5)."""
    d = {"walls": [{"from": [-2500, -2500], "to": [1500, -2500], "albedo": 0.5},
                   {"from": [1500, -2500], "to": [1500, 2500], "albedo": 0.5},
                   {"from": [1500, 2500], "to": [-2500, 2500], "albedo": 0.5},
                   {"from": [-2500, 2500], "to": [-2500, -2500], "albedo": 0.5}]}
    d.update(extra)
    return d


def _render(d, x=0.0, y=0.0):
    from array import array
    w = world.World.from_dict(d)
    line = array("H", bytes(2 * 3600))
    sonar = array("H", bytes(2 * 720))
    w.render(x, y, line, sonar)
    return line, sonar


def _counts(albedo_shaded):
    # the clean count of a flat region: black level + span × (albedo × shading)
    return BLACK + int(albedo_shaded * SPAN + 0.5)


def test_a_person_is_seen_with_its_albedo_and_echoes_from_its_front():
    # a person (radius 200, albedo 0.9) 1000 mm east: straight at it the surface is face-on
    # (shading 1), so the line reads 150 + 3600 × 0.9; beside it (30°) the wall, 150 + 3600 × 0.5 ×
    # (0.7 + 0.3 cos 30°); the sonar's nearest echo straight ahead is the person's front, 800 mm
    line0, sonar0 = _render(_room())
    line, sonar = _render(_room(people=[{"at": [1000, 0], "radius": 200, "albedo": 0.9}]))
    assert line[0] == _counts(0.9)
    assert line0[0] == _counts(0.5)
    assert line[300] == line0[300] == _counts(0.5 * (0.7 + 0.3 * math.cos(math.radians(30))))
    assert sonar[0] == 800 and sonar0[0] == 1500
    # the person subtends asin(200/1000) = 11.5°; beyond that and its cone, the wall as before
    assert line[200] == line0[200]   # 20°


@pytest.mark.parametrize("echo_deg, expect", [(45.0, 813), (5.0, 1534)])
def test_a_persons_own_echo_angle_decides_where_it_answers_the_sonar(echo_deg, expect):
    # a ray β off the person's centre meets its surface at incidence asin(5 sin β) (d = 1000 sin β,
    # r = 200): it echoes while that is within echo_deg, i.e. for β ≤ asin(sin(echo) / 5) — 8.1°
    # at 45°, 1.0° at 5°. At 12° the sonar's cone (±7.5°, nearest echo) reaches down to 4.5°: with
    # 45° the ray at 4.5° echoes, from 1000 cos 4.5° − √(200² − (1000 sin 4.5°)²) = 813 mm; with 5°
    # every ray up to asin(0.2) = 11.54° is swallowed by the person and the nearest echo is the
    # wall at the first ray past it (rays every 0.5°): 1500 / cos 12° = 1534 mm
    _, sonar = _render(_room(people=[{"at": [1000, 0], "radius": 200, "albedo": 0.5,
                                      "echo_deg": echo_deg}]))
    assert abs(sonar[24] - expect) <= 2   # 12° at 2 rays per degree


def test_a_walking_person_is_seen_where_it_is_when_the_scanner_looks():
    # walking from 1000 mm east (at the index) to 1000 mm north within the revolution: at 3° (the
    # start of the scan) it has walked 8 mm and is seen as a person standing east is; by 90° (a
    # quarter through) it is a quarter of the way, (750, 250) — at bearing 18.4°, not north — so at
    # 90° the line and the sonar see the wall as in the empty room
    person = {"at": [1000, 0], "radius": 200, "albedo": 0.9}
    line, sonar = _render(_room(people=[dict(person, walk_to=[0, 1000])]))
    standing, _ = _render(_room(people=[person]))
    line0, sonar0 = _render(_room())
    assert abs(line[30] - standing[30]) <= 15 and standing[30] > line0[30] + 1000
    assert line[900] == line0[900] and sonar[180] == sonar0[180] == 2500
    assert abs(sonar[0] - 800) <= 10


def test_light_on_one_side_and_a_lamp_scale_what_the_line_sees():
    # a side light ×1.3 towards +x through the origin, ramp 1 m wide: the east wall (x = 1500,
    # ramp 2.0 → 1) is lit 1.3×, the west wall (x = -2500, ramp < 0 → 0) as before. A lamp at
    # (1400, 0), gain 0.5, reach 1000 mm, adds 0.5 × 10⁶ / (10⁶ + 100²) = 0.495 at (1500, 0)
    side = {"light": {"sides": [{"through": [0, 0], "toward_deg": 0, "gain": 1.3, "soft_mm": 1000}]}}
    line, _ = _render(_room(**side))
    assert line[0] == _counts(0.5 * 1.3)
    assert line[1800] == _counts(0.5)
    lamp = {"light": {"lamps": [{"at": [1400, 0], "gain": 0.5, "reach_mm": 1000}]}}
    line, _ = _render(_room(**lamp))
    assert abs(line[0] - _counts(0.5 * (1 + 0.5 * 1e6 / (1e6 + 100 ** 2)))) <= 1
    room = {"light": {"gain": 0.8}}
    line, _ = _render(_room(**room))
    assert line[1800] == _counts(0.5 * 0.8)


def test_people_block_the_robot_along_their_whole_walk():
    w = world.World.from_dict(_room(people=[{"at": [1000, 0], "radius": 200, "walk_to": [1000, 1000]}]))
    # (400, 500): 600 mm from the walk's line, less the radius (the east wall is 1100 mm away)
    assert w.clearance_mm(400, 500) == pytest.approx(400.0, abs=0.01)
    assert w.clearance_mm(1000, 500) == pytest.approx(-200.0, abs=0.01)
    assert not w.free(1000, 1250)                  # 50 mm beyond the walk's end: inside the body
    x, y, bumped = w.move(0, 500, 1400, 500)       # drive east into the path: stop at 1000-200-100
    assert bumped and x == pytest.approx(700.0, abs=1.5)


@pytest.mark.parametrize("people, light, message", [
    ([{"at": [0, 0], "radius": -5}], None, "people[0].radius"),
    ([{"at": [0]}], None, "people[0].at"),
    ([{"at": [0, 0], "albedo": 2}], None, "people[0].albedo"),
    ([{"at": [0, 0], "echo_deg": 120}], None, "people[0].echo_deg"),
    ({}, None, "people: expected a list"),
    (None, {"gain": -1}, "light.gain"),
    (None, {"sides": [{"through": [0, 0], "soft_mm": 0}]}, "light.sides[0].soft_mm"),
    (None, {"lamps": [{"at": "x"}]}, "light.lamps[0].at"),
])
def test_bad_people_and_light_are_refused_naming_the_field(people, light, message):
    extra = {}
    if people is not None:
        extra["people"] = people
    if light is not None:
        extra["light"] = light
    with pytest.raises(world.WorldError, match=message.replace("[", r"\[").replace("]", r"\]")):
        world.World.from_dict(_room(**extra))


@pytest.mark.slow
def test_people_and_light_render_the_same_under_micropython(tmp_path):
    # the board renders a changed world itself: the unix port's profiles equal CPython's
    d = _room(people=[{"at": [1000, 0], "radius": 200, "albedo": 0.9, "walk_to": [0, 1000],
                       "echo_deg": 20}],
              light={"gain": 1.1, "sides": [{"through": [0, 0], "toward_deg": 90, "gain": 0.75}],
                     "lamps": [{"at": [-2000, 0], "gain": 0.6}]})
    path = tmp_path / "w.json"
    path.write_text(json.dumps(d))
    line, sonar = _render(d)
    got = run_case("cases_virtual_world", "render_sums", world_path=str(path))
    want = [sum(line), sum(sonar), line[0], line[900], sonar[0]]
    # the same float arithmetic (doubles on the unix port); a rounding at a .5 may differ by one
    assert abs(got[0] - want[0]) <= 36 and abs(got[1] - want[1]) <= 7 and got[2:] == want[2:]
