"""Rendered scenes kept between bench runs (``bench.cached``): read back the same, keyed by their
seeds and by the renderer's code, never an error when the cache cannot be used."""

import pytest

from omnihoming import bench
from omnihoming.bench import core
from omnihoming.evaluation import scenes


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HOMING_BENCH_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_a_value_is_made_once_then_read_back(cache):
    made = []

    def make():
        made.append(1)
        return {"scans": [1, 2, 3]}

    assert bench.cached("thing", (1, 2), make) == {"scans": [1, 2, 3]}
    assert bench.cached("thing", (1, 2), make) == {"scans": [1, 2, 3]}
    assert len(made) == 1
    bench.cached("thing", (1, 3), make)  # another key: made again
    assert len(made) == 2
    files = list(cache.rglob("*.pickle"))
    assert len(files) == 2 and all(f.parent.name == bench.render_digest() for f in files)


def test_off_a_damaged_entry_or_an_unwritable_cache_make_it_afresh(cache, monkeypatch, tmp_path):
    calls = []
    bench.cached("t", (1,), lambda: calls.append(1) or "v")
    (path,) = cache.rglob("*.pickle")
    path.write_bytes(b"half written")  # a run killed while writing (or another layout)
    assert bench.cached("t", (1,), lambda: calls.append(1) or "v") == "v" and len(calls) == 2
    monkeypatch.setenv("HOMING_BENCH_CACHE", "off")
    assert bench.cached("t", (1,), lambda: calls.append(1) or "v") == "v" and len(calls) == 3
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("HOMING_BENCH_CACHE", str(blocker / "cache"))  # cannot be made
    assert bench.cached("t", (1,), lambda: calls.append(1) or "v") == "v" and len(calls) == 4


def test_a_change_to_the_renderer_renders_afresh(cache, monkeypatch):
    calls = []
    bench.cached("t", (1,), lambda: calls.append(1) or "v")
    monkeypatch.setattr(bench, "_digest", ["another-renderer"])  # what an edited scenes.py gives
    bench.cached("t", (1,), lambda: calls.append(1) or "v")
    assert len(calls) == 2


def test_the_digest_covers_the_firmware_and_the_evaluation_code(monkeypatch):
    from omnihoming.fw import FIRMWARE_DIR

    first = bench.render_digest()
    monkeypatch.setattr(bench, "_digest", [])
    real = bench.Path.read_bytes

    def edited(self):  # the firmware's world model, one byte different
        data = real(self)
        return data + b" " if self.name == "world.py" and str(FIRMWARE_DIR) in str(self) else data

    monkeypatch.setattr(bench.Path, "read_bytes", edited)
    assert bench.render_digest() != first


def test_a_cached_room_is_the_room_rendered(cache):
    fresh = scenes.room_pairs(20260, keep_world=True)
    core._render_room((20260, 300.0, 1500.0))  # rendered and kept
    kept = core._render_room((20260, 300.0, 1500.0))  # read back
    assert len(kept) == len(fresh) > 0
    for a, b in zip(kept, fresh):
        assert a.target.features == b.target.features and a.current.features == b.current.features
        assert list(a.current.intensity) == list(b.current.intensity)
        assert (a.truth_l_mm, a.truth_alpha_deg) == (b.truth_l_mm, b.truth_alpha_deg)
