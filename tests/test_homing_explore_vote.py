"""Where a scan with no answer explores: the ways it suggests vote (``homing.suggested_heading``).

Every expected heading below follows from the rule's definition: a direction θ (every
SUGGEST_STEP_DEG = 5°) is free for a move of 700 mm when every range reading within
EXPLORE_WINDOW_DEG = 15° of it is at least 700 + EXPLORE_CLEAR_MM (250) = 950 mm; of the free
ones, the one within SUGGEST_DEG = 30° of the most weight wins, of equal weight the one with the
least weighted sum of squared angles to the ways within 30°, then the first from 0°.
"""

from omnihoming import homing
from omnihoming.scanfile import Scan

OPEN_MM = 3000  # free for any exploratory move
SHORT_MM = 600  # less than the 950 mm a 700 mm move needs


def _scan(short=()):
    """Range readings every 1° (reading k at k°): OPEN_MM, SHORT_MM over each (lo, hi) of
    ``short`` (both ends in)."""
    ranges = [OPEN_MM] * 360
    for lo, hi in short:
        for k in range(lo, hi + 1):
            ranges[k % 360] = SHORT_MM
    return Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=ranges,
                max_mm=10000)


def test_the_likeliest_rotation_counts_twice_and_the_nearest_of_equal_weight_wins():
    w = homing.SUGGEST_LIKELY_WEIGHT
    assert w == 2.0
    # the likeliest rotation's way at 100° (weight 2) against the echoes' (250°) and the middle's
    # (260°), which agree: 2 against 2; at 100° the squared angles sum to 0, at 255° to
    # 5² + 5² = 50 -> 100°
    ways = [(100.0, w), (250.0, 1.0), (260.0, 1.0)]
    assert homing.suggested_heading(_scan(), ways, 700.0) == 100.0
    # alone, the echoes' way (1) loses to the likeliest rotation's; without it, the two that
    # agree win, half-way between them: at 255° 5² + 5² = 50, at 250° or 260° 0 + 10² = 100
    assert homing.suggested_heading(_scan(), [(100.0, w), (250.0, 1.0)], 700.0) == 100.0
    assert homing.suggested_heading(_scan(), [(None, w), (250.0, 1.0), (260.0, 1.0)], 700.0) == 255.0
    # two ways 40° apart, both within 30° of 230°-250°: 240° sums 20² + 20² = 800, 230° or
    # 250° 10² + 30² = 1000
    assert homing.suggested_heading(_scan(), [(220.0, 1.0), (260.0, 1.0)], 700.0) == 240.0


def test_a_way_that_is_not_free_gives_the_free_direction_nearest_it_within_30_degrees():
    # readings 60°-100° short: θ is free when θ ± 15° misses them, θ <= 44° or θ >= 116°; on the
    # 5° grid 45° is 45° from a way at 90° (too far), 120° is 30° from it -> 120°
    ways = [(90.0, homing.SUGGEST_LIKELY_WEIGHT), (None, 1.0), (None, 1.0)]
    assert homing.suggested_heading(_scan([(60, 100)]), ways, 700.0) == 120.0
    # readings 45°-135° short: free only at θ <= 29° or θ >= 151°, none within 30° of 90° -> None
    # (the loop then goes where the most room is)
    assert homing.suggested_heading(_scan([(45, 135)]), ways, 700.0) is None
    # a shorter move needs less: 300 mm asks 550 mm, which the 600 mm readings give -> 90° itself
    assert homing.suggested_heading(_scan([(45, 135)]), ways, 300.0) == 90.0
    # no way at all, or a scan without a range profile: nothing to vote for
    assert homing.suggested_heading(_scan(), [(None, 2.0), (None, 1.0)], 700.0) is None
    bare = Scan(features=[], intensity_step_deg=0.1, range_step_deg=1.0, ranges_mm=[], max_mm=10000)
    assert homing.suggested_heading(bare, [(90.0, 2.0)], 700.0) is None


def test_the_way_back_is_not_taken():
    # the way back (avoid 180°) rules out every θ within EXPLORE_AVOID_DEG = 60° of it, so all of
    # 150°-210° around a way at 180°: None; a second way at 250° (70° from it) is taken
    assert homing.EXPLORE_AVOID_DEG == 60.0
    assert homing.suggested_heading(_scan(), [(180.0, 2.0)], 700.0, avoid_deg=180.0) is None
    assert homing.suggested_heading(_scan(), [(180.0, 2.0), (250.0, 1.0)], 700.0,
                                    avoid_deg=180.0) == 250.0
    # ... and the nearest allowed direction to a way 50° from the way back: 240° (60° from 180°)
    # is within 30° of a way at 230°, 10° from it; 235° and 230° are too near the way back
    assert homing.suggested_heading(_scan(), [(230.0, 1.0)], 700.0, avoid_deg=180.0) == 240.0
