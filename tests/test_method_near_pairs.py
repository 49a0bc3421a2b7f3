"""An echoes' own pose that says the robot is almost home on a pair or two (``rotation._near_pairs``):
refused unless the line sensors read the surfaces there alike. In a room laid out alike half a
turn about its middle the echoes lay the place's reflection, turned by half a turn, as well as
the place; ``go`` drove on such answers."""

import math

import numpy as np
import pytest

from omnihoming.evaluation.changes import changed_world
from omnihoming.evaluation.evaluate import confident_wrong, position_sigma_mm
from omnihoming.evaluation.scenes import scan_at
from omnihoming.evaluation.worlds import random_scene
from omnihoming.fw import world as world_mod
from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import solve

OFF = DEFAULT.replace(echo_near_pairs=0.0)


@pytest.fixture(scope="module")
def room():
    """Sparse room 297015 (a world of go's changed trials, ``tools/go_trials.py --world-seed
    297010``): a 5.7 × 4.0 m rectangle whose two boxes stand at about each other's reflection
    through its middle (≈ (74, 60) mm), its place (267, −874) recorded before one side's light
    changed (×1.23). Its place's reflection is about (−119, 995). → (the place, the home world,
    the changed one)."""
    d, pairs = random_scene(297015, n_pairs=1, rooms="sparse")
    place = pairs[0][0]
    d["places"] = {"target": list(place)}
    changed, _ = changed_world(d, "light", 297015, keep_clear=[place])
    return place, world_mod.World.from_dict(d), world_mod.World.from_dict(changed)


def _error(sol, place, pose):
    """(the answer's position error, its σ_v), mm, against the true C − T (the place's heading 0)."""
    a = math.radians(sol.alpha_deg or 0.0)
    err = math.hypot(sol.l_mm * math.cos(a) - (pose[0] - place[0]),
                     sol.l_mm * math.sin(a) - (pose[1] - place[1]))
    u = sol.uncertainty
    return err, position_sigma_mm(sol.l_mm, u["l_sigma_mm"], u["alpha_sigma_deg"])


@pytest.mark.parametrize("pose, heading, seeds", [((-141, 1020), 80.4, (1, 2)), ((-192, 718), 132.03, (1, 2)),
                                                  ((-120, 990), 300.0, (3, 4))])
def test_the_half_turn_from_the_places_reflection_gives_no_answer(room, pose, heading, seeds):
    # The first two are where go's trials of that world (seed 811) drove on an answer, 1.9 and
    # 1.7 m from the place: answered 23 and 331 mm with σ_v 10 mm, φ 180° off — the echoes' own
    # pose, laying 0.81 and 0.76 of the echoes against the truth's 0.45 and 0.51, 1.9 and 0
    # feature pairs at it. The third keeps 2.6 pairs by chance. The line sensors read the three
    # alike to 0.47–0.54 (right near answers of go's trials on 2–3 pairs: 0.91–0.99).
    place, home, now = room
    t = scan_at(home, place, noise_seed=seeds[0])
    c = scan_at(now, pose, noise_seed=seeds[1], heading_deg=heading)
    before = solve(t, c, "robust", cfg=OFF)
    assert before.answerable and before.rotation.echo is not None
    err, sig = _error(before, place, pose)
    assert confident_wrong(err, sig) and err > 1000.0
    assert abs(wrap180(before.rotation_deg - heading)) > 170.0
    assert before.l_mm < DEFAULT.echo_near_edges_mm
    assert before.rotation.evidence["echo_feature_pairs"] < DEFAULT.echo_near_pairs
    sol = solve(t, c, "robust")
    assert not sol.answerable and "consistent feature pairs stand there" in sol.reason
    assert sol.rotation.evidence["echo_near_light"] < DEFAULT.echo_near_light


@pytest.mark.parametrize("offset, heading", [((40, 30), 30.0), ((-100, 50), 200.0), ((0, 200), 300.0)])
def test_near_the_place_itself_the_answer_stands(room, offset, heading):
    # The same room from 50–200 mm of the place: the features' pose, the echoes refining it
    # (4–6 pairs), 0–3 mm off; the check leaves it as it was.
    place, home, now = room
    pose = (place[0] + offset[0], place[1] + offset[1])
    t = scan_at(home, place, noise_seed=3)
    c = scan_at(now, pose, noise_seed=4, heading_deg=heading)
    on, off = solve(t, c, "robust"), solve(t, c, "robust", cfg=OFF)
    assert on.answerable and off.answerable
    assert on.l_mm == off.l_mm and on.alpha_deg == off.alpha_deg
    err, _sig = _error(on, place, pose)
    assert err < 20.0


def _rot(pairs=2.0, d=(30.0, 0.0)):
    """A fixed echoes' own pose (``_echo_pose``'s figures) on ``pairs`` feature pairs at C − T ``d``."""
    return rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=pairs,
                             evidence={"echo_evidence": 9.0, "echo_feature_pairs": pairs},
                             echo=rotation.echofit.EchoFit(10.0, np.asarray(d), np.eye(3), 0.8),
                             translation_mm=np.asarray(d))


def test_what_the_check_asks():
    # no scans to read the light from: refused; enough pairs, far, a prior turn, or off: kept
    assert not rotation._near_pairs(_rot(), DEFAULT, None, None).fixed
    assert rotation._near_pairs(_rot(pairs=DEFAULT.echo_near_pairs), DEFAULT, None, None).fixed
    assert rotation._near_pairs(_rot(d=(DEFAULT.echo_near_edges_mm, 0.0)), DEFAULT, None, None).fixed
    assert rotation._near_pairs(_rot(), DEFAULT, None, None, prior=(10.0, 1.0)).fixed
    assert rotation._near_pairs(_rot(), OFF, None, None).fixed
