"""An echoes' own pose under a metre from the place that nothing but the echoes names
(``rotation._near_readings``): fewer than three feature pairs at it, its edges lining up under four
times as often as chance and the line sensors reading it half alike — the room's outline turned
by a quarter or a half, not the place."""

import numpy as np
import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, error_and_sigma
from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve

OFF = DEFAULT.replace(echo_near_readings_mm=0.0)


@pytest.mark.slow
@pytest.mark.parametrize("room, k, kind, rooms, twin", [
    # Room 1052000 pair 2 and its twin (light, evaluation rooms; a wider check after the verdict
    # on rooms 980000 onwards): a quarter turn on no feature pair, 402 mm said, 1,721 mm off with
    # σ_v 6.6 mm; edges 2.3 × chance, light 0.74 and 0.753 at it, the features' evidence at it
    # (4.9) below their fit of another rotation (5.2 and 6.1).
    (1052000, 2, "light", "evaluation", False),
    (1052000, 2, "light", "evaluation", True),
    # Room 1069013 pair 3 (sparse, everything at once; the same check): φ 153° off on 2.0 pairs,
    # 400 mm said, 1,273 mm off with σ_v 50 mm; edges 3.7 × chance, light 0.57, the features
    # fitting another rotation (3.7 against 6.0 at it).
    (1069013, 3, "all", "sparse", False),
    # Fresh development rooms 1075000 and 1085000 onwards: 1079007 pair 2 (sparse, everything at
    # once: the right turn on no pair, the place 1.7 m off, 432 mm said, σ_v 107 mm; edges
    # 2.9 ×, light 0.757, the features fitting another rotation) and 1088006 pair 0 (everything
    # at once: a quarter turn on no pair, 706 mm said, 860 mm off with σ_v 8 mm; edges 2.4 ×,
    # light 0.78 as right answers read, the features' evidence at it 3.3 against 5.1 elsewhere).
    (1079007, 2, "all", "sparse", False),
    (1088006, 0, "all", "evaluation", False),
])
def test_an_echoes_pose_near_the_place_nothing_else_names_is_refused(room, k, kind, rooms, twin):
    got = changed.room_changed_pairs(room, [k], kind, rooms, unchanged=twin)[0]
    sp = got[1] if twin else got
    before = solve(sp.target, sp.current, "robust", cfg=OFF)
    assert before.answerable and before.rotation.echo is not None
    assert confident_wrong(*error_and_sigma(before, sp))
    assert before.l_mm < max(DEFAULT.echo_near_readings_mm, DEFAULT.echo_near_outvoted_mm)
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "nothing else names that pose" in sol.reason
    ev = before.rotation.evidence
    if ev["echo_evidence"] >= ev["echo_best_other_evidence"]:  # (1069013/3: not outvoted)
        assert sol.rotation.evidence["echo_near_readings_light"] < DEFAULT.echo_near_readings_light


@pytest.mark.slow
@pytest.mark.parametrize("room, k", [
    # Rooms 939009 pair 3 and 1089002 pair 0, changed (sparse, everything at once; development
    # rooms 935000 and 1085000 onwards): echoes' poses on no pair, 608 and 438 mm said, 4-5 mm
    # off, their edges 2.7 and 2.4 × chance, the features fitting another rotation (5.2 and 5.5
    # against 7.3 and 10.4 at them) — but the line sensors read them alike to 0.86 and 0.80.
    (939009, 3), (1089002, 0),
])
def test_a_right_near_echoes_pose_the_light_names_stands(room, k):
    sp = changed.room_changed_pairs(room, [k], "all", "sparse")[0]
    on, off = solve(sp.target, sp.current, "robust"), solve(sp.target, sp.current, "robust", cfg=OFF)
    assert on.answerable and off.answerable and on.rotation.echo is not None
    assert on.l_mm == off.l_mm and on.alpha_deg == off.alpha_deg
    err, sig = error_and_sigma(on, sp)
    assert err < 20.0 and not confident_wrong(err, sig)
    assert on.l_mm < DEFAULT.echo_near_readings_mm
    assert on.rotation.evidence["echo_near_readings_light"] >= DEFAULT.echo_near_readings_light


def _rot(pairs=0.0, d=(400.0, 0.0), edges=0.1, chance=0.04, mine=6.0, other=3.0):
    """A fixed echoes' own pose (``_echo_pose``'s figures) on ``pairs`` feature pairs at C − T
    ``d``, its edges ``edges`` where chance gives ``chance``, the features' evidence at it
    ``mine`` and at their best other rotation ``other``."""
    return rotation.Rotation(phi_deg=10.0, sigma_deg=0.5, fixed=True, support=pairs,
                             evidence={"echo_evidence": mine, "echo_feature_pairs": pairs,
                                       "echo_edges_agreement": edges, "echo_edges_chance": chance,
                                       "echo_best_other_evidence": other},
                             echo=rotation.echofit.EchoFit(10.0, np.asarray(d), np.eye(3), 0.8),
                             translation_mm=np.asarray(d))


def test_what_the_check_asks():
    # The features' evidence at it below another rotation's: refused, scans or not, out to
    # echo_near_outvoted_mm, its edges under echo_near_outvoted_edges x chance (the verdict on
    # rooms 1090000 onwards: 1091001/2, a quarter turn on no pair 508 mm said, 1,739 mm off with
    # sigma_v 65 mm, its edges 0.1765 where chance gives 0.0406, 4.35 x, outvoted 5.8 against
    # 7.3 — over the light's arm's bar of 4, under this one); enough pairs, edges lined up
    # echo_near_outvoted_edges x chance (go's right answers narrowly outvoted: 12.2 and 14.0 x),
    # a prior turn, off, or farther: it stands.
    some = object()
    assert not rotation._near_readings(_rot(mine=3.0, other=5.0), DEFAULT, None, None).fixed
    far = (DEFAULT.echo_near_outvoted_mm - 1.0, 0.0)
    assert not rotation._near_readings(_rot(mine=3.0, other=5.0, d=far), DEFAULT, None, None).fixed
    lined_up = _rot(mine=5.8, other=7.3, edges=0.1765, chance=0.0406)
    assert not rotation._near_readings(lined_up, DEFAULT, some, some).fixed
    assert rotation._near_readings(_rot(mine=3.0, other=5.0, d=(DEFAULT.echo_near_outvoted_mm, 0.0)),
                                   DEFAULT, None, None).fixed
    for kept in (_rot(mine=3.0, other=5.0, pairs=DEFAULT.echo_near_pairs),
                 _rot(mine=3.0, other=5.0, edges=DEFAULT.echo_near_outvoted_edges * 0.04)):
        assert rotation._near_readings(kept, DEFAULT, some, some).fixed
    assert rotation._near_readings(_rot(mine=3.0, other=5.0), DEFAULT, some, some, prior=(10.0, 1.0)).fixed
    assert rotation._near_readings(_rot(mine=3.0, other=5.0), OFF, some, some).fixed
    # Not outvoted, the light is asked: without scans to read it from, or where the features fit
    # no other rotation at all (``other`` 0), it stands
    assert rotation._near_readings(_rot(), DEFAULT, None, None).fixed
    assert rotation._near_readings(_rot(other=0.0), DEFAULT, some, some).fixed
    # nor where its edges line up echo_near_readings_edges times as often as chance (the light is
    # not read: ``some`` is no scan)
    assert rotation._near_readings(_rot(edges=DEFAULT.echo_near_readings_edges * 0.04), DEFAULT,
                                   some, some).fixed



NO_CONTRARY = DEFAULT.replace(echo_near_contrary_edges=0.0)


@pytest.mark.slow
@pytest.mark.parametrize("room, k, kind, twin", [
    # The twin of room 1091001 pair 2 (furniture, an evaluation room; the verdict on rooms
    # 1090000 onwards): an echoes' quarter turn on no pair, 510 mm said, 1,740 mm off with σ_v
    # 60 mm, not outvoted (6.0 against 4.6), its edges 4.57 × chance — over the light's arm's
    # bar of 4 —, the line sensors reading it -0.39.
    (1091001, 2, "furniture", True),
    # Room 1283013 pair 3 (everything changed, an evaluation room; fresh rooms 1280000 onwards):
    # a features' half turn on 3.5 pairs with the echoes' reading, 311 mm said, 1,102 mm off
    # with σ_v 80 mm, its edges 2.97 × chance, the line sensors reading it -0.62.
    (1283013, 3, "all", False),
])
def test_a_near_pose_the_light_reads_contrary_is_refused(room, k, kind, twin):
    got = changed.room_changed_pairs(room, [k], kind, "evaluation", unchanged=twin)[0]
    sp = got[1] if twin else got
    before = solve(sp.target, sp.current, "robust", cfg=NO_CONTRARY)
    assert before.answerable and before.l_mm < DEFAULT.echo_near_contrary_mm
    assert confident_wrong(*error_and_sigma(before, sp))
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "read it contrary" in sol.reason
    assert sol.rotation.evidence["near_contrary_light"] < DEFAULT.echo_near_contrary_light


def _near(monkeypatch, light, edges, chance=0.04, pairs=2.0, d=(400.0, 0.0), cfg=DEFAULT, echoes=True,
          check="_near_contrary", prior=None):
    """``_near_contrary`` (or the ``check`` named) on a fixed pose whose light reads ``light`` and
    edges ``edges`` where chance gives ``chance`` (an echoes' own pose on ``pairs`` pairs, or a
    features' pose)."""
    monkeypatch.setattr(rotation, "light_at", lambda *a: light)
    monkeypatch.setattr(rotation, "_edge_check", lambda *a: np.array([edges]))
    monkeypatch.setattr(rotation, "_edge_chance", lambda *a: chance)
    rot = _rot(pairs=pairs, d=d) if echoes else rotation.Rotation(
        phi_deg=10.0, sigma_deg=0.5, fixed=True, support=pairs, translation_mm=np.asarray(d))
    some = type("Scans", (), {"tgt": None, "cur": None})()
    return getattr(rotation, check)(some, rot, cfg, some, some, prior).fixed


def test_the_contrary_check_asks_the_light_and_the_edges(monkeypatch):
    # light -0.39 with edges 4.57 x chance (1091001/2's twin), or -0.62 with 2.97 x on a
    # features' pose of 3.5 pairs (1283013/3): refused; light 0.08 (1174013/1, a right answer
    # on 2.7 pairs at 658 mm, edges 11.1 x), edges at the bar, rot_decisive_pairs pairs,
    # echo_near_contrary_mm away, or off: it stands
    assert not _near(monkeypatch, -0.39, 4.57 * 0.04)
    assert not _near(monkeypatch, -0.62, 2.97 * 0.04, pairs=3.5, echoes=False)
    assert _near(monkeypatch, 0.08, 4.57 * 0.04)
    assert _near(monkeypatch, -0.39, DEFAULT.echo_near_contrary_edges * 0.04)
    assert _near(monkeypatch, -0.62, 0.1, pairs=DEFAULT.rot_decisive_pairs, echoes=False)
    assert _near(monkeypatch, -0.39, 0.1, d=(DEFAULT.echo_near_contrary_mm, 0.0))
    assert _near(monkeypatch, -0.39, 0.1, cfg=NO_CONTRARY)


NO_FAR_CONTRARY = DEFAULT.replace(echo_far_contrary_light=-1.0)


@pytest.mark.slow
def test_a_far_pose_the_light_reads_plainly_contrary_is_refused():
    # The twin of room 1290003 pair 0 (people, nothing changed, an evaluation room; the wider
    # check after the verdict on rooms 1200000 onwards): the echoes followed from a features'
    # pose of 3.0 pairs 12° off to the right turn, 835 mm said, 525 mm off with σ_v 5 mm, the
    # line sensors reading it -0.86 (the truth 0.71), its edges 1.4 × chance.
    sp = changed.room_changed_pairs(1290003, [0], "people", "evaluation", unchanged=True)[0][1]
    before = solve(sp.target, sp.current, "robust", cfg=NO_FAR_CONTRARY)
    assert before.answerable and before.l_mm >= DEFAULT.echo_near_contrary_mm
    assert confident_wrong(*error_and_sigma(before, sp))
    sol = solve(sp.target, sp.current, "robust")
    assert not sol.answerable and "plainly contrary" in sol.reason
    assert sol.rotation.evidence["far_contrary_light"] < DEFAULT.echo_far_contrary_light


def _far(monkeypatch, light, edges, pairs=3.0, d=(0.0, 835.0), **kw):
    """``_far_contrary`` on a fixed pose as ``_near`` builds it."""
    return _near(monkeypatch, light, edges, pairs=pairs, d=d, check="_far_contrary", **kw)


def test_the_far_contrary_check_asks_the_light_and_the_edges(monkeypatch):
    # light -0.86 with edges 1.4 x chance (1290003/0's twin, a features' pose of 3.0 pairs the
    # echoes followed) or -0.62 (1283013/3's reading, had it said 700 mm or more): refused; the
    # lowest right answers beyond 700 mm read -0.24 and -0.22 (1089011/3, 1159014/0): they
    # stand, as do edges at the bar, rot_decisive_pairs pairs, a pose under echo_near_contrary_mm
    # (``_near_contrary``'s), a prior turn, and the check off
    assert not _far(monkeypatch, -0.86, 1.4 * 0.04, echoes=False)
    assert not _far(monkeypatch, -0.62, 2.97 * 0.04)
    assert _far(monkeypatch, -0.24, 1.4 * 0.04)
    assert _far(monkeypatch, -0.86, DEFAULT.echo_near_contrary_edges * 0.04)
    assert _far(monkeypatch, -0.86, 0.1, pairs=DEFAULT.rot_decisive_pairs, echoes=False)
    assert _far(monkeypatch, -0.86, 0.1, d=(DEFAULT.echo_near_contrary_mm - 1.0, 0.0))
    assert _far(monkeypatch, -0.86, 0.1, cfg=NO_FAR_CONTRARY)
    assert _far(monkeypatch, -0.86, 0.1, prior=(10.0, 1.0))
