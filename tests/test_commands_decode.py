"""``homing decode CAPTURE [--json]``, driven from outside as a user would (a subprocess).

The promise: a capture built from the vectors, mixed with noise bursts, corrupted and
truncated copies, decodes to exactly the intact frames.
"""

import json
import random

import pytest

from conftest import good_vectors, load_vectors, run_homing

GOOD = good_vectors()
REJECT = load_vectors("reject")


def build_capture(seed):
    """(capture bytes, expected packets): every good vector once or twice, in random order, with
    noise bursts (with and without zeros), bit-flipped and truncated copies glued anywhere, and
    every rejection vector. Noise and damage never touch the intact frames' own bytes."""
    rng = random.Random(seed)
    parts, want = [], []
    order = list(range(len(GOOD))) * 2
    rng.shuffle(order)
    rejects = [bytes.fromhex(v["frame_hex"]) for v in REJECT]
    for k in order:
        frame = bytes.fromhex(GOOD[k]["frame_hex"])
        roll = rng.random()
        if roll < 0.3:  # a noise burst, maybe without a delimiter (it glues onto the frame)
            parts.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 700))))
        elif roll < 0.5:  # a truncated copy of some frame, its delimiter lost too
            other = bytes.fromhex(rng.choice(GOOD)["frame_hex"])
            parts.append(other[:rng.randrange(1, len(other) - 1)])
        elif roll < 0.7:  # a corrupted copy: 1-3 distinct bit flips (so they cannot cancel)
            other = bytearray(bytes.fromhex(rng.choice(GOOD)["frame_hex"]))
            for bit in rng.sample(range(8 * (len(other) - 1)), rng.randrange(1, 4)):
                other[bit // 8] ^= 1 << (bit % 8)
            parts.append(bytes(other))
        elif rejects:
            parts.append(rejects.pop())
        parts.append(frame)
        want.append(GOOD[k]["packet"])
    parts.append(b"\x07\x01\x02")  # and a frame cut off by the end of the capture
    return b"".join(parts), want


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_capture_with_noise_and_damage_decodes_to_exactly_the_intact_frames(tmp_path, seed):
    data, want = build_capture(seed)
    path = tmp_path / "capture.bin"
    path.write_bytes(data)
    proc = run_homing("decode", str(path), "--json", text=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == b""
    lines = [json.loads(line) for line in proc.stdout.decode().splitlines()]
    assert lines[:-1] == want
    summary = lines[-1]["summary"]
    assert summary["frames_ok"] == len(want)
    assert summary["bytes_in"] == len(data)
    # every byte that is not one of the intact frames is counted as skipped
    wire_bytes = 0
    for p in want:
        wire_bytes += len(next(bytes.fromhex(v["frame_hex"]) for v in GOOD if v["packet"] == p))
    assert summary["bytes_skipped"] == len(data) - wire_bytes
    assert summary["crc"] + summary["truncated"] + summary["runt"] >= 1


@pytest.mark.slow
def test_table_output_and_stdin(tmp_path):
    frames = b"".join(bytes.fromhex(v["frame_hex"]) for v in GOOD[:3])
    proc = run_homing("decode", "-", stdin=b"\x55\x00" + frames, text=False)
    assert proc.returncode == 0
    out = proc.stdout.decode()
    for v in GOOD[:3]:
        assert v["packet"]["type"] in out
    assert "-- 3 valid frame(s); 2 of %d bytes skipped" % (len(frames) + 2) in out


@pytest.mark.slow
def test_empty_capture_is_fine(tmp_path):
    path = tmp_path / "empty.bin"
    path.write_bytes(b"")
    proc = run_homing("decode", str(path), "--json", text=False)
    assert proc.returncode == 0
    summary = json.loads(proc.stdout)["summary"]
    assert summary["bytes_in"] == 0 and summary["frames_ok"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("what", ["missing", "directory"])
def test_unreadable_capture_exits_2_with_a_message(tmp_path, what):
    path = tmp_path / "nope.bin" if what == "missing" else tmp_path
    proc = run_homing("decode", str(path), "--json", text=False)
    assert proc.returncode == 2
    err = proc.stderr.decode()
    assert err.startswith("homing: cannot read capture")
    assert "Traceback" not in err
    assert proc.stdout == b""


@pytest.mark.slow
def test_a_scans_capture_holds_both_directions_and_decodes_to_the_scan(tmp_path):
    # `homing scan --capture`: the host's commands and the board's answers, each in time order;
    # the FEATURES in it are the scan file's features, and the board's frames all arrived whole
    out, cap = tmp_path / "s.json", tmp_path / "link.cap"
    r = run_homing("scan", "-o", out, "--raw", "--capture", cap)
    assert r.returncode == 0, r.stderr
    assert cap.read_bytes().startswith(b"omnicap/1\n")
    d = run_homing("decode", "--json", cap)
    assert d.returncode == 0, d.stderr
    lines = [json.loads(line) for line in d.stdout.splitlines()]
    frames, summary = lines[:-1], lines[-1]["summary"]
    assert [f["type"] for f in frames if f["dir"] == "host"][:2] == ["INFO_REQ", "SCAN"]
    assert "RAW_REQ" in [f["type"] for f in frames if f["dir"] == "host"]
    board = [f for f in frames if f["dir"] == "board"]
    assert board[0]["type"] == "INFO" and board[1]["type"] == "ACK"
    times = [f["t_s"] for f in frames]
    assert times == sorted(times)
    thetas = [rec["theta_cdeg"] for f in board if f["type"] == "FEATURES"
              for rec in f["fields"]["records"]]
    assert thetas == [round(f["theta_deg"] * 100) for f in json.loads(out.read_text())["features"]]
    assert summary["board"]["crc"] == 0 and summary["board"]["frames_ok"] == len(board)
    # a capture cut off mid-record decodes as far as it goes, without an error
    cut = tmp_path / "cut.cap"
    cut.write_bytes(cap.read_bytes()[:-7])
    c = run_homing("decode", cut)
    assert c.returncode == 0 and "from the board:" in c.stdout


@pytest.mark.slow
def test_scan_refuses_a_capture_path_it_cannot_write(tmp_path):
    r = run_homing("scan", "-o", tmp_path / "s.json", "--capture", tmp_path)
    assert r.returncode == 2 and "--capture" in r.stderr and "Traceback" not in r.stderr
