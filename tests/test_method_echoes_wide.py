"""Where the echoes' search would refuse: a wider search of translations
(``rotation._wide_translations``, ``echofit.screened``, ``echo_wide_phis``, ``echo_wide_step_mm``,
``echo_wide_reach_mm``, ``echo_wide_fits``), and two checks that yield to the echoes' net share and
the light together (``echo_joint_bare_net``: the edges' floor of ``rotation._joint_pick`` where the
net share alone is that of a clear pose; ``echo_joint_support``: the check that the features
support the echoes' pose).

Each case is a development room (rooms 865000 and 870000 onwards, where the rules were chosen);
"before" is the rule switched off, every figure from main at 17c1b38 with the rules
(docs/ROTATION.md "A wider search where the echoes would refuse")."""

import numpy as np
import pytest

from test_method_echoes_search import _scan_pair

from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method import echofit
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve


def _refused_then_answered(sp, off, why, within_deg):
    """Refused with ``off`` (the config's change) for ``why``; answered with the defaults from an
    echoes' pose within 40 mm and 2σ_v of the truth, φ within ``within_deg``: → the solve."""
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(**off))
    assert not before.answerable and why in before.reason
    sol = solve(sp.target, sp.current, "robust")
    assert sol.answerable and sol.rotation.echo is not None
    err, sig = error_and_sigma(sol, sp)
    assert err < 40.0 and err <= 2.0 * sig
    assert abs(wrap180(sol.rotation.phi_deg - sp.truth_rotation_deg)) < within_deg
    return sol


def test_screened_weighs_a_pose_as_the_fits_first_stage():
    # Two clouds of the same square room's walls: at the true pose every current point pairs
    # with a residual of 0 (biweight 1 each); 2 m off most points fall beyond the reach.
    side = np.linspace(-1500.0, 1500.0, 31)
    pts = np.concatenate([np.stack([side, np.full(31, 1500.0)], 1), np.stack([side, np.full(31, -1500.0)], 1),
                          np.stack([np.full(31, 1500.0), side], 1), np.stack([np.full(31, -1500.0), side], 1)])
    nrm = np.concatenate([np.tile([0.0, 1.0], (62, 1)), np.tile([1.0, 0.0], (62, 1))])
    tc = echofit.Cloud(pts, nrm, (pts * pts).sum(axis=1))
    cc = echofit.Cloud(pts - [300.0, 0.0], nrm, ((pts - [300.0, 0.0]) ** 2).sum(axis=1))
    got = echofit.screened(tc, cc, 0.0, [[300.0, 0.0], [2300.0, 2000.0]])
    assert got[0] == pytest.approx(len(pts))
    assert got[1] < 0.5 * len(pts)


@pytest.mark.slow  # renders and solves a development room's pair: 2-4 s
def test_the_truths_translation_found_by_the_wide_search_at_the_features_turn():
    # Room 872009 pair 0 (light): the features' best-supported fit is at the true turn (4.9° off,
    # 5.6 pairs) but puts the robot 1.8 m off, and the echoes fitted from there and from the
    # registration's poses stay elsewhere (at best 39 %, no fit within 40° of the truth). Laid
    # from the grid at the features' turn the echoes reach the truth's basin, laying 66 % with
    # the light 0.95: before refused ("lay at best"), now 14.8 mm off with σ_v 8.1 mm.
    sp = _scan_pair(872009, 0, "light", "evaluation")
    sol = _refused_then_answered(sp, {"echo_wide_phis": 0}, "lay at best", 5.0)
    assert sol.rotation.evidence["echo_wide_starts"] > 0


@pytest.mark.slow  # renders and solves a development room's pair: 2-4 s
def test_a_sparse_rooms_pose_clear_by_its_net_share_needs_no_edges():
    # Room 874012 pair 3 (sparse, everything changed): the echoes lay 79 % at the truth's turn
    # and read almost none through the target's walls, the light 0.85; no feature pair and no
    # edge at it (plain walls; chance 2 %), so the edges' floor stopped the net share and the
    # light from naming it and the features' check refused it. Before refused ("not one the
    # features confirm"), now 6.0 mm off with σ_v 8.7 mm.
    sp = _scan_pair(874012, 3, "all", "sparse")
    sol = _refused_then_answered(sp, {"echo_joint_bare_net": 0.0}, "not one the features confirm", 5.0)
    assert sol.rotation.evidence["echo_joint_names"] is True
    assert sol.rotation.evidence["echo_joint_edges"] < DEFAULT.echo_floor_edges * sol.rotation.evidence["echo_edges_chance"]


@pytest.mark.slow  # renders and solves a development room's pair: 2-4 s
def test_the_features_check_yields_where_net_share_and_light_name_the_pose():
    # Room 869009 pair 3 (sparse, everything changed): the features' pose of 2.9 pairs (233.5°)
    # is refuted by the echoes, which the net share and the light name at the truth's turn
    # (its score 0.74 against 0.45 at best elsewhere); before refused, now 2.2 mm off with σ_v
    # 7.9 mm.
    sp = _scan_pair(869009, 3, "all", "sparse")
    sol = _refused_then_answered(sp, {"echo_joint_support": False}, "", 5.0)
    assert sol.rotation.evidence["echo_joint_names"] is True
