"""The bench's changed-world section: each set's figures beside its unchanged twins', from the pool
the same as from one serial evaluation of the same pairs."""

from omnihoming.bench import Pool
from omnihoming.bench import changed as section
from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import evaluate, summarise


def test_the_section_reports_every_set_beside_its_twins_as_one_serial_evaluation_gives_them():
    with Pool(2) as pool:
        prepared = section.prepare(True, pool=pool)
    report = section.run(True, prepared=prepared)
    assert report["mode"] == "robust" and report["pairs_per_set"] == section.QUICK_PAIRS_PER_SET
    names = [s.name for s in changed.SETS]
    assert [k for k in report if k in names] == names
    for name in ("people", "sparse all"):
        both = changed.set_pairs(name, section.QUICK_PAIRS_PER_SET, unchanged=True)
        want_c = summarise(evaluate([c for c, _ in both], modes=("robust",), baselines=False))["robust"]
        want_u = summarise(evaluate([u for _, u in both], modes=("robust",), baselines=False))["robust"]
        assert report[name]["changed"] == changed.figures(want_c)
        assert report[name]["unchanged"] == changed.figures(want_u)
    total = report["all changed sets"]["changed"]
    assert total["pairs"] == len(names) * section.QUICK_PAIRS_PER_SET
    assert total["unanswered"] == sum(report[n]["changed"]["unanswered"] for n in names)
    assert total["confident_wrong"] == sum(report[n]["changed"]["confident_wrong"] for n in names)
    assert report["work"]["scans_rendered"] == 3 * total["pairs"]
