"""Where the echoes' search would refuse: the wider search at every turn, not only the echoes' and
the features' (``rotation._wide_turns``, ``echofit.screened_turns``, ``echo_wide_turns``,
``echo_wide_turn_step_deg``, ``echo_wide_turn_grid_mm``, ``echo_wide_turn_cell_mm``).

The rooms are those the rule was chosen on (1220000 onwards); "before" is the rule switched off,
every figure from main at bf94993 with the rule (docs/ROTATION.md "Every turn where the echoes
would refuse")."""

import numpy as np
import pytest

from test_method_echoes_search import _scan_pair
from test_method_echoes_wide import _refused_then_answered

from omnihoming.method import echofit, rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve


def _square_room(shift=(0.0, 0.0)):
    """A 3 m square room's walls as a cloud, 31 points a wall, seen from ``shift`` (mm)."""
    side = np.linspace(-1500.0, 1500.0, 31)
    pts = np.concatenate([np.stack([side, np.full(31, 1500.0)], 1), np.stack([side, np.full(31, -1500.0)], 1),
                          np.stack([np.full(31, 1500.0), side], 1), np.stack([np.full(31, -1500.0), side], 1)])
    pts = pts - np.asarray(shift, float)
    nrm = np.concatenate([np.tile([0.0, 1.0], (62, 1)), np.tile([1.0, 0.0], (62, 1))])
    return echofit.Cloud(pts, nrm, (pts * pts).sum(axis=1))


def test_screened_turns_weigh_as_screened_does_within_a_cell():
    # The raster pairs each point with the target point nearest its cell's middle: at the true
    # pose every point lies on a target point (a cell's middle at most 28 mm off it, a residual
    # along the normal at most 20 mm: biweight ≥ (1 − (20/400)²)² ≈ 0.995), so both weigh about
    # all 124 points; 2 m off both weigh under half; at other turns and places within 2 % of the
    # points (at main bf94993 they agree to 0.1 of a point's weight).
    tc, cc = _square_room(), _square_room((300.0, 0.0))
    ds = [[300.0, 0.0], [2300.0, 2000.0], [0.0, 0.0], [-400.0, 250.0]]
    turns = [0.0, 10.0, 35.0]
    fast = echofit.screened_turns(tc, cc, turns, ds, 40.0)
    exact = np.array([echofit.screened(tc, cc, phi, ds) for phi in turns])
    assert fast.shape == (3, 4)
    assert fast[0, 0] == pytest.approx(len(tc.points), rel=0.01)
    assert fast[0, 1] < 0.5 * len(tc.points) and exact[0, 1] < 0.5 * len(tc.points)
    assert np.abs(fast - exact).max() <= 0.02 * len(tc.points)


def test_the_turns_added_are_the_heaviest_apart_from_the_ones_searched():
    # The square room shifted 300 mm: every quarter turn lays the walls alike, so the heaviest
    # turns of the 10° grid are 0°, 90°, 180° and 270° (each exact); with 0° and 90° searched
    # already, the two added are the other two (a step or more from each searched turn).
    tc, cc = _square_room(), _square_room((300.0, 0.0))
    got = rotation._wide_turns(tc, cc, [0.0, 90.0], DEFAULT.replace(echo_wide_turns=2))
    assert sorted(got) == [180.0, 270.0]
    assert rotation._wide_turns(tc, cc, [0.0], DEFAULT.replace(echo_wide_turns=0)) == []


@pytest.mark.slow  # renders and solves a development room's pair: 3-6 s
def test_the_truths_turn_reached_only_by_the_search_of_every_turn():
    # Room 1224011 pair 0's twin (sparse): the registration's best turns are a half turn apart
    # (159.0° laying 50 %, 337.7° 35 %), the truth's (27.6°) 130° from both, and the features
    # match too few pairs. At the truth's turn, which only the search of every turn reaches, the
    # echoes lay 52 % against 50.5 % elsewhere, the net share and the light naming it (0.68
    # against 0.32). Before refused ("the next lines up more"), now 22.8 mm off with σ_v
    # 22.4 mm, φ 0.94° off.
    sp = _scan_pair(1224011, 0, "all", "sparse", twin=True)
    sol = _refused_then_answered(sp, {"echo_wide_turns": 0}, "the next lines up more", 2.0)
    assert sol.rotation.evidence["echo_wide_turns"] == DEFAULT.echo_wide_turns


@pytest.mark.slow  # renders and solves a development room's pair: 3-6 s
def test_the_other_turns_name_a_pose_of_their_own_not_one_refused_without_them():
    # Room 1224001 pair 2 (sparse, everything changed): refused without the other turns ("two
    # rotations"); with their fits weighed too the search's choice (30.2 mm off with σ_v
    # 49.0 mm, met with another runner-up) is no pose of theirs alone — the way
    # room 401007 pair 0's quarter turn came back 851 mm off with σ_v 15 mm —, so it stays
    # refused.
    sp = _scan_pair(1224001, 2, "all", "sparse")
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "two rotations" in sol.reason
