"""How ``homing bench`` spends its time: each pool process's time in calls, the run's CPU and its
stages in the figures file's provenance, what a quick run leaves out, and the untimed values kept
between runs beside the rendered rooms (the changed-world twins, the RP2040 counts, locate's
distractors)."""

import argparse
import json
import os
import shutil
import time
import types

import pytest

from omnihoming.bench import Pool, faults, firmware, locate
from omnihoming.bench import changed as changed_section
from omnihoming.commands import bench as bench_cmd
from omnihoming.evaluation import changed


def _nap(seconds):
    time.sleep(seconds)
    return os.getpid()


def _spin(seconds):
    t0 = time.process_time()
    while time.process_time() - t0 < seconds:
        pass
    return os.getpid()


@pytest.mark.parametrize("workers", [1, 2])
def test_the_pool_counts_each_process_s_time_in_calls_and_its_cpu(workers):
    with Pool(workers) as pool:
        pids = [pool.submit(_nap, 0.3).result() for _ in range(2)] + pool.map(_spin, [0.2, 0.2])
    busy = pool.busy()
    assert sorted(pid for pid, *_ in busy) == sorted(set(pids))
    assert sum(n for *_, n in busy) == 4
    # two naps of 0.3 s (no CPU) and two spins of 0.2 s of CPU each, wherever they ran
    assert sum(wall for _pid, wall, _cpu, _n in busy) >= 2 * 0.3 + 2 * 0.2
    assert 2 * 0.2 <= sum(cpu for _pid, _wall, cpu, _n in busy) < 2 * 0.3 + 2 * 0.2
    assert [wall for _pid, wall, _cpu, _n in busy] == sorted((w for _p, w, _c, _n in busy),
                                                             reverse=True)


def test_the_figures_file_names_the_run_s_cpu_and_the_time_of_each_stage(monkeypatch, tmp_path,
                                                                         capsys):
    def section(name, prepare=None):
        def run(quick, prepared=None):
            return {"x": 1}
        mod = types.SimpleNamespace(SECTION=name, run=run)
        if prepare is not None:
            mod.prepare = prepare
        return name, mod
    fake = [section("a", lambda quick, full: _spin(0.3)), section("b")]
    monkeypatch.setattr(bench_cmd, "sections", lambda: fake)
    out = tmp_path / "figures.json"
    args = argparse.Namespace(json=True, only=None, quick=True, full=False, workers=1,
                              write_figures=str(out))
    assert bench_cmd.run(args) == 0
    err = capsys.readouterr().err
    assert "busy per process" in err and "s of CPU" in err
    prov = json.loads(out.read_text())["provenance"]
    assert set(prov["sections_s"]) == {"a", "b"}
    assert prov["cpu_s"] >= 0.3  # a's prepare spun 0.3 s of CPU in this process
    assert len(prov["untimed_busy_s"]) == 1 and prov["untimed_busy_s"][0] >= 0.3
    assert prov["untimed_s"] >= prov["untimed_busy_s"][0] - 0.05  # (rounding to 0.1 s)


def test_a_quick_run_scans_the_lines_that_recover_in_a_second_and_a_default_run_every_level(
        monkeypatch):
    seen = []

    def one(flip, seed, patience_s):
        seen.append((flip, seed, patience_s))
        return None, "the link is bad", 0.1, {"to_host": {"bytes_in": 0}, "to_device": {"bytes_in": 0}}
    monkeypatch.setattr(faults, "_one", one)
    fig = faults.run(quick=True)
    assert sorted(seen) == [(f, 1, faults.PATIENCE_S) for f in faults.QUICK_LEVELS]
    assert list(fig["levels"]) == ["0%", "0.1%", "1%", "2%"] and fig["sessions"] == 4
    seen.clear()
    fig = faults.run()  # the default: 3 scans a level, 1 at 10 % (what the figures quote)
    assert len(seen) == 3 * (len(faults.LEVELS) - 1) + 1 and len(fig["levels"]) == len(faults.LEVELS)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HOMING_BENCH_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_the_changed_world_twins_are_kept_and_read_back_to_the_same_figures(cache):
    _chosen, jobs, _owner = changed.table_jobs("robust", sets=["light"], n=1)
    (job,) = jobs
    first = changed_section._evaluate(job)
    kept = list(cache.rglob("changed_twins-*.pickle"))
    assert len(kept) == 1
    stamp = kept[0].stat().st_mtime_ns
    again = changed_section._evaluate(job)  # read back, not rendered again
    assert kept[0].stat().st_mtime_ns == stamp
    assert first == again == changed.evaluate_job(job)


def test_the_rp2040_counts_are_kept_until_the_fakes_or_the_probes_change(cache, monkeypatch,
                                                                          tmp_path):
    lib = tmp_path / "mpy_lib"
    shutil.copytree(firmware._mpy_lib(), lib)
    monkeypatch.setattr(firmware, "_mpy_lib", lambda: lib)
    made = []
    monkeypatch.setattr(firmware, "rp2040", lambda quick, full, probes=None:
                        made.append(1) or {"ops": len(made)})

    def figures(quick):
        # as the bench makes them: the section's prepare submits, its run collects
        parts = firmware._rp2040_submit(quick, False, _Queue())
        return firmware._rp2040_collect(quick, False, parts)
    assert figures(True) == {"ops": 1}
    assert figures(True) == {"ops": 1} and len(made) == 1
    assert figures(False) == {"ops": 2}  # another size: its own counts
    with open(lib / "chipcost.py", "a") as fh:
        fh.write("\n# a changed cost model\n")
    assert figures(True) == {"ops": 3}
    monkeypatch.setenv("HOMING_BENCH_CACHE", "off")  # homing bench --fresh
    assert figures(True) == {"ops": 4}


def test_locate_s_distractors_are_kept_and_read_back_the_same(cache):
    fresh = locate.prepare(True)
    again = locate.prepare(True)
    assert [name for name, _ in again["padding"]] == [name for name, _ in fresh["padding"]]
    assert all(a.features == b.features for (_n, a), (_m, b) in zip(again["padding"],
                                                                    fresh["padding"]))
    assert len(list(cache.rglob("locate_padding-*.pickle"))) == 1
    n_rooms, n_empty, sizes = locate._sizes(True)
    want = locate._padding(fresh["places"], 0, max(sizes) - len(fresh["places"]))
    assert [s.features for _n, s in want] == [s.features for _n, s in again["padding"]]


def _leave_in_the_pool(quick, full, pool):
    """A prepare like the changed-world section's: its calls left running, collected by its run."""
    return [pool.submit(_nap, 0.2) for _ in range(3)]


@pytest.mark.parametrize("workers", [1, 2])
def test_the_untimed_work_a_section_leaves_running_is_counted_in_the_progress(monkeypatch,
                                                                             capsys, workers):
    # `homing bench --only changed` was silent until its section collected the calls
    from omnihoming import progress

    def run(quick, prepared=None):
        return {"pids": [h.result() for h in prepared]}
    fake = [("c", types.SimpleNamespace(SECTION="c", run=run, prepare=_leave_in_the_pool))]
    monkeypatch.setattr(bench_cmd, "sections", lambda: fake)
    progress.events(True)
    try:
        args = argparse.Namespace(json=True, only=None, quick=True, full=False, workers=workers)
        assert bench_cmd.run(args) == 0
    finally:
        progress.events(False)
    out, err = capsys.readouterr()
    events = [json.loads(ln) for ln in err.splitlines() if ln.startswith('{"event"')]
    last = [e for e in events if e["task"] == "bench: untimed work of c" and e.get("end")]
    assert last and last[0]["done"] == last[0]["total"] == 3, err
    assert len(json.loads(out)["c"]["pids"]) == 3
    # every call was done in the untimed stage, before the section ran
    assert err.index("untimed work done") < err.index("bench: c (section 1 of 1)")
    assert "busy per process" in err and err.count("busy per process") == 1


def test_the_sections_prepares_are_called_in_the_order_they_ask_for(monkeypatch, capsys):
    # the longest calls are queued first (the firmware's) and a prepare that waits for its own
    # calls (the core section's) comes after the others have queued theirs; then name order
    called = []

    def section(name, order=None):
        def prepare(quick, full, pool):
            called.append(name)
            return name
        mod = types.SimpleNamespace(SECTION=name, prepare=prepare,
                                    run=lambda quick, prepared=None: {"got": prepared})
        if order is not None:
            mod.PREPARE_ORDER = order
        return name, mod
    fake = [section("a"), section("core", 1), section("firmware", -1), section("m")]
    monkeypatch.setattr(bench_cmd, "sections", lambda: fake)
    args = argparse.Namespace(json=True, only=None, quick=True, full=False, workers=1)
    assert bench_cmd.run(args) == 0
    assert called == ["firmware", "a", "m", "core"]
    assert json.loads(capsys.readouterr().out)["core"] == {"got": "core"}
    from omnihoming.bench import core
    assert firmware.PREPARE_ORDER < 0 < core.PREPARE_ORDER


class _Queue:
    """A pool that only records what is submitted to it (the function's name); a handle's result
    is that name."""

    def __init__(self):
        self.submitted = []

    def submit(self, fn, *args):
        self.submitted.append(fn.__name__)
        return types.SimpleNamespace(result=lambda: fn.__name__)


def test_the_firmware_s_probes_are_calls_of_their_own_the_longest_first_kept_once_made(
        cache, monkeypatch):
    made = []
    monkeypatch.setattr(firmware, "rp2040", lambda quick, full, probes=None:
                        made.append(probes) or {"figures from": sorted(probes)})
    pool = _Queue()
    prepared = firmware.prepare(False, False, pool=pool)
    # the RP2040 model's revolution (~10 s of CPU) and the op count first, side by side
    assert pool.submitted == ["_rp2040_model", "_rp2040_ops", "_rp2040_heap_and_code",
                              "_breakdown", "_min_heap_k"]
    got = firmware._rp2040_collect(False, False, prepared["rp2040"])
    assert got == {"figures from": ["heap", "model", "ops"]} and len(made) == 1
    assert made[0] == {"ops": "_rp2040_ops", "model": "_rp2040_model",
                       "heap": "_rp2040_heap_and_code"}
    # made once: the next run finds the figures kept and submits no probe
    again = _Queue()
    prepared = firmware.prepare(False, False, pool=again)
    assert again.submitted == ["_breakdown", "_min_heap_k"]
    assert firmware._rp2040_collect(False, False, prepared["rp2040"]) == got and len(made) == 1
    # --full: the smallest-heap bisection is a call of its own too; --quick: no heap bisection
    full = _Queue()
    firmware.prepare(False, True, pool=full)
    assert "_rp2040_min_heap" in full.submitted
    quick = _Queue()
    firmware.prepare(True, False, pool=quick)
    assert "_min_heap_k" not in quick.submitted
