"""The echoes' pairing (``echofit._pairing``) finds what a search over every point by its definition
finds: for each point, the target point at the least distance (the first of equals) and that
distance — on sparse rooms' clouds at poses near and far from the truth, and on exact ties."""

import math

import numpy as np

from omnihoming.evaluation import changed
from omnihoming.method import echofit
from omnihoming.method.config import DEFAULT


def _by_definition(points, x):
    """The nearest target point of each row of ``x`` and its distance: math.hypot over every
    point, the first of equal distances (Python's min keeps the first)."""
    js, ds = [], []
    for xi in x.tolist():
        dist = [math.hypot(xi[0] - p[0], xi[1] - p[1]) for p in points.tolist()]
        j = min(range(len(dist)), key=dist.__getitem__)
        js.append(j)
        ds.append(dist[j])
    return np.array(js), np.array(ds)


def _moved(points, phi, d):
    c, s = math.cos(phi), math.sin(phi)
    return np.stack([c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]], 1) + d


def test_pairing_is_the_nearest_point_on_sparse_rooms():
    s = changed.named_set("sparse all")
    pairs = changed.changed_scene_pairs("unchanged", 2, s.seed, s.rooms)
    rng = np.random.default_rng(7)
    checked = ties = 0
    for sp in pairs:
        tc, cc = echofit.cloud(sp.target, DEFAULT), echofit.cloud(sp.current, DEFAULT)
        assert tc is not None and cc is not None
        truth = math.radians(sp.truth_rotation_deg)
        # at the true turn (the points near their partners) and at random poses (far from them)
        for phi, d in [(truth, np.zeros(2))] + [(rng.uniform(0, 2 * math.pi), rng.normal(0, 800, 2))
                                                for _ in range(3)]:
            x = _moved(cc.points, phi, d)
            j, dist = echofit._pairing(tc, x)
            j0, d0 = _by_definition(tc.points, x)
            np.testing.assert_array_equal(j, j0)
            np.testing.assert_allclose(dist, d0, rtol=1e-9, atol=1e-6)
            # a cloud can hold one point twice (two readings placed on one spot): the rows whose
            # nearest is such a point test the first-of-equals rule on real data
            dup = (tc.points[j0][:, None, :] == tc.points[None, :, :]).all(axis=2).sum(axis=1) > 1
            ties += int(dup.sum())
            checked += len(x)
    assert checked > 1000 and ties > 0


def test_pairing_keeps_the_first_of_equal_points():
    # target points 1 and 3 are the same point: a search over every point keeps index 1
    pts = np.array([[1000.0, 0.0], [0.0, 1000.0], [-1000.0, 0.0], [0.0, 1000.0]])
    tc = echofit.Cloud(pts, np.tile([1.0, 0.0], (4, 1)), (pts * pts).sum(axis=1))
    x = np.array([[10.0, 990.0], [-900.0, 20.0], [0.0, 0.0]])
    j, dist = echofit._pairing(tc, x)
    assert j.tolist() == [1, 2, 0]  # the origin is 1000 mm from all four: the first
    np.testing.assert_allclose(dist, [math.hypot(10.0, 10.0), math.hypot(100.0, 20.0), 1000.0],
                               rtol=1e-12)
