"""After a bump the robot touches what it bumped into, the way it was driving: no move within
BLOCKED_AHEAD_DEG (90°) of that way is chosen (``homing.explore_heading``,
``homing.detour_heading``'s ``touching_deg``). Every expected heading follows from the rules'
definitions on a room open all round (every reading 3000 mm: free for any move)."""

from omnihoming import homing
from omnihoming.scanfile import Scan


def _open():
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[3000] * 360,
                max_mm=10000)


def test_an_exploratory_move_after_a_bump_does_not_press_into_it():
    assert homing.BLOCKED_AHEAD_DEG == 90.0
    # untouched, a free preferred way is taken as it is
    assert homing.explore_heading(_open(), 700.0, prefer_deg=45.0) == (45.0, 700.0)
    # touching ahead (0°): 45° is refused; of the candidates every 5° only 90°-270° are left, all
    # as free: the middle of that run of 37 is 180°
    assert homing.explore_heading(_open(), 700.0, prefer_deg=45.0, touching_deg=0.0) == (180.0, 700.0)
    # 90° itself is not within 90° (the contact's tangent): a preferred way there is taken
    assert homing.explore_heading(_open(), 700.0, prefer_deg=90.0, touching_deg=0.0) == (90.0, 700.0)
    # touching towards 200° (a base that drove that way without turning): 45° is 155° from it
    assert homing.explore_heading(_open(), 700.0, prefer_deg=45.0, touching_deg=200.0) == (45.0, 700.0)


def test_the_way_around_after_a_bump_is_the_nearest_one_that_leaves_the_contact():
    # home ahead (0°), the room open: untouched, the first way tried, 15° left, is free
    assert homing.detour_heading(_open(), 0.0, 700.0) == (15.0, 700.0)
    # touching ahead: 15°-75° each side press into it; 90° left is the nearest that does not
    assert homing.detour_heading(_open(), 0.0, 700.0, touching_deg=0.0) == (90.0, 700.0)
    # on the right side only (side -1): 270°
    assert homing.detour_heading(_open(), 0.0, 700.0, side=-1, touching_deg=0.0) == (270.0, 700.0)
