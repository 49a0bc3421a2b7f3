"""Changed-world scene pairs (evaluation/changes.py, evaluation/changed.py) and the figures of an
answer's honesty (evaluation/evaluate.py: position σ, confident wrong, within 2σ)."""

import copy
import json
import math

import pytest

from omnihoming.errors import BadInput
from omnihoming.evaluation import changed, changes, scenes, worlds
from omnihoming.evaluation.evaluate import confident_wrong, position_sigma_mm, summarise
from omnihoming.fw import ROBOT_RADIUS_MM, world


def test_position_sigma_combines_the_distance_and_the_arc_of_the_bearing():
    # σ_v = √(σ_l² + (l σ_α)²): 30 mm along, 1000 mm × 2.291831° = 40 mm across -> 50 mm
    assert position_sigma_mm(1000.0, 30.0, math.degrees(0.04)) == pytest.approx(50.0)
    assert position_sigma_mm(1000.0, 12.0, None) == 12.0          # a "here" answer: σ_l alone
    assert position_sigma_mm(1000.0, None, 1.0) is None


def test_confident_wrong_is_beyond_100_mm_and_beyond_three_sigma():
    assert confident_wrong(101.0, 10.0)          # 3σ = 30 < 100 < 101
    assert not confident_wrong(99.0, 1.0)        # under 100 mm: never
    assert not confident_wrong(290.0, 100.0)     # within 3σ = 300
    assert confident_wrong(301.0, 100.0)
    assert not confident_wrong(math.inf, 5.0)    # no answer is not a wrong answer
    assert not confident_wrong(500.0, None)      # no σ: it claimed nothing


def test_summarise_counts_unanswered_confident_wrong_and_within_two_sigma():
    # five pairs: errors 5, 20, 400 (σ 50: confident wrong), 150 (σ 60: wrong but honest), none
    errs = {"robust": {"l": [5, 20, 400, 150, math.inf], "alpha": [1, 1, 1, 1, math.inf],
                       "pos": [5.0, 20.0, 400.0, 150.0, math.inf],
                       "pos_sigma": [10.0, 5.0, 50.0, 60.0, math.nan],
                       "l_z": [], "alpha_z": [], "rot": [], "home": [], "rot_z": []}}
    row = summarise(errs)["robust"]
    assert row["unanswered"] == 1 and row["answered"] == 4
    assert row["confident_wrong"] == 1
    assert row["confident_wrong_answers"] == [{"pos_err_mm": 400.0, "pos_sigma_mm": 50.0}]
    # within 2σ: 5 ≤ 20 yes, 20 ≤ 10 no, 400 ≤ 100 no, 150 ≤ 120 no -> 1 of 4
    assert row["within_2sigma_pos"] == 0.25


def _room_places():
    d, pairs = worlds.random_scene(60261, n_pairs=4)
    return d, pairs


@pytest.mark.parametrize("kind", changes.KINDS)
def test_a_change_is_deterministic_keeps_the_places_free_and_changes_only_its_kind(kind):
    d, pairs = _room_places()
    original = copy.deepcopy(d)
    for k, (t, c) in enumerate(pairs):
        got, what = changes.changed_world(d, kind, 100 + k, keep_clear=(t, c))
        assert changes.changed_world(d, kind, 100 + k, keep_clear=(t, c)) == (got, what)
        assert d == original                                   # the input is left as it was
        assert what and all("change" in c_ for c_ in what)
        w = world.World.from_dict(got)
        for place in (t, c):
            # the robot fits at both places, with room to spare, and nothing left the room
            assert w.clearance_mm(*place) >= ROBOT_RADIUS_MM + changes.CLEAR_MM - 1e-6 or \
                kind == "light"
            assert w.free(*place)
        poly = [tuple(wall["from"]) for wall in got["walls"]]
        for p in got.get("people", []):
            assert worlds.inside(poly, *p["at"]) and 170 <= p["radius"] <= 260
        assert got["walls"] == d["walls"]
        if kind == "people":
            assert got["boxes"] == d["boxes"] and "light" not in got and 1 <= len(got["people"]) <= 3
        if kind == "light":
            assert got["boxes"] == d["boxes"] and "people" not in got and got["light"]
        if kind == "furniture":
            assert got["boxes"] != d["boxes"] and "people" not in got and "light" not in got
        if kind == "all":
            assert got["boxes"] != d["boxes"] and got["people"] and got["light"]


def test_a_changed_light_is_within_the_stated_bounds():
    d, pairs = _room_places()
    for seed in range(40):
        got, what = changes.changed_world(d, "light", seed, keep_clear=pairs[0])
        (c,) = what
        if c["change"] == "light on one side":
            assert 0.15 <= abs(c["gain"] - 1) <= 0.35
        elif c["change"] == "light in the whole room":
            assert 0.15 - 1e-3 <= abs(c["gain"] - 1) <= 0.3 + 1e-3
        else:
            assert c["change"] == "lamp switched on" and 0.3 <= c["gain"] <= 0.8


def test_unknown_kinds_and_sets_are_refused_naming_the_choices():
    d, pairs = _room_places()
    with pytest.raises(BadInput, match="people, furniture, light, all"):
        changes.changed_world(d, "weather", 1)
    with pytest.raises(BadInput, match="sparse all"):
        changed.named_set("nope")
    with pytest.raises(BadInput, match="evaluation, sparse"):
        changed.changed_scene_pairs("people", 1, rooms="attic")


def test_the_sets_hold_every_kind_and_200_pairs_in_rooms_apart_from_calibration_and_bench():
    from omnihoming.bench.core import BENCH_SEED, SHORT_SEED
    from omnihoming.bench.locate import EMPTY_SEED, ROOM_SEED
    assert sum(s.pairs for s in changed.SETS) >= 200
    assert {s.kind for s in changed.SETS} == set(changes.KINDS)
    assert {s.rooms for s in changed.SETS} == {"evaluation", "sparse"}
    # the rooms each set renders, against the others' and the calibration's and bench's ranges
    # (those use fewer than 1000 rooms each: 160, 240 and 80 pairs at up to 4 a room, 20 + 8 rooms)
    ranges = []
    for s in changed.SETS:
        rooms = [room for room, _ks in changed.room_jobs(s.pairs, s.seed, s.rooms)]
        ranges.append((rooms[0], rooms[-1] + 1))
    ranges += [(scenes.CALIBRATION_SEED, scenes.CALIBRATION_SEED + 1000),
               (BENCH_SEED, BENCH_SEED + 1000), (SHORT_SEED, SHORT_SEED + 1000),
               (ROOM_SEED, ROOM_SEED + 1000), (EMPTY_SEED, EMPTY_SEED + 1000)]
    for i, (a0, a1) in enumerate(ranges):
        for b0, b1 in ranges[i + 1:]:
            assert a1 <= b0 or b1 <= a0


@pytest.mark.slow
def test_changed_pairs_differ_from_their_twins_by_the_change_alone():
    both = changed.changed_scene_pairs("people", 3, unchanged=True)
    assert len(both) == 3
    for sp, twin in both:
        assert sp.kind == "people" and sp.changes and twin.kind == "unchanged"
        assert sp.target is twin.target                        # one target scan, the room as it was
        assert sp.truth_rotation_deg == twin.truth_rotation_deg == sp.current.meta["pose"]["heading_deg"]
        assert (sp.truth_l_mm, sp.truth_alpha_deg) == (twin.truth_l_mm, twin.truth_alpha_deg)
        assert sp.current.meta["noise_seed"] == twin.current.meta["noise_seed"]
        assert sp.current.intensity != twin.current.intensity
    # the twin is what scenes makes of the same room and place pair, turned
    plain = scenes.generate_pairs(1, changed.CHANGED_SEED)[0]
    assert plain.target.intensity == both[0][1].target.intensity
    # and the same pairs again, bit for bit
    again = changed.changed_scene_pairs("people", 3)
    assert [a.current.intensity for a in again] == [sp.current.intensity for sp, _ in both]


@pytest.mark.slow
def test_sparse_rooms_have_plain_walls_few_boxes_and_few_features():
    pairs = changed.changed_scene_pairs("unchanged", 6, seed=changed.CHANGED_SEED + 4000, rooms="sparse")
    counts = [len(sp.target.features) for sp in pairs]
    assert max(counts) <= 16 and min(counts) >= 1
    d = worlds.sparse_world_dict(7)
    assert all("panels" not in w for w in d["walls"]) and 2 <= len(d["boxes"]) <= 4


@pytest.mark.slow
def test_the_table_reports_each_set_beside_its_unchanged_twins():
    table = changed.changed_table("robust", sets=["light"], n=2)
    row = table["light"]
    assert row["changed"]["pairs"] == row["unchanged"]["pairs"] == 2
    for figs in (row["changed"], row["unchanged"]):
        assert set(changed.FIGURES) <= set(figs)
        assert figs["unanswered"] + (figs["pos_err_median_mm"] is not None) >= 1
    text = changed.format_table(table)
    assert "light" in text and "all changed sets" in text
    assert changed.main(["--sets", "nope"]) == 2


def test_a_held_out_table_moves_every_set_to_other_rooms_keeping_its_kind_and_offset():
    moved = changed.rebased(990000, pairs=60)
    assert [s.name for s in moved] == list(changed.SET_NAMES)
    for s, own in zip(moved, changed.SETS):
        assert (s.kind, s.rooms, s.pairs) == (own.kind, own.rooms, 60)
        assert s.seed - 990000 == own.seed - changed.CHANGED_SEED     # 0, 1000, … 4000
    assert [s.pairs for s in changed.rebased(990000)] == [s.pairs for s in changed.SETS]
    with pytest.raises(BadInput, match="0 or more"):
        changed.rebased(-1)
    with pytest.raises(BadInput, match="at least 1"):
        changed.rebased(990000, pairs=0)


def test_baseline_bounds_draw_the_pairs_in_their_band_and_leave_the_default_as_it_was():
    # the far band (1.5–2.0 m, where go starts too) in one room of the changed sets' kind; None
    # leaves random_scene's 300–1500 mm, the pairs of every table so far
    far = changed.room_changed_pairs(1315000, [0, 1, 2, 3], "people", baselines=(1500.0, 2000.0))
    assert len(far) == 4 and all(1500.0 - 0.2 <= sp.truth_l_mm <= 2000.0 + 0.2 for sp in far)
    own = changed.room_changed_pairs(60260, [0], "people")[0]
    again = changed.room_changed_pairs(60260, [0], "people", baselines=None)[0]
    assert own.truth_l_mm == again.truth_l_mm and 300.0 - 0.2 <= own.truth_l_mm <= 1500.0 + 0.2
    assert changed.room_jobs(8, 1315000, baselines=(1500.0, 2000.0))[0][0] == 1315000
    moved = changed.rebased(1315000, 2, "1500:2000")
    assert {s.baselines for s in moved} == {(1500.0, 2000.0)}
    assert {s.baselines for s in changed.rebased(1315000, 2)} == {None}
    _, jobs, _ = changed.table_jobs("robust", moved[:1])
    assert [j[-1] for j in jobs] == [(1500.0, 2000.0)] * 2
    for bad in ("2000:1500", "0:100", "1500", "a:b"):
        with pytest.raises(BadInput, match="baselines must be"):
            changed.baseline_bounds(bad)


def test_baselines_on_the_command_line_need_a_base(capsys):
    assert changed.main(["--baselines", "1500:2000", "--pairs", "1"]) == 2
    assert "--baselines needs --base" in capsys.readouterr().err
    assert changed.main(["--base", "1315000", "--baselines", "2:1", "--pairs", "1"]) == 2
    assert "0 < LO <= HI" in capsys.readouterr().err


def test_the_command_line_runs_a_held_out_table_on_the_rooms_it_names(capsys):
    # --base: the first room of the first set; --pairs: exactly that many pairs (not capped at the
    # set's own, as without --base), here one pair of the sparse set, whose rooms start at +4000
    assert changed.main(["--base", "990000", "--pairs", "1", "--sets", "sparse all", "--workers",
                         "1", "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert table["sparse all"]["seed"] == 994000
    assert table["sparse all"]["rooms"] == "sparse"
    assert table["sparse all"]["changed"]["pairs"] == 1
    assert changed.main(["--base", "-3"]) == 2
    assert "0 or more" in capsys.readouterr().err
