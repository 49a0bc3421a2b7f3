"""Generated rooms (evaluation/worlds.py): deterministic varied worlds with place pairs in their
free space, the rooms the bench and the calibration scan."""

import math

import pytest

from omnihoming.evaluation import worlds
from omnihoming.fw import world


@pytest.mark.slow
def test_random_scenes_are_deterministic_rooms_with_valid_place_pairs():
    for seed in range(30):
        d, pairs = worlds.random_scene(seed, n_pairs=5)
        assert worlds.random_scene(seed, n_pairs=5) == (d, pairs)
        xs = [wall["from"][0] for wall in d["walls"]]
        ys = [wall["from"][1] for wall in d["walls"]]
        assert 2700 <= max(xs) - min(xs) <= 8300 and 2700 <= max(ys) - min(ys) <= 8300
        assert 3 <= len(d["boxes"]) <= 7  # a room has several boxes
        w = world.World.from_dict(d)
        assert len(pairs) == 5
        for (xt, yt), (xc, yc) in pairs:
            assert 300.0 - 0.2 <= math.hypot(xc - xt, yc - yt) <= 1500.0 + 0.2
            assert w.clearance_mm(xt, yt) >= 349 and w.clearance_mm(xc, yc) >= 349
            polygon = [tuple(wall["from"]) for wall in d["walls"]]
            assert worlds.inside(polygon, xt, yt) and worlds.inside(polygon, xc, yc)
    assert worlds.random_scene(1)[0] != worlds.random_scene(2)[0]


def test_panels_never_end_in_a_piece_the_world_file_cannot_hold():
    # the same draws over a length 0.03 mm longer than a whole number of pieces leave a last
    # piece of 0.03 mm, which the file's 0.1 mm would make 0 (a world refuses a panel of length 0):
    # it is left out, the pieces before it are the same, and the room stays loadable
    from omnihoming.fw import Noise
    for seed in range(20):
        first = worlds.panels(Noise(seed), 3000.0)
        length = _unrounded_prefix(seed, len(first) - 1) + 0.03
        got = worlds.panels(Noise(seed), length)
        assert got == first[:-1]
        world.World.from_dict({"walls": [{"from": [0, 0], "to": [length, 0], "panels": got}]})


def _unrounded_prefix(seed, k):
    """The exact length of the first k pieces panels draws from Noise(seed) (two draws a piece)."""
    from omnihoming.fw import Noise
    rng = Noise(seed)
    total = 0.0
    for _ in range(k):
        total += worlds.uniform(rng, 250.0, 1400.0)
        worlds.uniform(rng, 0.12, 0.92)
    return total
