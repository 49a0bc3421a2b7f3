"""The virtual board end to end: ``homing board`` behind a pty, ``homing scan`` / ``homing info``,
the factory image and flashed files, REPL hand-back with mpremote, and the device session's
failure modes (silent, vanished, mismatched board)."""

import json
import os
import pty
import signal
import subprocess
import sys
import threading
import time
import tty
from pathlib import Path

import pytest

from conftest import FIRMWARE_DIR, run_homing

from omnihoming.bench import firmware
from omnihoming.errors import BadInput, DeviceError
from omnihoming.link import FINGERPRINT, codec, encode_frame
from omnihoming.link.ports import first_contact
from omnihoming.link.session import Device, _runs, set_crc
from omnihoming.rig import connect
from omnihoming.rig.image import FACTORY_STAMP, image_sources
from omnihoming.rig.virtual import VirtualBoard, parse_heap, parse_pose
from omnihoming.scanfile import Feature, Scan, extract_features, load_scan, save_scan

BIN = Path(sys.executable).parent
DEFAULT_WORLD = FIRMWARE_DIR / "boards" / "virtual" / "worlds" / "default.json"


@pytest.fixture
def cli_board(tmp_path):
    """``homing board`` as a user runs it; yields (device path, process)."""
    proc = subprocess.Popen([str(BIN / "homing"), "board", "--dir", str(tmp_path / "board")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    device = proc.stdout.readline().strip()
    try:
        yield device, proc
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


@pytest.mark.slow
def test_homing_board_then_scan_gives_an_omniscan_file_with_the_boards_features(cli_board, tmp_path):
    device, proc = cli_board
    assert device.startswith("/dev/")
    info = run_homing("info", "--port", device, "--json")
    assert info.returncode == 0, info.stderr
    doc = json.loads(info.stdout)
    assert (doc["board"], doc["samples_per_rev"], doc["fingerprint"]) == ("virtual", 3600, FINGERPRINT)
    assert doc["has_scan"] is False

    out = tmp_path / "scan.json"
    r = run_homing("scan", "--port", device, "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    stats = json.loads(r.stdout)
    scan = load_scan(out)
    assert json.loads(out.read_text())["format"] == "omniscan/1"
    assert len(scan.features) == stats["features"] >= 10
    assert scan.intensity is None  # features only, unless --raw
    # the default world's target place (worlds/default.json "places.target")
    target = json.loads(DEFAULT_WORLD.read_text())["places"]["target"]
    assert scan.true_position_mm() == (round(target[0]), round(target[1]))
    assert all(0 <= f.theta_deg < 360 and 0 <= f.r_mm <= 10000 for f in scan.features)
    # the time-of-flight bound (the firmware's promise): a scan within 1.1 x the flight time
    assert stats["scan_ms"] <= 1.1 * stats["tof_limit_ms"]

    raw_out = tmp_path / "raw.json"
    r = run_homing("scan", "--port", device, "-o", str(raw_out), "--raw")
    assert r.returncode == 0, r.stderr
    raw = load_scan(raw_out)
    assert len(raw.intensity) == 3600 and len(raw.ranges_mm) == 360
    # the board's features are those of its own raw profiles (edges.py run on the host)

    # (compared as written: the file keeps 4 decimals)
    assert [f.to_dict() for f in extract_features(raw)] == [f.to_dict() for f in raw.features]
    assert json.loads(run_homing("info", "--port", device, "--json").stdout)["last_scan_id"] == 2

    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0
    assert "Traceback" not in err


@pytest.mark.slow
def test_embedded_default_board_for_info_and_scan(tmp_path):
    info = run_homing("info", "--json")
    assert info.returncode == 0, info.stderr
    assert json.loads(info.stdout)["board"] == "virtual"
    out = tmp_path / "s.json"
    r = run_homing("scan", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert len(load_scan(out).features) >= 10


@pytest.mark.slow
def test_factory_image_is_compiled_and_flashed_files_are_what_runs(tmp_path):
    board_dir = tmp_path / "board"
    with VirtualBoard(board_dir=board_dir) as board:
        files = sorted(str(p.relative_to(board_dir)) for p in board_dir.rglob("*")
                       if p.is_file() and p.suffix in (".py", ".mpy"))
        # every module compiled except main.py, and no other board's drivers
        expect = sorted("main.py" if str(p) == "main.py" else str(p.with_suffix(".mpy"))
                        for p in image_sources())
        assert files == expect
        assert "config.mpy" in files and not any("rp2040" in f for f in files)
        assert (board_dir / FACTORY_STAMP).exists()
        dev = Device(board.device)
        assert dev.info["firmware"] == "0.1.0"
        # hand the port to the REPL, "flash" a config with another patch level, reset
        dev.repl()
        dev.close()
        patched = tmp_path / "config.py"
        patched.write_text((FIRMWARE_DIR / "config.py").read_text()
                           .replace("FW_PATCH = const(0)", "FW_PATCH = const(7)"))
        subprocess.run([str(BIN / "mpy-cross"), "-march=x64", "-o", str(tmp_path / "config.mpy"),
                        str(patched)], check=True)
        mp = [str(BIN / "mpremote"), "connect", board.device, "resume"]
        r = subprocess.run(mp + ["exec", "print(6 * 7)"], capture_output=True, text=True, timeout=30)
        assert r.stdout.strip() == "42", r.stderr
        r = subprocess.run(mp + ["cp", str(tmp_path / "config.mpy"), ":config.mpy", "+",
                                 "exec", "--no-follow", "import sys; sys.exit()"],
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        deadline = time.monotonic() + 20
        while board.restarts < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert board.restarts == 1
        with Device(board.device) as dev2:
            assert dev2.info["firmware"] == "0.1.7"  # the flashed file, not the source tree
    assert board_dir.exists()  # a --dir board keeps its filesystem
    # started again, the board keeps what was flashed (no factory image over it)
    with VirtualBoard(board_dir=board_dir) as board:
        with Device(board.device) as dev3:
            assert dev3.info["firmware"] == "0.1.7"


@pytest.mark.slow
@pytest.mark.parametrize("heap", ["16K", "32K"])
def test_a_board_that_cannot_boot_says_why(heap):
    # the firmware's own error, as bad input (the heap given cannot hold it), without waiting out
    # the boot time. 32K is an RP2040-class heap, and still too small here: on the x64 unix port the
    # firmware's and the simulator's bytecode live in the GC heap, so boot + scan need 91K (fig: firmware.heap.min_heapsize_k_boot_and_scan);
    # boot alone fails at 64K too. An RP2040
    # also loads its .mpy code into RAM: homing bench, section rp2040, heap.
    with pytest.raises(BadInput, match="firmware did not start: MemoryError.*--heap %s is too small" % heap):
        with connect.board("virtual", boot_s=30.0, heap=heap):
            pass


@pytest.mark.slow
def test_scan_with_a_128k_heap():
    with VirtualBoard(heap="128K") as board:
        dev = first_contact(board.device)
        r = dev.scan()
        assert len(r["records"]) >= 10
        assert r["end"]["heap_peak"] < 128 * 1024


@pytest.mark.slow
def test_same_arguments_same_first_scan():
    # reproducible rigs: a fresh board started with the same arguments gives the same first scan
    results = []
    for _ in range(2):
        with VirtualBoard(seed=5) as board:
            dev = first_contact(board.device)
            results.append(dev.scan()["records"])
            dev.close()
    assert results[0] == results[1]


# --- the device session's failure modes -----------------------------------------------------------

def _pty():
    master, slave = pty.openpty()
    tty.setraw(slave)
    return master, slave, os.ttyname(slave)


@pytest.mark.slow
def test_a_silent_board_is_a_device_error_not_a_hang():
    master, slave, path = _pty()
    try:
        with pytest.raises(DeviceError, match="no answer to INFO_REQ"):
            Device(path, ack_timeout_s=0.2, retries=2)
    finally:
        os.close(master)
        os.close(slave)


@pytest.mark.slow
def test_a_board_of_another_schema_build_is_refused_by_name():
    master, slave, path = _pty()
    stop = threading.Event()

    def answer():  # a board whose frames carry another fingerprint
        while not stop.is_set():
            try:
                os.read(master, 4096)
            except OSError:
                return
            os.write(master, codec.raw_frame(0x82, 0, bytes([1, 0, 0, 8]), fingerprint=FINGERPRINT ^ 0x55))

    t = threading.Thread(target=answer, daemon=True)
    t.start()
    try:
        with pytest.raises(DeviceError, match="another link protocol build"):
            Device(path, ack_timeout_s=0.3, retries=2)
    finally:
        stop.set()
        os.close(slave)
        os.close(master)


@pytest.mark.slow
def test_a_vanished_board_is_a_device_error():
    board = VirtualBoard()
    board.start()

    dev = first_contact(board.device)
    board.stop()
    with pytest.raises(DeviceError):
        dev.scan()
    dev.close()


@pytest.mark.slow
def test_bad_board_arguments_are_bad_input(tmp_path):
    with pytest.raises(BadInput):
        parse_heap("32Q")
    assert parse_heap("32K") == 32768
    for bad in ("1,2,3,4", "1", "inf,0", "1,2,nan"):
        with pytest.raises(BadInput):
            parse_pose(bad)
    assert parse_pose("670,-120.4") == (670, -120, None)
    assert parse_pose("670,-120,-90") == (670, -120, 270.0)  # headings wrap into [0, 360)
    r = run_homing("board", "--world", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    # a sonar step the board cannot honour (0.3 is finer than 0.5 degree; 7 does not divide 360)
    for step in ("0.3", "7"):
        r = run_homing("scan", "-o", str(tmp_path / "x.json"), "--sonar-step", step)
        assert r.returncode == 2 and "--sonar-step" in r.stderr
    r = run_homing("board", "--dir", str(tmp_path / "b"), "--heap", "12Q")
    assert r.returncode == 2 and "--heap" in r.stderr


def test_resend_runs_and_set_crc():
    assert _runs([0, 1, 2, 5, 7, 8]) == [(0, 3), (5, 1), (7, 2)]
    # CRC-32 of no records is 0; of one all-zero 18-byte record it is zlib's value for 18 zeros
    import zlib

    assert set_crc([]) == 0
    assert set_crc([(0,) * 9]) == zlib.crc32(bytes(18))


@pytest.mark.slow
def test_replayed_raw_scan_gives_the_hosts_own_features(tmp_path):
    # A recorded raw scan replayed through the board (--replay): the replay sensors return the
    # recording's samples exactly (same 0.1 / 1 degree steps), so the board's features must be
    # the host's extraction from the same file, record for record.

    with VirtualBoard(seed=3) as board:
        dev = first_contact(board.device)
        result = dev.scan()
        intensity = dev.raw(result["scan_id"], 0, 3600)
        ranges = dev.raw(result["scan_id"], 1, 360)
        dev.close()

    recorded = tmp_path / "recorded.json"
    save_scan(recorded, Scan(intensity=intensity, ranges_mm=ranges))
    with VirtualBoard(replay=recorded) as board:
        dev = first_contact(board.device)
        replayed = dev.scan()
        assert dev.raw(replayed["scan_id"], 0, 3600) == intensity
        dev.close()

    host = extract_features(load_scan(recorded))
    assert [Feature.from_record(r) for r in replayed["records"]] == host
    assert replayed["records"] == result["records"]  # the same profile, the same features


@pytest.mark.slow
def test_bench_firmware_figures_meet_their_targets(monkeypatch):
    # the firmware's promises: feature-mode wire bytes <= 10 % of the raw profiles; simulated scan
    # duration <= 1.1 x the time-of-flight limit. Both are counts, not timings.

    monkeypatch.setenv("HOMING_BENCH_CACHE", "off")  # counted now, not read from an earlier bench
    fig = firmware.run(quick=True)
    assert fig["processing_per_scan"]["same_features"] is True  # bytecode == viper == host
    assert fig["wire_bytes_per_scan"]["features_over_raw"] <= 0.10
    # raw profiles: 3600 + 360 u16 samples = 7920 payload bytes at least
    assert fig["wire_bytes_per_scan"]["raw_profiles"] > 7920
    assert fig["scan_duration"]["scan_over_tof"] <= 1.1
    assert fig["scan_duration"]["tof_limit_ms"] == 20991  # 360 x 58309 us (see test_firmware_*)
    assert fig["heap"]["peak_during_scan_bytes"] > 0
    # the RP2040 section: the per-step Python work is a bounded count (a window of 360 steps of a
    # scan on the fakes) and its estimate fits the step period (2466 µs at 1350 steps/s)
    rp = fig["rp2040"]
    assert rp["per_step"]["window_steps"] == 360
    assert 0 < rp["per_step"]["bytecodes"] < 600 and rp["per_step"]["hardware_calls"] < 30
    assert rp["time_estimate"]["step_period_us"] == 2466
    assert rp["time_estimate"]["work_within_step_period"] is True
    assert rp["scan_on_the_fakes"]["stepper_gaps"] == 0
    # with the chip's cost of the Python work charged (tests/mpy_lib/chipcost.py): a revolution
    # within 1.1 x the time-of-flight limit, no lost step, the motor's queue never dry
    m = rp["scan_modelled"]
    assert m["scan_over_tof"] <= 1.1 and m["lost_steps"] == 0 and m["fault"] is None
    assert m["stepper_gaps"] == 0 and m["late_step_intervals"] == 0
    assert rp["scan_on_the_fakes"]["tsl1401_violations"] == 0
    # the heap by module adds up to the firmware's figure
    h = rp["heap"]
    assert sum(h["x64_by_module_bytes"].values()) == h["x64_firmware_bytes"] > 0
    # what a scanning RP2040 holds: the drivers and the link, not the build-time modules (unloaded
    # after the build) nor the edge detector's bytecode reference passes (loaded only without viper)
    held = h["armv6m_mpy_bytes_by_module"]
    assert {"wire", "edges", "scanner", "service", "boards.rp2040.tsl1401"} <= set(held)
    assert not {"edges_ref", "boards.rp2040.builder", "boards.rp2040.ramp"} & set(held)
    assert h["armv6m_mpy_bytes"] == sum(held.values())


@pytest.mark.slow
def test_mpremote_soft_reset_keeps_the_board_at_the_repl_like_a_real_one():
    # On a board, Ctrl-D at the raw REPL soft-resets without running main.py; the launcher does
    # the same (a new process straight into the raw REPL). sys.exit() then resets into main.py.

    mp = [str(BIN / "mpremote"), "connect"]
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        dev.repl()
        dev.close()
        r = subprocess.run(mp + [board.device, "resume", "soft-reset"], capture_output=True,
                           text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        assert board.restarts == 1
        r = subprocess.run(mp + [board.device, "resume", "exec", "import sys; print('main' in sys.modules)"],
                           capture_output=True, text=True, timeout=30)
        assert r.stdout.strip() == "False"  # a fresh process that did not run main.py
        r = subprocess.run(mp + [board.device, "resume", "exec", "--no-follow", "import sys; sys.exit()"],
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        dev = first_contact(board.device)
        assert dev.info["board"] == "virtual" and board.restarts == 2
        dev.close()


@pytest.mark.slow
def test_a_scan_left_running_by_an_earlier_session_is_stopped_for_the_new_one():
    # realtime: the orphaned scan takes seconds, so it is still turning when the new session asks
    # (sonar once per revolution keeps this test short: 1.8 s of stepping per revolution)

    with VirtualBoard(realtime=True) as board:
        # INFO_REQs in the board's input before it is up, as first_contact's tries leave them
        # while a loaded machine boots it: answered after first_contact has its INFO, they must
        # not be taken for the answer to a later INFO_REQ (status: not scanning) - here or in
        # the next session
        fd = os.open(board.device, os.O_RDWR | os.O_NOCTTY)
        os.write(fd, encode_frame("INFO_REQ", 1) + encode_frame("INFO_REQ", 2))
        os.close(fd)
        dev = first_contact(board.device)
        dev._write(encode_frame("SCAN", 900, flags=0, sonar_step_ddeg=3600, edge_threshold_q8=0,
                                lowpass_half_width=0, progress_every_ddeg=0))
        assert dev.handshake()["status"] & 1
        dev.close()  # the session ends with its scan running
        dev = Device(board.device)
        assert dev.info["status"] & 1  # scanning
        result = dev.scan(sonar_step_ddeg=3600)
        assert result["scan_id"] == 2 and result["end"]["pings"] == 1
        dev.close()


@pytest.mark.slow
def test_a_board_keeps_its_identity_across_starts_and_another_board_has_another(tmp_path):
    # INFO's board_id: drawn by the launcher once per board directory (virtual_rig.json), so the
    # same directory started again is the same board, and a second directory another board
    ids = []
    for d in ("one", "one", "two"):
        with VirtualBoard(board_dir=tmp_path / d) as board:
            dev = first_contact(board.device)
            try:
                ids.append(dev.info["board_id"])
                assert dev.board_id == dev.info["board_id"]
            finally:
                dev.close()
    assert ids[0] == ids[1] != ids[2]
    assert all(0 < i < 1 << 30 for i in ids)


@pytest.mark.slow
def test_a_reset_board_is_the_same_board_to_the_session(tmp_path):
    # the process behind the device restarts (a reset): the session's next INFO is the same board,
    # so the session goes on; its board_id is the launcher's, not the process's
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        try:
            before = dev.info["board_id"]
            board._proc.terminate()  # the launcher starts it again, like a hard reset
            deadline = time.monotonic() + 60
            while board.restarts == 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            assert board.restarts == 1
            after = dev.handshake()
        finally:
            dev.close()
    assert after["board_id"] == before
