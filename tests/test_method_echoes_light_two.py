"""The light between two poses the echoes lay alike (``echo_light_two_poses``): where the echoes'
best lays ``echo_min_inliers`` or more but a pose of another turn lays within ``echo_margin`` of it
and nothing else tells them apart, the pose the line sensors read as the target did, by the bars
of ``rotation._light_under_bar``, is taken, and what it reads through the target's surfaces does
not refuse it (docs/ROTATION.md "The light between two poses laid alike"); and an echoes' pose of
few pairs whose edges line up under ``echo_edge_chance`` times chance is kept where the light names
it (``echo_few_pairs_light``, ``rotation._light_names``)."""

import json
import math
from pathlib import Path

import pytest

from omnihoming.evaluation.changes import changed_world
from omnihoming.evaluation.evaluate import confident_wrong, errors_vs_truth, position_sigma_mm
from omnihoming.evaluation.scenes import scan_at
from omnihoming.evaluation.worlds import random_scene
from omnihoming.fw import world as world_mod
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve
from omnihoming.report import scan_truth
from omnihoming.scanfile import parse_scan

OFF = DEFAULT.replace(echo_light_two_poses=False)


@pytest.fixture(scope="module")
def room():
    """Sparse room 297087 (a world of go's changed trials, ``tools/go_misses.py capture
    --world-seed 297080`` with seed 1201: its eighth world), everything changed, the place its
    first target (about (−953, 73)). → (the place, the home world, the changed one)."""
    d, pairs = random_scene(297087, n_pairs=1, rooms="sparse")
    place = pairs[0][0]
    d["places"] = {"target": list(place)}
    changed, _ = changed_world(d, "all", 297087, keep_clear=[place])
    return place, world_mod.World.from_dict(d), world_mod.World.from_dict(changed)


@pytest.mark.slow  # renders a sparse room and solves four pairs twice: 4-8 s
@pytest.mark.parametrize("seeds", [(1, 2), (3, 4), (5, 6), (7, 8)])
def test_the_truth_laid_alike_with_its_half_turn_is_told_by_the_light(room, seeds):
    # The first scan of go's trial 50 (seed 1201) from 0.73 m, heading 25.37°: the echoes lay
    # 70.2 % at the truth and 70.5 % at its half turn, the line sensors read 0.99 at the truth and
    # 0.48 at the half turn, which reads 12 % less through the target's surfaces. Rendered again
    # (four noise seeds): with the rule off refused for the two rotations or the poses laid alike;
    # with it 3-9 mm off with σ_v 8-9 mm (main at 7436c46 with the rule).
    place, home, now = room
    pose, heading = (-1682.0, 35.0), 25.37
    t = scan_at(home, place, noise_seed=seeds[0])
    c = scan_at(now, pose, noise_seed=seeds[1], heading_deg=heading)
    before = solve(t, c, "robust", cfg=OFF)
    assert not before.answerable
    sol = solve(t, c, "robust")
    assert sol.answerable
    a = math.radians(sol.alpha_deg or 0.0)
    err = math.hypot(sol.l_mm * math.cos(a) - (pose[0] - place[0]),
                     sol.l_mm * math.sin(a) - (pose[1] - place[1]))
    u = sol.uncertainty
    sig = position_sigma_mm(sol.l_mm, u["l_sigma_mm"], u["alpha_sigma_deg"])
    assert err < 20.0 and not confident_wrong(err, sig)
    assert abs(wrap180(sol.rotation_deg - heading)) < 1.0
    ev = sol.rotation.evidence
    assert ev["echo_light_two_poses"] is True
    assert ev["echo_light"] >= DEFAULT.echo_light_under_best


def _go_scans():
    """The place's scan and the first scan of go's trial 52 with seed 1221 (world seeds 297100
    onwards; its world sparse 297107, everything changed), as the virtual board took them."""
    got = json.loads((Path(__file__).parent / "data" / "go_1221_trial52_first_scan.json").read_text())
    return parse_scan(got["target"], path="target"), parse_scan(got["current"], path="current")


@pytest.mark.slow  # solves one pair twice: 1-2 s
def test_an_echoes_pose_of_few_pairs_named_by_the_light_stands():
    # From 1.3 m the echoes lay 75 % at 47.1° (the truth 45.7°: the echoes' φ 1.4° off, C − T
    # 13 mm off), no pose of another turn within 29 %, 1.9 feature pairs at it; the edges read
    # within rot_edge_tol_deg line up 2.0 times as often as chance at the echoes' φ (12 times at
    # the truth's), under echo_edge_chance. The line sensors read 0.78 there. With the light's
    # word off refused ("too few to confirm it"); with it 13 mm off with σ_v 102 mm (main at
    # 7436c46 with the rule).
    t, c = _go_scans()
    truth_l, truth_alpha = scan_truth(t, c)
    before = solve(t, c, "robust", cfg=DEFAULT.replace(echo_few_pairs_light=False))
    assert not before.answerable and "too few to confirm it" in before.reason
    sol = solve(t, c, "robust")
    assert sol.answerable
    _dl, _da, err = errors_vs_truth(sol.l_mm, sol.alpha_deg, truth_l, truth_alpha)
    u = sol.uncertainty
    sig = position_sigma_mm(sol.l_mm, u["l_sigma_mm"], u["alpha_sigma_deg"])
    assert err < 30.0 and not confident_wrong(err, sig)
    ev = sol.rotation.evidence
    assert ev["echo_few_pairs_light"] >= DEFAULT.echo_light_under_best
    assert ev["echo_edges_agreement"] < DEFAULT.echo_edge_chance * ev["echo_edges_chance"]
