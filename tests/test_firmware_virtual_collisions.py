"""The virtual robot's footprint against the world: free poses, bumps, the room's inside
(firmware/boards/virtual/world.py ``in_room`` / ``free`` / ``move``, sensors.Pose)."""

import math
import random
from pathlib import Path

import pytest

from omnihoming.fw import world

from conftest import run_case

REPO = Path(__file__).resolve().parents[1]
DEFAULT_WORLD = REPO / "firmware" / "boards" / "virtual" / "worlds" / "default.json"
R = world.ROBOT_RADIUS_MM


def _default():
    return world.World.load(str(DEFAULT_WORLD))


def test_free_poses_in_the_default_world():
    w = _default()
    # the default room is the rectangle 0..6000 x 0..5000 (its four walls); the box centred at
    # (3300, 4200), 500 x 400 turned 15 deg, holds (3474, 4434): 174 mm east, 234 mm north of the
    # centre is (in the box's frame) 0.966*174 + 0.259*234 = 229 < 250 across, -0.259*174 + 0.966*234
    # = 181 < 200 along: inside
    assert w.free(2600, 2700)
    assert not w.free(3474, 4434) and w.in_room(3474, 4434)
    assert not w.free(6571, 6553) and not w.in_room(6571, 6553)
    assert not w.free(-5, 100) and not w.in_room(-5, 100)
    # the west wall is the line x = 0: clearance x, so the footprint fits from x = R on
    assert not w.free(R - 1, 2500) and w.free(R + 1, 2500)


def test_a_world_without_walls_has_no_room_to_leave():
    w = world.World.from_dict({"boxes": [{"center": [0, 0], "size": [400, 400]}]})
    assert w.in_room(1e6, -1e6) and w.free(1000, 0) and not w.free(0, 0)


def test_an_unobstructed_move_ends_where_it_was_sent():
    assert _default().move(2600, 2700, 2700, 2800) == (2700, 2800, False)


def test_a_move_into_a_wall_stops_at_the_contact():
    # north from (2600, 2700) nothing stands before the wall y = 5000 (the boxes near x = 2600 end
    # west of 1700 and east of 3000): the footprint touches it at y = 5000 - R, found to 1 mm
    x, y, bumped = _default().move(2600, 2700, 2600, 6000)
    assert bumped and x == 2600 and 5000 - R - world.MOVE_REFINE_MM <= y <= 5000 - R


def test_a_move_into_a_box_stops_outside_it_and_a_blocked_start_does_not_move():
    w = _default()
    x, y, bumped = w.move(2600, 2700, 3300, 4200)   # aimed at the box's centre
    assert bumped and w.free(x, y) and not w.free(x + 0.02 * (3300 - x), y + 0.02 * (4200 - y))
    assert w.move(3474, 4434, 2600, 2700) == (3474, 4434, True)


def test_a_bump_leaves_the_robot_where_it_fits_in_whole_mm():
    # the board reports and keeps the robot's pose in whole mm (sensors.Rig): a stop a fraction of
    # a mm from a turned box or a diagonal contact, rounded, could put the footprint into it, and
    # from there no move goes anywhere (``move`` refuses a start that is not free). 300 random
    # moves of 3 m in the default world (seeded): every bump's stop, rounded, fits, and the robot
    # can drive back the way it came. Before the stop was made to fit, 19 of the 210 bumps here
    # did not, and the robot stayed stuck for every move after.
    w = _default()
    rng = random.Random(1)
    bumps = 0
    for _ in range(300):
        x0, y0 = rng.uniform(300, 5700), rng.uniform(300, 4700)
        if not w.free(x0, y0):
            continue
        a = rng.uniform(0.0, 2.0 * math.pi)
        x, y, bumped = w.move(x0, y0, x0 + 3000 * math.cos(a), y0 + 3000 * math.sin(a))
        if not bumped:
            continue
        bumps += 1
        xr, yr = round(x), round(y)
        assert w.free(xr, yr), (x0, y0, x, y)
        assert math.dist(w.move(xr, yr, x0, y0)[:2], (xr, yr)) >= min(1.0, math.dist((x0, y0), (x, y)) - 2.0)
    # enough bumps that the claim is tested (210 with this seed on the default world of now;
    # an exact count would fail on any change to the room, not to the stop)
    assert bumps >= 150


@pytest.mark.slow
def test_the_board_refuses_a_pose_in_a_box_and_bumps_under_micropython():
    # the firmware's Pose on the unix port: a refused set leaves the pose as it was; a move into
    # the north wall stops at y = 5000 - R (rounded to whole mm) facing the heading sent
    out = run_case("cases_virtual_world", "pose_moves", world_path=str(DEFAULT_WORLD))
    assert out[0] == [True, [2600, 2700, 0]]
    assert out[1] in ([True, [2600, y, 9000]] for y in (4899, 4900))
    assert out[2] == [False, [1200, 2300, 4500]]
