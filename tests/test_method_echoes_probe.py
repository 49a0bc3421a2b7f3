"""Two checks of an echoes' pose where the features are too few: fitted again from translations
slid away from it (``rotation._translation_probe``: a basin that lays as many of the echoes joins
σ), and the room's half turn read by the line sensors (``rotation._outline_light``: refused where
the half turn lays about as many echoes and reads alike clearly better)."""

from conftest import solved_off_and_on

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, error_and_sigma
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve


def _off_and_on(sp, **off):
    """The pair solved robust with the check off (``off``) and as it stands."""
    return solved_off_and_on(sp, DEFAULT.replace(**off))


def test_an_echoes_pose_short_of_a_basin_that_lays_more_says_so_in_its_sigma():
    # Room 904000 pair 0, changed (sparse, everything at once; the held-out verdict on rooms
    # 900000 onwards, where it was one of the two confident wrong answers): the echoes fix the
    # turn 0.6° off on no feature pair, 1,018 mm said, 440 mm off with σ_v 33 mm. The pose lays
    # 0.56 of the echoes, the truth 0.60; none of the range profiles' translations at that turn
    # starts in the truth's basin, but a fit started 400 mm across the translation ends 7 mm
    # from the truth laying 0.60. Its difference joins σ (σ_v 438 mm); the answer stays.
    sp = changed.room_changed_pairs(904000, [0], "all", "sparse")[0]
    (before, err0, sig0), (sol, err, sig) = _off_and_on(sp, echo_probe_mm=0.0)
    assert before.answerable and before.rotation.echo is not None and confident_wrong(err0, sig0)
    assert sol.answerable and not confident_wrong(err, sig) and err <= 2.0 * sig
    assert abs(err - err0) < 1.0  # the answer as it was: only its σ says more
    assert sol.rotation.evidence["echo_probe_mm"] > 400.0


def test_a_right_echoes_pose_no_slid_fit_ties_keeps_its_sigma():
    # Room 904000 pair 1, changed (the same verdict's): an echoes' pose on no pair 14 mm off with
    # σ_v 9 mm; no fit from a slid translation lays as many of the echoes at another place.
    sp = changed.room_changed_pairs(904000, [1], "all", "sparse")[0]
    on = solve(sp.target, sp.current, "robust")
    off = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_probe_mm=0.0))
    assert on.answerable and on.rotation.echo is not None
    assert "echo_probe_mm" not in on.rotation.evidence
    assert on.l_mm == off.l_mm and on.uncertainty["l_sigma_mm"] == off.uncertainty["l_sigma_mm"]


def test_an_echoes_half_turn_the_line_sensors_read_worse_is_refused():
    # Room 904007 pair 2's twin (sparse, nothing changed; the same verdict's other confident
    # wrong answer): the echoes' pose on 1.9 feature pairs is the room's half turn (φ 177.9°
    # off), 908 mm said, 2,199 mm off with σ_v 396 mm — it lays 0.56 of the echoes, the truth
    # 0.45, and lines up more edges (0.35 against 0.23). Half a turn away the range profiles'
    # translations, fitted, end at the truth (0.46 laid, 0.82 of the answer's share), where the
    # line sensors read alike to 0.95 against the answer's 0.83: refused.
    sp = changed.room_changed_pairs(904007, [2], "all", "sparse", unchanged=True)[0][1]
    (before, err0, sig0), (sol, _e, _s) = _off_and_on(sp, rot_outline_light=0.0)
    assert before.answerable and before.rotation.echo is not None and confident_wrong(err0, sig0)
    assert not sol.answerable and "the light names the half turn" in sol.reason
    ev = sol.rotation.evidence
    assert ev["outline_light_turned"] >= ev["outline_light"] + DEFAULT.rot_outline_light


def test_a_right_echoes_pose_whose_half_turn_reads_unlike_stands():
    # Room 884001 pair 0, changed (sparse, everything at once; rooms 880000 onwards, where the
    # check was measured): an echoes' pose on no pair, 6 mm off; its half turn lays enough of
    # the echoes to be asked, but the line sensors read it alike to -0.63 against the answer's
    # 1.00: it stands.
    sp = changed.room_changed_pairs(884001, [0], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust")
    err, sig = error_and_sigma(sol, sp)
    assert sol.answerable and not confident_wrong(err, sig)
    ev = sol.rotation.evidence
    assert ev["outline_light_turned"] < ev["outline_light"]


def test_an_echoes_pose_the_line_sensors_read_opposite_is_refused():
    # Room 889007 pair 2, changed (sparse, everything at once; rooms 885000 onwards, where it was
    # met): an echoes' pose on no feature pair a quarter turn from the truth (φ 90.2° off), 626 mm
    # said, 2,018 mm off with σ_v 8 mm — it lays 0.64 of the echoes, the truth 0.40, and no turn
    # of the room's outline the checks try starts at the truth's translation. The line sensors
    # read what it lays onto each other at -0.54 (the truth 0.62): refused.
    sp = changed.room_changed_pairs(889007, [2], "all", "sparse")[0]
    # (the near pose the light reads contrary off too, echo_near_contrary_edges: it refuses it
    # as well, after this check)
    (before, err0, sig0), (sol, _e, _s) = _off_and_on(sp, echo_light_floor=-1.0,
                                                      echo_near_contrary_edges=0.0)
    assert before.answerable and before.rotation.echo is not None and confident_wrong(err0, sig0)
    assert not sol.answerable and "against each other" in sol.reason
    assert sol.rotation.evidence["echo_light_at_answer"] < DEFAULT.echo_light_floor


def test_a_right_echoes_pose_the_line_sensors_read_near_nothing_stands():
    # Room 1029003 pair 3, changed (sparse, everything at once; rooms 1,025,000 onwards): an echoes' net
    # lead on 2 pairs, 15 mm off, whose light reads -0.08 — the lowest of 498 right echoes' own
    # poses on under 3 pairs on fourteen bases: it stands.
    sp = changed.room_changed_pairs(1029003, [3], "all", "sparse")[0]
    sol = solve(sp.target, sp.current, "robust")
    err, sig = error_and_sigma(sol, sp)
    assert sol.answerable and err < 50.0
    assert DEFAULT.echo_light_floor < sol.rotation.evidence["echo_light_at_answer"] < 0.0


def test_an_echoes_pose_followed_from_one_pair_whose_half_turn_the_light_reads_better_is_refused():
    # Room 1384007 pair 2, changed (sparse, everything at once; fresh rooms 1380000 onwards,
    # where it was met): the echoes followed from a features' pose of 1.0 pair (94.7°) to half
    # a turn from the truth (φ 179.9° off), 1,527 mm said, 557 mm off with σ_v 10 mm. Half a
    # turn away the truth lays more of the echoes (0.64 against 0.53) and the line sensors read
    # it alike to 0.91 against the answer's 0.04: refused, and the echoes' search after the
    # refusal finds the truth (11 mm off).
    sp = changed.room_changed_pairs(1384007, [2], "all", "sparse")[0]
    (before, err0, sig0), (sol, err, sig) = _off_and_on(sp, echo_followed_outline_pairs=0.0)
    assert before.answerable and confident_wrong(err0, sig0)
    assert before.rotation.evidence.get("echo_followed_from_deg") is not None
    assert before.rotation.support < DEFAULT.echo_followed_outline_pairs
    assert sol.answerable and not confident_wrong(err, sig) and err < 100.0
    assert sol.rotation.evidence.get("echo_after_refusal")
    assert abs((sol.rotation.phi_deg - before.rotation.phi_deg + 180.0) % 360.0 - 180.0) > 90.0
