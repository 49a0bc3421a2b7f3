"""A scene whose strongest vote peaks already tell (``rotation._decisive``) is answered from their
fits alone — no weaker peaks' fits, refining round or range profiles' check — and gives the answer
the whole estimate gives; a scene that does not tell goes the whole way, bit for bit as without the
shortcut."""

import dataclasses

import numpy as np
import pytest

from omnihoming.evaluation import changed, scenes
from omnihoming.method import ranges, rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import wrap180
from omnihoming.method.solve import as_arrays

#: The features' estimate with its shortcut, and the whole of it: the shortcut off. (The echoes'
#: refinement of a pose of echo_refine_pairs or more, which runs below rot_decisive_pairs only,
#: and their check of a pose of more, below echo_check_pairs, are off in both: stages after the
#: features' estimate, not part of what is compared.)
# (echo_near_share and echo_near_contrary_edges off: their checks skip poses of rot_decisive_pairs
# or more, which WHOLE sets to 0)
SHORT = dataclasses.replace(DEFAULT, echo_refine_all=False, echo_near_share=0.0,
                            echo_check_pairs=0.0, echo_near_contrary_edges=0.0)
WHOLE = dataclasses.replace(SHORT, rot_decisive_pairs=0.0)


def _estimate(sp, cfg, monkeypatch=None, calls=None):
    if monkeypatch is not None:
        real = ranges.register

        def counted(*a, **k):
            calls.append(k.get("near_deg"))
            return real(*a, **k)

        monkeypatch.setattr(ranges, "register", counted)
    try:
        return rotation.estimate(as_arrays(sp.target), as_arrays(sp.current), cfg, sp.target,
                                 sp.current)
    finally:
        if monkeypatch is not None:
            monkeypatch.setattr(ranges, "register", real)


@pytest.fixture(scope="module")
def turned_default_world():
    # the default world's experiment (67 cm at 244°), the robot turned by 90° between the scans
    sp = scenes.default_world_pair(noise_seed=1)
    pose = (sp.current.meta["pose"]["x_mm"], sp.current.meta["pose"]["y_mm"])
    cur = scenes.scan_at(sp.world, pose, sp.current.meta["noise_seed"], heading_deg=90.0)
    return scenes.ScenePair(sp.target, cur, sp.truth_l_mm, sp.truth_alpha_deg, 0, None, 90.0)


def test_a_scene_the_strongest_peaks_decide_skips_the_rest_and_keeps_the_answer(
        turned_default_world, monkeypatch):
    sp = turned_default_world
    calls = []
    short = _estimate(sp, DEFAULT, monkeypatch, calls)
    assert calls == []  # no registration of the range profiles, not even the check near φ
    whole_calls = []
    whole = _estimate(sp, WHOLE, monkeypatch, whole_calls)
    assert whole_calls == [(whole.phi_deg, DEFAULT.rot_distinct_deg)]  # the check the shortcut skips
    assert short.fixed and whole.fixed
    assert short.support >= DEFAULT.rot_decisive_pairs
    # the same pose to well within the fit's own σ (the final fit starts elsewhere, same fixed point)
    assert abs(wrap180(short.phi_deg - whole.phi_deg)) < 1e-3 < short.sigma_deg
    assert abs(short.sigma_deg - whole.sigma_deg) < 1e-3 * whole.sigma_deg
    np.testing.assert_allclose(short.translation_mm, whole.translation_mm, atol=0.05)
    assert [a.tolist() for a in short.pairs] == [a.tolist() for a in whole.pairs]
    assert abs(wrap180(short.phi_deg - 90.0)) < 0.2


def test_a_lead_below_the_decisive_margin_goes_the_whole_way(turned_default_world):
    sp = turned_default_world
    demanding = dataclasses.replace(DEFAULT, rot_decisive_margin=1e6)
    a, b = _estimate(sp, demanding), _estimate(sp, WHOLE)
    assert (a.phi_deg, a.sigma_deg, a.support, a.alternative_deg) == (
        b.phi_deg, b.sigma_deg, b.support, b.alternative_deg)


@pytest.mark.slow  # estimates a set's scene pairs: 2-3 s
def test_scenes_that_do_not_decide_give_the_whole_estimates_answer_bit_for_bit():
    # sparse rooms (few features, the echoes consulted): the shortcut's first fits are reused and
    # nothing else changes
    s = changed.named_set("sparse all")
    pairs = changed.changed_scene_pairs("unchanged", 3, s.seed, s.rooms)
    for sp in pairs:
        a, b = _estimate(sp, SHORT), _estimate(sp, WHOLE)
        assert b.support < DEFAULT.rot_decisive_pairs or not b.fixed  # none of them decides
        assert (a.fixed, a.phi_deg, a.sigma_deg, a.support, a.alternative_deg, a.reason) == (
            b.fixed, b.phi_deg, b.sigma_deg, b.support, b.alternative_deg, b.reason)
        assert a.evidence == b.evidence


#: The shortcut tried on the whole vote only, its screening fits to rot_screen_tol_rad: the
#: estimate as it was before the coarse vote (``rotation._Votes.coarse``).
NO_COARSE = dataclasses.replace(DEFAULT, rot_vote_coarse_stride=1,
                                rot_decisive_screen_tol_rad=DEFAULT.rot_screen_tol_rad)


def test_the_shortcut_on_the_coarse_vote_gives_the_whole_votes_answer(turned_default_world):
    sp = turned_default_world
    coarse, whole = _estimate(sp, DEFAULT), _estimate(sp, NO_COARSE)
    assert coarse.fixed and whole.fixed and coarse.support >= DEFAULT.rot_decisive_pairs
    # the screening fits stop earlier, so the final fit starts elsewhere: the same fixed point
    # within the settling tolerance (1e-5 rad = 0.0006°), far inside the fit's own σ
    assert abs(wrap180(coarse.phi_deg - whole.phi_deg)) < 2e-3 < coarse.sigma_deg
    np.testing.assert_allclose(coarse.translation_mm, whole.translation_mm, atol=0.1)
    assert [a.tolist() for a in coarse.pairs] == [a.tolist() for a in whole.pairs]


@pytest.mark.slow  # estimates a set's scene pairs: 2-3 s
def test_scenes_the_coarse_vote_does_not_decide_are_estimated_as_without_it():
    # sparse rooms: the shortcut fails on the coarse vote, and again on the whole one; the
    # estimate from there is the one without the coarse vote, bit for bit
    s = changed.named_set("sparse all")
    for sp in changed.changed_scene_pairs("unchanged", 3, s.seed, s.rooms):
        a, b = _estimate(sp, DEFAULT), _estimate(sp, NO_COARSE)
        assert (a.fixed, a.phi_deg, a.sigma_deg, a.support, a.alternative_deg, a.reason) == (
            b.fixed, b.phi_deg, b.sigma_deg, b.support, b.alternative_deg, b.reason)
        assert a.evidence == b.evidence


@pytest.mark.slow  # estimates a set's scene pairs: 2-3 s
def test_a_coarse_attempt_that_cannot_answer_fits_nothing(monkeypatch):
    # sparse rooms: no strong peak of the coarse vote has rot_decisive_pairs voters (a fit's
    # support is a sum of biweights ≤ 1 over its voters, so none could reach the bar), so the
    # coarse attempt fits nothing: every screening fit is the whole vote's (rot_screen_tol_rad)
    s = changed.named_set("sparse all")
    tols = []
    real = rotation._first_fits

    def counted(sc, hyps, cfg, tol=None):
        tols.append(tol)
        return real(sc, hyps, cfg, tol)

    monkeypatch.setattr(rotation, "_first_fits", counted)
    for sp in changed.changed_scene_pairs("unchanged", 3, s.seed, s.rooms):
        votes = rotation._Votes.count(as_arrays(sp.target), as_arrays(sp.current), DEFAULT,
                                      whole=False)
        votes.coarse()
        strong = rotation._strong(rotation._strong_first(votes, DEFAULT), DEFAULT)
        assert strong and all(2 <= len(p.voters[0]) < DEFAULT.rot_decisive_pairs for p in strong)
        del tols[:]
        a, b = _estimate(sp, DEFAULT), _estimate(sp, NO_COARSE)
        assert DEFAULT.rot_decisive_screen_tol_rad not in tols
        assert a.support == b.support and a.phi_deg == b.phi_deg


def _garbage(fn):
    """The objects that only the cyclic garbage collector frees after ``fn()`` (reference cycles)."""
    import gc

    gc.collect()
    was = gc.isenabled()
    gc.disable()
    gc.set_debug(gc.DEBUG_SAVEALL)
    try:
        fn()
        gc.collect()
        return list(gc.garbage)
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        if was:
            gc.enable()


def test_an_estimate_leaves_no_reference_cycle(turned_default_world):
    # A peak's group once held the peak itself, and the vote with its buffers (some 300 kB on the
    # bench's timing pair, 32 objects): every estimate left them for the garbage collector, so the
    # heap grew by that much an estimate until a collection freed it and the allocator gave the
    # pages back (about 60 fresh pages an estimate). A decided scene, and a sparse one that goes
    # the whole way (the echoes' fits, the registration).
    sp = turned_default_world
    assert _garbage(lambda: _estimate(sp, DEFAULT)) == []
    s = changed.named_set("sparse all")
    sparse = changed.changed_scene_pairs("unchanged", 1, s.seed, s.rooms)[0]
    assert _garbage(lambda: _estimate(sparse, DEFAULT)) == []
