"""The atheris harness (tools/fuzz_link.py): a bounded run as part of `make test`, and proof that
its checks can fail."""

import importlib.util
import json
import subprocess
import sys

import pytest

from conftest import REPO, load_vectors

from omnihoming.link import stream

pytest.importorskip("atheris")


def _harness():
    spec = importlib.util.spec_from_file_location("fuzz_link", REPO / "tools" / "fuzz_link.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _frames():
    return [bytes.fromhex(v["frame_hex"]) for v in load_vectors("commands", "board", "reject")]


@pytest.mark.slow
def test_bounded_fuzz_run_has_no_escape():
    # 3000 libFuzzer inputs from the vector corpus, fixed seed: a few seconds.
    proc = subprocess.run([sys.executable, str(REPO / "tools" / "fuzz_run.py"), "--runs", "3000",
                           "--json"], capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout)
    assert report["ok"] is True
    assert report["runs"] >= 3000


def test_harness_passes_every_vector_and_their_concatenation():
    h = _harness()
    frames = _frames()
    for frame in frames:
        h.test_one_input(frame)
    h.test_one_input(b"".join(frames))
    h.test_one_input(b"")


def test_harness_catches_a_decoder_that_miscounts(monkeypatch):
    # A planted bug (accepted frames one byte longer than they are) must trip the harness.
    h = _harness()

    original = stream.StreamDecoder._accept

    def sloppy(self, packet, at, n_wire, out):
        original(self, packet, at, n_wire + 1, out)
    monkeypatch.setattr(stream.StreamDecoder, "_accept", sloppy)
    with pytest.raises(AssertionError):
        h.test_one_input(_frames()[0])
