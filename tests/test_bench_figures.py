"""Figures in one place: every figure the docs and comments cite agrees with docs/figures.json.

The file is one ``homing bench`` run's report (``make figures`` writes it and rewrites the cited
figures from it); a quote cites its key with a marker (``<!-- fig: KEY -->`` in Markdown,
``(fig: KEY)`` in code), see ``omnihoming.bench.figures``. The checks below are shown failing on
planted quotes, so a marker that stopped being read would be noticed.
"""

import json
from pathlib import Path

import pytest

from omnihoming.bench import figures

from conftest import run_homing

REPO = Path(__file__).resolve().parents[1]
FIGURES = REPO / "docs" / "figures.json"
DOC = figures.load(FIGURES)
REPORT = figures.citable(DOC)
CITING = [p for p in figures.doc_files(REPO) if "fig:" in p.read_text()]


@pytest.mark.parametrize("path", CITING, ids=lambda p: str(p.relative_to(REPO)))
def test_every_cited_figure_agrees_with_the_figures_file(path):
    rel = str(path.relative_to(REPO))
    bad = figures.problems(path.read_text(), REPORT, rel)
    assert not bad, "\n".join(bad) + "\n(make figures rewrites them from one bench run)"


def test_the_docs_cite_the_figures_that_used_to_drift():
    # the decode rate, the x64 smallest heap, the step period, the rotation's time per estimate
    # and the wire module's heap were quoted differently in different places: each is cited now
    cited = {q.key for p in CITING for q in figures.quotes(p.read_text())}
    for key in ("link.decode_clean_MBps", "firmware.heap.min_heapsize_k_boot_and_scan",
                "firmware.rp2040.time_estimate.step_period_us", "core.speed.rotation_ms",
                "firmware.rp2040.heap.x64_by_module_bytes.wire"):
        assert key in cited, key


def test_the_figures_file_names_its_run():
    prov = DOC["provenance"]
    assert prov["command"].startswith("homing bench") and "--quick" not in prov["command"]
    assert prov["machine"] and prov["date"] and isinstance(prov["load_average_before"], float)
    assert set(REPORT) >= {"core", "firmware", "link"}


# --- the check on planted quotes --------------------------------------------------------------

PLANTED = {"link": {"decode_mb_s": 8.62}, "heap": {"wire_bytes": 9952, "rates": [0.1234, 2]},
           "peer": {"slower_x": 68874.3}}


@pytest.mark.parametrize("text", [
    "decodes 8.6 MB/s <!-- fig: link.decode_mb_s -->",
    "decodes 8.62 MB/s (fig: link.decode_mb_s)",
    "the wire module 9,952 B <!-- fig: heap.wire_bytes -->, 9.7 KB <!-- fig: heap.wire_bytes /1024 -->",
    "12.3 % <!-- fig: heap.rates.0 *100 --> and 2 <!-- fig: heap.rates.1 -->",
    "about 69,000× slower <!-- fig: peer.slower_x ~1000 -->",
])
def test_a_quote_that_agrees_passes(text):
    assert figures.problems(text, PLANTED) == []


@pytest.mark.parametrize("text, why", [
    ("decodes 7.5 MB/s <!-- fig: link.decode_mb_s -->", "7.5 quoted for link.decode_mb_s"),
    ("decodes 8.7 MB/s (fig: link.decode_mb_s)", "the figures file says 8.6"),
    ("9.8 KB <!-- fig: heap.wire_bytes /1024 -->", "the figures file says 9.7"),
    ("10.0 KB <!-- fig: heap.wire_bytes /1024 -->", "10.0 quoted"),
    ("9,953 B <!-- fig: heap.wire_bytes -->", "the figures file says 9,952"),
    ("about 70,000× <!-- fig: peer.slower_x ~1000 -->", "says 69,000"),
    ("3.3 ms <!-- fig: link.step_period -->", "no 'link.step_period'"),
    ("<!-- fig: link.decode_mb_s --> follows nothing", "follows no number"),
    ("a list <!-- fig: heap.rates.7 --> 1", "follows no number"),
])
def test_a_quote_that_disagrees_is_caught(text, why):
    bad = figures.problems(text, PLANTED, "planted.md")
    assert len(bad) == 1 and why in bad[0] and bad[0].startswith("planted.md:1:"), bad


def test_update_rewrites_each_quote_at_its_own_precision():
    text = ("8.1 MB/s <!-- fig: link.decode_mb_s --> and 8.10 MB/s (fig: link.decode_mb_s)\n"
            "1,000 B <!-- fig: heap.wire_bytes --> or 9.0 KB <!-- fig: heap.wire_bytes /1024 -->; "
            "12,000× <!-- fig: peer.slower_x ~1000 -->; untouched: 7 <!-- fig: no.such.key -->")
    new = figures.update(text, PLANTED)
    assert new == ("8.6 MB/s <!-- fig: link.decode_mb_s --> and 8.62 MB/s (fig: link.decode_mb_s)\n"
                   "9,952 B <!-- fig: heap.wire_bytes --> or 9.7 KB <!-- fig: heap.wire_bytes /1024 -->; "
                   "69,000× <!-- fig: peer.slower_x ~1000 -->; untouched: 7 <!-- fig: no.such.key -->")
    assert [p for p in figures.problems(new, PLANTED) if "no.such.key" not in p] == []


# --- writing the file ---------------------------------------------------------------------------

@pytest.mark.slow
def test_bench_writes_the_figures_file_with_its_provenance(tmp_path):
    out = tmp_path / "figures.json"
    proc = run_homing("bench", "--only", "link", "--quick", "--write-figures", str(out), timeout=600)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert doc["provenance"]["command"] == "homing bench --only link --quick"
    assert doc["bench"]["link"]["decode_clean_MBps"] > 0
    assert figures.lookup(doc["bench"], "link.decode_clean_MBps") == doc["bench"]["link"]["decode_clean_MBps"]


@pytest.mark.slow
def test_a_figures_file_that_cannot_be_written_is_refused_before_the_run(tmp_path):
    for target, why in ((tmp_path / "no" / "such" / "f.json", "no directory"),
                        (tmp_path, "is a directory")):
        proc = run_homing("bench", "--only", "link", "--write-figures", str(target))
        assert proc.returncode == 2 and "--write-figures" in proc.stderr and why in proc.stderr, proc.stderr
        assert "bench: link" not in proc.stderr and "Traceback" not in proc.stderr
