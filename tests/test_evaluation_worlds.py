"""Generated rooms (evaluation/worlds.py): deterministic varied worlds with place pairs in their
free space, the rooms the bench and the calibration scan."""

import math

from omnihoming.evaluation import worlds
from omnihoming.fw import world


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
