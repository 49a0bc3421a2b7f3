"""`homing flash` on a virtual board: mpy-cross + mpremote over the board's pty, for real."""

import hashlib
import re
import shutil

import pytest

from omnihoming.errors import DeviceError
from omnihoming.fw import FIRMWARE_DIR
from omnihoming.link import schema
from omnihoming.link.session import Device
from omnihoming.link.codec import encode_frame
from omnihoming.rig.flash import BootStopped, clean_frame, flash
from omnihoming.rig.image import build_image
from omnihoming.rig.virtual import VirtualBoard


@pytest.fixture
def board(tmp_path):
    b = VirtualBoard(board_dir=tmp_path / "board")
    b.start()
    yield b
    b.stop()


def _firmware_copy(tmp_path, patch):
    """A copy of the firmware tree whose config reports firmware 0.1.<patch>."""
    tree = tmp_path / "fw-src"
    shutil.copytree(FIRMWARE_DIR, tree, ignore=shutil.ignore_patterns("__pycache__"))
    config = tree / "config.py"
    text, n = re.subn(r"FW_PATCH = const\(\d+\)", "FW_PATCH = const(%d)" % patch, config.read_text())
    assert n == 1, "config.py no longer defines FW_PATCH the way this test changes it"
    config.write_text(text)
    return tree


@pytest.mark.slow
def test_flash_copies_only_what_changed_and_the_board_runs_it(board, tmp_path):
    tree = _firmware_copy(tmp_path, patch=42)
    first = flash(board.device, firmware_dir=tree)
    # Only config.py differs from the factory image the board booted with.
    assert first.updated == ["config.mpy"]
    assert "main.py" in first.up_to_date and first.verified
    # After the reset the board runs the flashed file, not the source tree.
    assert first.info["firmware"] == "0.1.42"
    staged = tmp_path / "stage"
    build_image("virtual", staged, tree)
    on_board = (board.board_dir / "config.mpy").read_bytes()
    assert hashlib.sha256(on_board).digest() == hashlib.sha256((staged / "config.mpy").read_bytes()).digest()

    second = flash(board.device, firmware_dir=tree)
    assert second.updated == [] and sorted(second.up_to_date) == sorted(first.updated + first.up_to_date)
    assert second.info["firmware"] == "0.1.42"


@pytest.mark.slow
def test_flash_removes_a_source_module_that_would_shadow_the_image(board, tmp_path):
    # An old source install: a config.py beside config.mpy is imported instead of the .mpy.
    old = _firmware_copy(tmp_path, patch=7) / "config.py"
    shutil.copyfile(old, board.board_dir / "config.py")
    report = flash(board.device)
    assert report.removed_shadows == ["config.py"]
    assert not (board.board_dir / "config.py").exists()
    # Had the shadow survived, the reset board would report 0.1.7.
    assert report.info["firmware"] == "0.1.0"


def test_rp2040_image_is_armv6m_and_carries_board_json(tmp_path):
    files = build_image("rp2040", tmp_path)
    names = {str(p) for p in files}
    assert "boards/rp2040/board.json" in names and "main.py" in names
    assert not any(n.startswith("boards/virtual/") for n in names)
    # .mpy header: byte 0 'M', byte 1 version 6, byte 2 flags, byte 3 small-int bits; the arch
    # lives in the high nibble of byte 2 (py/persistentcode.h: MP_NATIVE_ARCH_ARMV6M = 4).
    # Only files with native/viper code record an arch; edges.py has the viper fast path.
    header = (tmp_path / "edges.mpy").read_bytes()[:4]
    assert header[0] == ord("M") and header[1] == 6
    assert header[2] >> 2 == 4


@pytest.mark.slow
def test_a_board_running_another_schema_build_is_reflashed_without_a_power_cycle(tmp_path):
    # Firmware of another schema build carries another fingerprint: this host and that board
    # refuse each other's frames. Flashing must still reach its REPL and fix it.
    tree = tmp_path / "other-build"
    shutil.copytree(FIRMWARE_DIR, tree, ignore=shutil.ignore_patterns("__pycache__"))
    wire = tree / "wire.py"
    text = wire.read_text()
    line = "FINGERPRINT = const(0x%02X)" % schema.FINGERPRINT
    assert line in text, "wire.py's fingerprint line changed; update this test"
    wire.write_text(text.replace(line, "FINGERPRINT = const(0x%02X)" % (schema.FINGERPRINT ^ 1)))
    board = VirtualBoard(board_dir=tmp_path / "board", firmware_dir=tree)
    board.start()
    try:
        with pytest.raises(DeviceError, match="another link protocol build"):
            Device(board.device, silence_s=2.0)
        said = []
        report = flash(board.device, say=said.append)
        assert any("another link build" in line for line in said)
        assert "wire.mpy" in report.updated and report.verified
        with Device(board.device) as dev:  # the handshake passes: same build as this host now
            assert dev.info["board"] == "virtual"
    finally:
        board.stop()


def test_the_first_frames_after_a_reset_hold_no_ctrl_c_byte():
    # a frame's CRC and sequence bytes are as good as random: over 300 sequence numbers some
    # INFO_REQ frames hold a 0x03 (each byte is 0x03 with p = 1/256, ~10 bytes a frame), which a
    # board that still takes Ctrl-C during its boot would stop at; the one flashing sends has none
    frames = [encode_frame("INFO_REQ", s) for s in range(1, 301)]
    assert any(0x03 in f for f in frames)
    seq, frame = clean_frame(lambda s: encode_frame("INFO_REQ", s))
    assert 0x03 not in b"\x00" + frame and frame == encode_frame("INFO_REQ", seq)
    # the first seq with a 0x03, asked as the start: the next clean one is taken
    bad = next(s for s in range(1, 301) if 0x03 in frames[s - 1])
    seq2, frame2 = clean_frame(lambda s: encode_frame("INFO_REQ", s), first=bad)
    assert seq2 > bad and 0x03 not in frame2


@pytest.mark.slow
def test_a_board_whose_boot_stops_is_said_to_be_at_the_repl_not_behind_a_damaged_line(board, tmp_path):
    # the flashed main.py raises before serving: the board restarts into MicroPython's REPL. The
    # files were verified over a clean line, so flashing says the boot stopped, and does not copy
    # everything again through the checked path (which is for a line that damaged frames)
    tree = _firmware_copy(tmp_path, patch=3)
    main = tree / "main.py"
    text = main.read_text()
    assert 'if __name__ == "__main__":\n    run()' in text
    main.write_text(text.replace('if __name__ == "__main__":\n    run()',
                                 'if __name__ == "__main__":\n    raise OSError("stops here")'))
    said = []
    with pytest.raises(BootStopped) as caught:
        flash(board.device, firmware_dir=tree, say=said.append)
    msg = str(caught.value)
    assert "REPL" in msg and "boot stopped" in msg and "damaged nothing" in msg
    assert not any("raw REPL" in s for s in said), said
