"""tools/rotation_equivalence.py: bad input is refused with exit status 2 and a message (the rooms
kept for the verdict, a record whose scenes are missing), and its comparison reports a float
that moved beyond the tolerance, a changed string or integer and a missing pair, and counts a
float off by its last bit as not bit-for-bit equal though within the tolerance."""

import importlib.util
from pathlib import Path

from omnihoming.evaluation import changed

REPO = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("rotation_equivalence",
                                              REPO / "tools" / "rotation_equivalence.py")
equivalence = importlib.util.module_from_spec(spec)
spec.loader.exec_module(equivalence)


def test_the_verdicts_rooms_are_refused(tmp_path, capsys):
    lo, hi = changed.VERDICT_ROOMS
    # a base whose last set (4000 rooms on) reaches the verdict's first room, and one inside
    for base in (lo - 4000 - 5 * 20, lo + 10):
        got = equivalence.main(["record", str(tmp_path / "r.json"), "--base", str(base)])
        assert got == 2
        assert "kept for the next held-out check" in capsys.readouterr().err
    assert not (tmp_path / "r.json").exists()


def test_a_record_without_its_scenes_is_refused(tmp_path, capsys):
    got = equivalence.main(["check", str(tmp_path / "none.json")])
    assert got == 2
    assert "cannot read the record's scenes" in capsys.readouterr().err


def test_the_comparison_reports_what_moved_and_counts_the_last_bit():
    rec = {"phi": 10.0, "reason": "a", "n": 3, "pairs": [1, 2], "gone": 1.0}
    out = []
    equivalence._STATS.update(floats=0, inexact=0, max_rel=0.0)
    equivalence._diff({"phi": 10.0 + 1e-6, "reason": "b", "n": 4, "pairs": [1, 2, 3]}, rec, "p", out)
    assert sorted(line.split(":")[0] for line in out) == ["p.gone", "p.n", "p.pairs", "p.phi",
                                                          "p.reason"]
    out = []
    # 10 + one ulp: within 1e-9 + 1e-9·|x|, so no difference, but not bit for bit
    equivalence._diff({"phi": 10.000000000000002}, {"phi": 10.0}, "p", out)
    assert out == [] and equivalence._STATS["inexact"] == 2
