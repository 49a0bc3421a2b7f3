"""Nothing lost, nothing wrong: scans through a damaging line arrive complete and identical to a
clean scan, or the command says the link is bad; lost SCAN / ACK / SCAN_END, board restarts and
vanished hosts are recovered (host/omnihoming/link/session.py against the real firmware).

The reference is a clean scan by a fresh virtual board started with the same arguments: the board
seeds its sensor noise per start, so the first scan of every such board is bit-identical
(tests/test_rig_virtual.py::test_same_arguments_same_first_scan); later scans draw fresh noise and
are checked against the board's own stored scan instead. Lost frames are made by the fault line
(host/omnihoming/rig/faultline.py) or, where one particular frame must be lost, by a wrapper around
the session's reading or writing.
"""

import json
import subprocess
import sys

import pytest

from conftest import HOMING, REPO, run_homing

from omnihoming.acquire import take_scan
from omnihoming.bench import faults
from omnihoming.errors import DeviceError
from omnihoming.link import decode_frame
from omnihoming.link.ports import first_contact
from omnihoming.link.codec import resend_fields
from omnihoming.link.session import Device, record_tuple, set_crc
from omnihoming.rig.faultline import FaultLine, Faults, symmetric
from omnihoming.rig.virtual import VirtualBoard

_T_SCAN = 0x02


@pytest.fixture(scope="module")
def clean():
    """The first scan of a fresh default board (seed 1), over a clean line."""
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            r = dev.scan()
        finally:
            dev.close()
    assert r["link"]["crc"] == 0 and r["link"]["resend_requests"] == 0
    assert len(r["records"]) > 13  # more than one FEATURES frame: the repair has work to do
    return r


def _stored(board, scan_id, count):
    """The board's own stored scan (a clean RESEND straight to its device): (records, end)."""
    dev = Device(board.device, progress=False)
    try:
        dev.request("RESEND", **resend_fields(scan_id, range(count), end=True))
        records, end = {}, None
        while end is None:
            p = dev.next_packet(5.0)
            assert p is not None, "the board did not resend its stored scan"
            if p.type == "FEATURES" and p.fields["scan_id"] == scan_id:
                for k, rec in enumerate(p.fields["records"]):
                    records[p.fields["first"] + k] = record_tuple(rec)
            elif p.type == "SCAN_END" and p.fields["scan_id"] == scan_id:
                end = dict(p.fields)
        return [records[i] for i in range(end["count"])], end
    finally:
        dev.close()


@pytest.mark.slow
def test_five_scans_through_an_outside_relay_are_identical_to_the_clean_scan(tmp_path):
    # the promised line: tools/faultline.py as an outside relay, 1 % flips and 0.5 % drops both
    # ways, `homing scan --port RELAY`, five times (five boards side by side: the sessions mostly
    # wait out lost frames, so they share the wall time); every file's features equal the clean
    # scan's, and every session says what it repaired.
    ref = tmp_path / "clean.json"
    proc = run_homing("scan", "-o", ref)
    assert proc.returncode == 0, proc.stderr
    clean_features = json.loads(ref.read_text())["features"]
    boards, relays, scans = [], [], []
    try:
        for k in range(1, 6):
            board = VirtualBoard()
            boards.append(board)
            relays.append(subprocess.Popen(
                [sys.executable, str(REPO / "tools" / "faultline.py"), "--device", board.start(),
                 "--flip", "0.01", "--drop", "0.005", "--seed", str(k)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
        for k, relay in enumerate(relays, 1):
            port = relay.stdout.readline().strip()
            scans.append(subprocess.Popen(
                HOMING + ["scan", "--port", port, "-o", str(tmp_path / ("faulty%d.json" % k)),
                          "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
        results = [p.communicate(timeout=180) + (p.returncode,) for p in scans]
    finally:
        for relay in relays:
            relay.terminate()
        damage = [json.loads(r.communicate(timeout=10)[1].strip().splitlines()[-1])
                  for r in relays]
        for board in boards:
            board.stop()
    for k, (out, err, rc) in enumerate(results, 1):
        assert rc == 0, err
        link = json.loads(out)["link"]  # what the session repaired
        assert link["crc"] + link["truncated"] > 0 and link["resend_requests"] > 0
        # the line really did damage this scan's bytes
        c = damage[k - 1]["to_host"]
        assert c["flipped"] + c["dropped"] > 10
        assert json.loads((tmp_path / ("faulty%d.json" % k)).read_text())["features"] == \
            clean_features


@pytest.mark.slow
def test_a_later_scan_matches_the_boards_stored_scan_and_take_scan_reports_repairs(clean):
    # a board's second scan draws fresh noise: compared record for record with what the board
    # itself holds (fetched afterwards over the clean line)

    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            first = dev.scan()  # over the clean line
        finally:
            dev.close()
        assert first["records"] == clean["records"]
        to_dev, to_host = symmetric(seed=10, flip=0.01, drop=0.005)
        with FaultLine(board.device, to_dev, to_host) as line:
            dev = Device(line.device, progress=False)
            try:
                scan, stats = take_scan(dev)
            finally:
                dev.close()
            assert line.counters()["to_host"]["flipped"] > 0
        records, end = _stored(board, stats["scan_id"], stats["features"])
        assert board.restarts == 0
    assert stats["scan_id"] == 2 and records != clean["records"]  # fresh noise: another scan
    assert len(scan.features) == len(records) == end["count"]
    assert [round(f.theta_deg * 100) for f in scan.features] == [r[0] for r in records]
    link = stats["link"]  # as `homing scan --json` prints it
    assert link["crc"] + link["truncated"] > 0 and link["seq_missing"] > 0
    assert link["resend_requests"] > 0


class _Lose:
    """Lose packets the session reads while ``lose(packet)`` says so (one frame lost in transit)."""

    def __init__(self, dev, lose):
        self.read, self.lose, self.lost = dev._read, lose, []
        dev._read = self

    def __call__(self, *wait):
        out = []
        for p in self.read(*wait):
            if self.lose(p):
                self.lost.append(p.type)
            else:
                out.append(p)
        return out


def _sent_frames(dev):
    """Record every command the session writes, decoded again (Packets)."""
    frames = []
    write = dev._write

    def recording(frame):
        frames.append(decode_frame(bytes(frame).lstrip(b"\x00")))
        write(frame)
    dev._write = recording
    return frames


def _sent_types(dev):
    """Record the type of every command the session writes (its frames decoded again)."""
    types = []
    write = dev._write

    def recording(frame):
        types.append(decode_frame(bytes(frame).lstrip(b"\x00")).code)
        write(frame)
    dev._write = recording
    return types


@pytest.mark.slow
def test_a_lost_scan_ack_does_not_start_a_second_scan(clean):
    # the SCAN's ACK and its first pass are lost until the host does something about it (asks,
    # or repeats the SCAN): a repeated SCAN would start scan 2 with fresh noise
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            sent = _sent_types(dev)

            def lose(p):
                after_scan = sent[sent.index(_T_SCAN) + 1:] if _T_SCAN in sent else None
                if after_scan:  # the host has reacted: the line is good again
                    return False
                return (p.type == "ACK" and p.fields["acked_type"] == _T_SCAN) or \
                    p.type in ("PROGRESS", "FEATURES", "SCAN_END")
            lost = _Lose(dev, lose)
            r = dev.scan()
            dev._read = lost.read
            after = dev.handshake()
        finally:
            dev.close()
    assert "ACK" in lost.lost
    # (a repeated SCAN may be sent; the board must not scan twice for it)
    # the board's scan ids go 1, 2, ...: one scan ran, and it is the one the host returned
    assert r["scan_id"] == 1 and after["last_scan_id"] == 1
    assert r["records"] == clean["records"]


@pytest.mark.slow
def test_a_lost_scan_command_is_sent_again(clean):
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            write = dev._write
            lost = []

            def lossy(frame):
                if not lost and decode_frame(bytes(frame).lstrip(b"\x00")).code == _T_SCAN:
                    lost.append(frame)  # the first SCAN never reaches the board
                    return
                write(frame)
            dev._write = lossy
            r = dev.scan()
        finally:
            dev.close()
    assert lost
    assert r["scan_id"] == 1 and r["records"] == clean["records"]


@pytest.mark.slow
def test_a_lost_scan_end_is_recovered(clean):
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            # the whole first pass of features and its SCAN_END: 3 FEATURES frames + SCAN_END
            n = [4]

            def lose(p):
                if p.type in ("SCAN_END", "FEATURES") and n[0]:
                    n[0] -= 1
                    return True
                return False
            _Lose(dev, lose)
            sent = _sent_frames(dev)
            r = dev.scan()
        finally:
            dev.close()
    assert r["records"] == clean["records"]
    # pipelined: once SCAN_END was probed for, ONE request named every missing record (all of
    # them: the first pass was lost whole), and the board answered it without another SCAN_END
    resends = [p.fields for p in sent if p.type == "RESEND" and p.fields["count"]]
    assert r["link"]["resend_requests"] == 1 and len(resends) == 1
    n = len(clean["records"])
    assert resends[0]["first"] == 0 and resends[0]["flags"] == 0
    assert sum(bin(b).count("1") for b in resends[0]["bits"]) == n


def test_the_line_sets_frame_size_and_copies():
    # byte_survival: a frame of L bytes arrives whole with s**L, so s = (whole / all)**(1/L) at
    # the mean frame length; with 3 whole and 1 damaged frames in 160 bytes (L = 40), and the
    # estimate's +0.5 / +1: s = (3.5 / 5)**(1/40). frame_plan then takes the most records k with
    # s**(16 + 18k) >= 1/2 and enough copies c for 1 - (1 - s**(16 + 18k))**c >= 0.9.
    import math

    dev = Device.__new__(Device)
    dev.bytes_in = 160
    dev.decoder = type("D", (), {"counters": {"frames_ok": 3, "crc": 1}})()
    s = (3.5 / 5) ** (1 / 40)
    assert dev.byte_survival() == pytest.approx(s)
    k = max(k for k in range(1, 14) if s ** (16 + 18 * k) >= 0.5)
    p = s ** (16 + 18 * k)
    copies = math.ceil(math.log(0.1) / math.log(1 - p))
    assert dev.frame_plan()[:2] == (k, copies)
    assert 1 < k < 13  # neither the clean line's 13 nor the worst line's 1
    clean_dev = Device.__new__(Device)
    clean_dev.bytes_in = 1000
    clean_dev.decoder = type("D", (), {"counters": {"frames_ok": 20}})()
    assert clean_dev.frame_plan() == (13, 1, 1)


@pytest.mark.slow
def test_a_repl_whose_ack_is_lost_is_confirmed_not_sent_twice():
    # the board leaves the link service after its ACK; the ACK is lost: a second REPL frame would
    # be typed at the REPL. The session asks with a Ctrl-C first, and the REPL's prompt answers.
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            _Lose(dev, lambda p: p.type == "ACK" and p.fields["acked_type"] == 0x06)
            sent = _sent_frames(dev)
            dev.repl()
        finally:
            dev.close()
        assert [p.type for p in sent] == ["REPL"]
        proc = subprocess.run([sys.executable, "-m", "mpremote", "connect", board.device,
                               "resume", "exec", "print(6 * 7)"], capture_output=True, text=True,
                              timeout=30)
    assert proc.stdout.strip() == "42"  # at the REPL, nothing typed there


@pytest.mark.slow
def test_a_board_restart_mid_scan_is_reported_and_scanned_again(clean, capsys):
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        killed, spoke = [], []

        def kill_on_progress(p):
            if p.type == "PROGRESS" and not killed:
                board._proc.kill()  # the launcher restarts the firmware behind the same device
                board._proc.wait()
                killed.append(p.fields["done"])
                return False
            # What the killed process sent before it died and the host had not read yet dies with
            # it, until the host next speaks (after its wait; the new process answers that): a
            # host slower than the virtual board would otherwise read the whole scan and never
            # learn of the restart.
            return bool(killed) and not spoke
        _Lose(dev, kill_on_progress)
        write = dev._write

        def speaking(frame):
            if killed:
                spoke.append(True)
            write(frame)
        dev._write = speaking
        try:
            r = dev.scan()
        finally:
            dev.close()
        restarts = board.restarts
    assert killed and killed[0] < 3600 and restarts == 1  # it died while turning, once
    assert "restarted during scan" in capsys.readouterr().err
    # the restarted board is a fresh board with the same rig: its first scan is the reference
    assert r["scan_id"] == 1 and r["records"] == clean["records"]


@pytest.mark.slow
def test_a_host_that_vanishes_mid_scan_leaves_the_board_ready(clean):
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        dev.send("SCAN", flags=0, sonar_step_ddeg=0, edge_threshold_q8=0, lowpass_half_width=0,
                 progress_every_ddeg=450)
        dev.close()  # gone without a word, the scan running
        dev2 = Device(board.device, progress=False)
        try:
            r = dev2.scan()
        finally:
            dev2.close()
        assert board.restarts == 0
    # scan 1 was the vanished host's (stopped, or finished unheard); this host's is scan 2
    assert r["scan_id"] == 2
    assert set_crc(r["records"]) == r["end"]["set_crc"] and len(r["records"]) == r["end"]["count"]


@pytest.mark.slow
def test_a_line_that_lets_nothing_through_fails_saying_the_link_is_bad():
    # 30 % of bytes flipped: a 12-byte command arrives whole with 0.7**12 ~ 1 %, a 38-byte INFO
    # with 0.7**38 ~ 1e-6: nothing gets through. Whether the board's damaged answers are seen
    # (then the session keeps asking for repair_s) or nothing comes back at all (then it gives up
    # after its tries' worth of waiting), the command ends by itself and says the link may be bad.
    with VirtualBoard() as board:
        first_contact(board.device).close()
        to_dev, to_host = symmetric(seed=1, flip=0.3)
        with FaultLine(board.device, to_dev, to_host) as line:
            with pytest.raises(DeviceError, match="no answer to INFO_REQ: .*the link is bad") \
                    as err:
                Device(line.device, progress=False, ack_timeout_s=0.2, repair_s=2.0)
    assert err.value.status == 1  # a device / link failure (errors.EXIT_DEVICE)


@pytest.mark.slow
def test_a_cut_line_mid_scan_is_survived(clean):
    # the line goes dead for 0.4 s now and then (cuts), pauses (stalls) and stutters (duplicated
    # bytes): still identical
    with VirtualBoard() as board:
        first_contact(board.device).close()
        to_dev = Faults(cut=0.002, cut_ms=400, stall=0.005, stall_ms=50, seed=5)
        to_host = Faults(cut=0.0005, cut_ms=400, stall=0.005, stall_ms=50, dup=0.003, seed=6)
        with FaultLine(board.device, to_dev, to_host) as line:
            dev = Device(line.device, progress=False)
            try:
                r = dev.scan()
            finally:
                dev.close()
            c = line.counters()
    assert c["to_host"]["cuts"] + c["to_device"]["cuts"] > 0 and c["to_host"]["duplicated"] > 0
    assert r["records"] == clean["records"]


def test_bench_section_counts_completed_and_wrong_scans(monkeypatch):
    # the section's bookkeeping on made-up sessions (the real ones are `homing bench`'s job):
    # level 0 gives the reference; at 1 % one scan is repaired, one has a wrong record (which
    # must be counted, not hidden), one fails

    ref = [(100 * i,) + (0,) * 8 for i in range(5)]
    wrong = list(ref)
    wrong[2] = (201,) + (0,) * 8

    def line(n):
        return {"to_host": {"bytes_in": n}, "to_device": {"bytes_in": 100}}

    runs = {0.0: [({"records": ref, "link": {"resend_requests": 0}}, None, 0.1, line(900))] * 3,
            0.01: [({"records": ref, "link": {"resend_requests": 7}}, None, 2.1, line(4000)),
                   ({"records": wrong, "link": {"resend_requests": 9}}, None, 3.1, line(5000)),
                   (None, "the link is bad", 5.0, line(300))]}

    def one(flip, seed, _timeout_s):
        return runs[flip][seed - 1]
    monkeypatch.setattr(faults, "LEVELS", (0.0, 0.01))
    monkeypatch.setattr(faults, "_one", one)
    fig = faults.run(scans=3)
    clean_level, damaged = fig["levels"]["0%"], fig["levels"]["1%"]
    assert clean_level["completed"] == clean_level["complete_without_repair"] == 3
    assert clean_level["extra_line_bytes"] == 0
    assert damaged["completed"] == 2 and damaged["wrong_features"] == 1
    assert damaged["wrong_scans"] == 1 and damaged["complete_without_repair"] == 0
    assert damaged["first_failure"] == "the link is bad"
    # medians of the two completed: (2.1 + 3.1) / 2 s, (4100 + 5100) / 2 bytes, against 0.1 s, 1000
    assert damaged["median_s"] == pytest.approx(2.6) and damaged["extra_s"] == pytest.approx(2.5)
    assert damaged["median_line_bytes"] == 4600 and damaged["extra_line_bytes"] == 3600


def test_faults_bench_gives_the_ten_percent_line_one_scan_unless_full(monkeypatch):
    # The 10 % line mostly fails after its patience: the default run spends one scan on it (a clear
    # failure or a complete scan is what it shows) with a shorter patience, the full run as many as
    # every other level, all with the session's own patience.
    calls = []

    def one(flip, seed, patience_s):
        calls.append((flip, patience_s))
        return None, "the link is bad", 0.1, {"to_host": {"bytes_in": 0}, "to_device": {"bytes_in": 0}}
    monkeypatch.setattr(faults, "LEVELS", (0.05, 0.10))
    monkeypatch.setattr(faults, "_one", one)
    fig = faults.run(scans=3)
    full, short = faults.PATIENCE_S, faults.TEN_PERCENT_PATIENCE_S
    assert short < full
    assert sorted(calls) == [(0.05, full)] * 3 + [(0.10, short)]
    assert fig["levels"]["10%"]["scans"] == 1 and fig["levels"]["10%"]["failures"] == 1
    assert fig["levels"]["10%"]["patience_s"] == short and fig["levels"]["5%"]["patience_s"] == full
    calls.clear()
    faults.run(scans=3, full=True)
    assert sorted(calls) == [(0.05, full)] * 3 + [(0.10, full)] * 3


def test_faults_bench_runs_clean_sessions_alone_and_damaged_ones_side_by_side(monkeypatch):
    # The clean level's sessions (the reference scan and the clean times) run with nothing beside
    # them; the damaged ones three at a time: a barrier of three would break (after 10 s) if they
    # ran one after the other.
    import threading

    active, seen = [0], []
    lock = threading.Lock()
    barrier = threading.Barrier(3, timeout=10.0)

    def one(flip, seed, _timeout_s):
        with lock:
            active[0] += 1
            seen.append((flip, active[0]))
        if flip > 0:
            barrier.wait()
        with lock:
            active[0] -= 1
        return None, "the link is bad", 0.1, {"to_host": {"bytes_in": 0}, "to_device": {"bytes_in": 0}}
    monkeypatch.setattr(faults, "LEVELS", (0.0, 0.01, 0.02))
    monkeypatch.setattr(faults, "_one", one)
    fig = faults.run(scans=3, at_once=3)
    assert [n for flip, n in seen if flip == 0.0] == [1, 1, 1]
    assert max(n for flip, n in seen if flip > 0) == 3
    assert fig["sessions_at_once"] == 3 and fig["sessions"] == 9
    assert fig["levels"]["1%"]["failures"] == fig["levels"]["2%"]["failures"] == 3
