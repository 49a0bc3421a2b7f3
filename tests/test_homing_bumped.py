"""After a bump the robot touches what it bumped into, the way it was driving or where the sonar
shows it (``homing.contact_heading``): no move within BLOCKED_AHEAD_DEG (90°) of it is chosen
(``homing.explore_heading``, ``homing.detour_heading``'s ``touching_deg``), the way home that
presses into it is blocked (``homing.way_blocked_mm``), and a way around with none free near home
is looked for all round (``homing.wide_detour``). Every expected heading follows from the rules'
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


def _open_behind():
    """A room that shows the robot 400 mm of room every way but behind: readings of 3000 mm from
    140° to 220°, 400 mm elsewhere (no way ahead or beside is free for a move of 300 mm or more:
    a free window needs the move + EXPLORE_CLEAR_MM, 250 mm, beyond every echo in it)."""
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0,
                ranges_mm=[3000 if 140 <= k <= 220 else 400 for k in range(360)], max_mm=10000)


def test_with_no_way_around_near_home_it_is_looked_for_all_round():
    assert homing.DETOUR_MAX_DEG == 105.0 and homing.WIDE_DETOUR_MAX_DEG == 180.0
    scan = _open_behind()
    # untouched: no way within 105° of home (0°) is free (the 400 mm readings), 165° is the
    # nearest free one all round (below)
    assert homing.detour_heading(scan, 0.0, 700.0) is None
    assert homing.wide_detour(scan, 0.0, 700.0) == (165.0, 700.0)
    # home ahead (0°), touching ahead: 90° and 105° each side are not free (their windows hold the
    # 400 mm readings), so within DETOUR_MAX_DEG there is no way around
    assert homing.detour_heading(scan, 0.0, 700.0, touching_deg=0.0) is None
    # all round, the nearest to home, left first: 150° is not free (its window, 135°-165°, holds
    # the 400 mm readings at 135°-139°), 165° is (150°-180°: all 3000 mm; its corridor passes the
    # 400 mm readings at 130° and below 229 mm or more aside, outside the 120 mm + 3 % spread)
    assert homing.wide_detour(scan, 0.0, 700.0, 0.0) == (165.0, 700.0)
    # with nothing free for a whole move but room for EXPLORE_MIN_MM (300 mm): the same room with
    # 560 mm behind (free for 300 + 250 mm, not for 700 + 250): that shorter move, the same way
    short = Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, max_mm=10000,
                 ranges_mm=[560 if 140 <= k <= 220 else 400 for k in range(360)])
    assert homing.wide_detour(short, 0.0, 700.0, 0.0) == (165.0, 300.0)
    # and none where no way is free even for that
    assert homing.wide_detour(_scan_all(400), 0.0, 700.0, 0.0) is None


def _scan_all(mm):
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[mm] * 360,
                max_mm=10000)


def test_a_way_home_pressing_into_the_contact_is_blocked_whatever_the_sonar_shows():
    # the room open all round: the sonar shows every way free, yet 45° presses into a contact ahead
    assert homing.way_blocked_mm(_open(), 45.0, 1500.0) is None
    assert homing.way_blocked_mm(_open(), 45.0, 1500.0, touching_deg=0.0) == 0.0
    # a wall the sonar shows 1000 mm ahead is not what stopped the robot: still 0
    wall = _scan_all(1000)
    assert homing.blocked_mm(wall, 45.0, 1500.0) is not None
    assert homing.way_blocked_mm(wall, 45.0, 1500.0, touching_deg=0.0) == 0.0
    # 90° and beyond leave the contact: the sonar's say again
    assert homing.way_blocked_mm(_open(), 90.0, 1500.0, touching_deg=0.0) is None


def test_where_the_sonar_shows_what_it_touches_the_contact_is_there():
    assert homing.CONTACT_MM == homing.ROBOT_RADIUS_MM + homing.CORRIDOR_MARGIN_MM == 120.0
    # nothing within 120 mm: the contact is taken to be ahead (the way driven)
    assert homing.contact_heading(_open(), 0.0) == 0.0
    assert homing.contact_heading(_scan_all(400), 0.0) == 0.0
    # a box grazed at the left side: the nearest echo, 95 mm at 86° (readings of 100 mm at
    # 80°-92° around it), is within 120 mm and within 90° of ahead: the contact is at 86°
    ranges = [3000] * 360
    for k in range(80, 93):
        ranges[k] = 100
    ranges[86] = 95
    grazed = Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=ranges,
                  max_mm=10000)
    assert homing.contact_heading(grazed, 0.0) == 86.0
    # so a move at 115° (29° from it) presses into it, one at -5° (91° from it) does not
    assert homing._touching(115.0, 86.0) and not homing._touching(355.0, 86.0)
    # the same echo behind the way driven (a base that drove towards 200°: 86° is 114° from it) is
    # not what stopped it: ahead, 200°
    assert homing.contact_heading(grazed, 200.0) == 200.0
    # nearer than the robot's radius plus the margin only: at 121 mm it says nothing
    far = [121 if 80 <= k <= 92 else 3000 for k in range(360)]
    assert homing.contact_heading(Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0,
                                       ranges_mm=far, max_mm=10000), 0.0) == 0.0


def test_the_way_all_round_is_taken_only_where_the_loop_would_stop():
    # The room of _open_behind: no way within 105° of home (0°) is free, 165° all round is. A
    # drive of 1000 mm blocked wall_mm ahead leaves a reach of wall − ROBOT_RADIUS_MM (100) −
    # BLOCKED_MARGIN_MM (150): at 350 mm ahead the reach is 100 mm = 0.1 of the drive, where the
    # loop would stop — the way all round is taken; at 500 mm (reach 250 mm, a quarter) the loop
    # drives up to it instead: no way around.
    scan = _open_behind()
    assert homing.ROBOT_RADIUS_MM + homing.BLOCKED_MARGIN_MM == 250.0
    assert homing.way_around(scan, 0.0, 1000.0, 350.0, 700.0) == (165.0, 700.0)
    assert homing.way_around(scan, 0.0, 1000.0, 500.0, 700.0) is None
    # in the open room the nearest way near home is taken however far the obstacle (15° left,
    # for the move past it: the wall + 250 mm, at least an exploratory move, at most the drive)
    assert homing.way_around(_open(), 0.0, 1000.0, 500.0, 700.0) == (15.0, 750.0)
    assert homing.way_around(_open(), 0.0, 1000.0, 350.0, 700.0) == (15.0, 700.0)
