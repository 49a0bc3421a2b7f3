"""Flashing: compile the firmware with mpy-cross, copy it with mpremote, verify, reset, check INFO.

The same path serves a real RP2040 board and the virtual board (whose filesystem is a directory):

1. identify the board (INFO over the link; ``--board`` when it cannot answer, e.g. a board that only
   runs MicroPython's REPL yet) and hand the port back to the REPL (the REPL command);
2. build the image: every firmware module compiled by ``mpy-cross`` for the board's architecture
   (``main.py`` stays source, as boards run ``main.py``), plus the board's data files
   (``boards/<kind>/*.json``);
3. copy it with ``mpremote fs cp``, which skips every file whose SHA-256 already matches and prints
   ``Up to date`` — so flashing twice is harmless and the second time copies nothing;
4. verify every file with ``mpremote fs sha256sum`` against the image;
5. reset the board so that it runs the flashed files, and wait for it to answer INFO.

After the reset the host speaks first only in frames that hold no 0x03 byte (their sequence
numbers chosen for it): a board whose firmware still took Ctrl-C during its boot (one flashed
before the firmware turned it off from main.py's first line) would stop at the REPL on one. A board
that restarts into the REPL instead of its firmware is said to have stopped at boot — its files are
verified and the line clean, so nothing is copied again through the checked path, which is for a
line that damaged frames.
"""

import hashlib
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import serial

from omnihoming.errors import BadInput, DeviceError
from omnihoming.fw import BOARD_BY_PLATFORM, FIRMWARE_DIR
from omnihoming.link import cobs
from omnihoming.link.codec import encode_frame, frame_fault, raw_frame
from omnihoming.link.schema import BOARD_KINDS, TYPE_CODES
from omnihoming.link.session import AtRepl, CannotOpen, Device, at_repl
from omnihoming.rig.image import MARCH, build_image
from omnihoming.rig.rawline import copy_image

#: How each kind is reset so that main.py runs again from the flashed files. The virtual board's
#: launcher restarts the MicroPython process when it exits (host/omnihoming/rig/virtual.py); a real board
#: is hard-reset (a soft reset from the raw REPL would skip main.py).
RESET_CODE = {"virtual": "import sys; sys.exit()", "rp2040": "import machine; machine.reset()"}

_MPREMOTE_TIMEOUT_S = 120


class BootStopped(DeviceError):
    """The board restarted into MicroPython's REPL, not into its firmware: the boot stopped."""


def clean_frame(build, first=1):
    """``build(seq)`` → the on-wire frame, for the first seq from ``first`` whose bytes (with the
    leading delimiter) hold no 0x03: the byte a booting board may take for Ctrl-C."""
    seq = first
    while True:
        frame = build(seq)
        if 0x03 not in frame:
            return seq, frame
        seq += 1


@dataclass
class FlashReport:
    """What a flash did: files updated and up to date, verification, the INFO after the reset."""

    port: str
    board: str
    updated: list = field(default_factory=list)
    up_to_date: list = field(default_factory=list)
    removed_shadows: list = field(default_factory=list)
    verified: bool = False
    info: dict = field(default_factory=dict)

    def as_dict(self):
        return {"port": self.port, "board": self.board, "updated": self.updated,
                "up_to_date": self.up_to_date, "removed_shadows": self.removed_shadows,
                "verified": self.verified, "info": self.info}


def mpremote(port, args, cwd=None):
    """Run ``mpremote connect PORT resume ARGS…``; return its stdout lines or raise DeviceError."""
    cmd = [sys.executable, "-m", "mpremote", "connect", port, "resume"] + list(args)
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True,
                              timeout=_MPREMOTE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise DeviceError("mpremote did not finish within %d s on %s" % (_MPREMOTE_TIMEOUT_S, port)) from None
    if proc.returncode != 0:
        detail = (proc.stderr or proc.stdout).strip().splitlines()
        raise DeviceError("mpremote failed on %s: %s" % (port, detail[-1] if detail else "exit %d" % proc.returncode))
    return proc.stdout.splitlines()


def _chain(commands):
    """mpremote runs several commands in one connection when they are joined by '+'."""
    out = []
    for i, command in enumerate(commands):
        if i:
            out.append("+")
        out.extend(command)
    return out


def _identify(port, board, say, seen=None):
    """Board kind from INFO (then hand the port to the REPL), or from ``board`` when INFO is silent.

    A board running firmware of another schema build (another fingerprint, or version) is handed
    back to the REPL in its own terms (:func:`_hand_back_other_build`), so it can always be
    reflashed without a power cycle.
    """
    try:
        with Device(port, silence_s=2.0, progress=False) as dev:
            kind = dev.info["board"]
            if board and board != kind:  # refused while the board still runs its firmware
                raise BadInput("--board %s, but the board on %s says it is %s (drop --board)"
                               % (board, port, kind))
            if seen is not None:
                seen["damaged"] = _line_check(dev)
            dev.repl()
        say("board answers INFO: %s; port handed to the REPL" % kind)
    except CannotOpen:
        raise  # nothing to identify or hand back: the message names the port and why
    except AtRepl:
        kind = _kind_at_repl(port)
        say("board is at MicroPython's REPL (%s); flashing it through the REPL" % kind)
        if board and board != kind:
            raise BadInput("--board %s, but the board on %s runs MicroPython for %s (drop --board)"
                           % (board, port, kind)) from None
        return kind
    except DeviceError as exc:
        other = _hand_back_other_build(port)
        if other is not None:
            version, fingerprint, kind = other
            kind = kind or board
            say("board runs another link build (version %d, fingerprint 0x%02x); port handed to "
                "the REPL in its terms" % (version, fingerprint))
            if kind is None:
                raise DeviceError("the board on %s runs another link build and did not say what "
                                  "board it is: give --board virtual|rp2040" % port) from None
        elif not board:
            raise DeviceError("the board on %s does not answer the link (%s); if it runs only "
                              "MicroPython's REPL, give --board virtual|rp2040" % (port, exc)) from None
        else:
            say("no link answer (%s); flashing as --board %s through the REPL" % (exc, board))
            return board
    if board and board != kind:
        raise BadInput("--board %s, but the board says it is %s" % (board, kind))
    return kind


#: ``sys.platform`` of MicroPython on each board kind: the firmware's own table (main.py).
_PLATFORM_KIND = BOARD_BY_PLATFORM


def _kind_at_repl(port):
    """The kind of a board sitting at MicroPython's REPL, from its ``sys.platform``."""
    lines = mpremote(port, ["exec", "import sys; print('platform', sys.platform)"])
    platform = next((ln.split()[1] for ln in lines if ln.startswith("platform ") and
                     len(ln.split()) > 1), None)
    if platform not in _PLATFORM_KIND:
        raise DeviceError("the board on %s is at MicroPython's REPL on platform %r, which this "
                          "host has no firmware for (known: %s)"
                          % (port, platform, ", ".join(sorted(_PLATFORM_KIND))))
    return _PLATFORM_KIND[platform]


def _frames_from(port, frame, wait_s, heard=None):
    """Send ``frame``; the CRC-valid decoded frames the board sends back within ``wait_s``
    (``heard``: a bytearray that gets every byte that came back)."""
    out = []
    try:
        with serial.Serial(port, baudrate=115200, timeout=0.05, exclusive=True) as ser:
            ser.reset_input_buffer()
            ser.write(b"\x00" + frame)
            data = b""
            deadline = time.monotonic() + wait_s
            while time.monotonic() < deadline:
                got = ser.read(4096)
                if heard is not None:
                    heard += got
                data += got
                *chunks, data = data.split(b"\x00")
                for chunk in chunks:
                    try:
                        raw = cobs.decode(chunk)
                    except cobs.CobsError:
                        continue
                    if frame_fault(raw) is None:
                        out.append(raw)
                if out:
                    return out
    except (serial.SerialException, OSError):
        pass
    return out


def _hand_back_other_build(port, wait_s=1.5):
    """Send REPL to a board whose firmware speaks another schema build; → (version, fingerprint,
    kind or None), or None when the board sends no CRC-valid frame at all.

    Every build keeps the header layout, the codes and empty payloads of INFO_REQ (0x01) and REPL
    (0x06), and the first six bytes of INFO (PROTOCOL.md "Versioning"): so the board's version and
    fingerprint are read off the header of whatever it answers (its NAK of our INFO_REQ), then
    INFO_REQ and REPL are sent with those, and the board kind is INFO's sixth byte.
    """
    frames = _frames_from(port, clean_frame(lambda s: encode_frame("INFO_REQ", s))[1], wait_s)
    if not frames:
        return None
    version, fingerprint = frames[0][0], frames[0][1]
    kind = None
    info_req = clean_frame(lambda s: raw_frame(TYPE_CODES["INFO_REQ"], s, version=version,
                                               fingerprint=fingerprint))[1]
    for raw in _frames_from(port, info_req, wait_s):
        if raw[2] == TYPE_CODES["INFO"] and len(raw) >= 5 + 6 + 4:  # board_kind: payload byte 5
            kind = BOARD_KINDS.get(raw[5 + 5])
    repl = clean_frame(lambda s: raw_frame(TYPE_CODES["REPL"], s, version=version,
                                           fingerprint=fingerprint))[1]
    acked = _frames_from(port, repl, wait_s)
    if not any(raw[2] == TYPE_CODES["ACK"] for raw in acked):
        raise DeviceError("the board on %s runs another link build (version %d, fingerprint 0x%02x) "
                          "and did not take the REPL command" % (port, version, fingerprint))
    return version, fingerprint, kind


def flash(port, board=None, say=lambda msg: None, wait_info_s=15.0, firmware_dir=FIRMWARE_DIR):
    """Flash the firmware tree ``firmware_dir`` to the board on ``port``; return a FlashReport.

    Raises DeviceError when the board cannot be reached, copied to or verified.
    """
    seen = {}
    kind = _identify(port, board, say, seen)
    report = FlashReport(port=port, board=kind)
    with tempfile.TemporaryDirectory(prefix="omnihoming-image-") as staging:
        files = build_image(kind, staging, firmware_dir)
        say("image: %d files compiled for %s (-march=%s)" % (len(files), kind, MARCH[kind]))
        if seen.get("damaged"):
            say("the link damaged %d frames: copying through the raw REPL, every exchange checked"
                % seen["damaged"])
            return _flash_checked(port, kind, staging, files, report, say, wait_info_s)
        try:
            _copy_and_verify(port, staging, files, report, say)
        except DeviceError as exc:
            # mpremote trusts the line; on a damaged one it fails (and may leave a file half
            # written): copy again, every exchange checked, each file replaced only when whole
            say("%s; copying again through the raw REPL, every exchange checked" % exc)
            report.updated, report.up_to_date, report.removed_shadows = [], [], []
            return _flash_checked(port, kind, staging, files, report, say, wait_info_s)

        try:
            mpremote(port, ["exec", "--no-follow", RESET_CODE[kind]])
            say("reset; waiting for the board to answer INFO")
            report.info = _wait_info(port, wait_info_s)
        except BootStopped:
            raise  # the files are verified, the line clean: copying again would change nothing
        except DeviceError as exc:  # the reset or INFO lost on a damaged line: check and reset
            say("%s; checking the files and resetting through the raw REPL" % exc)
            return _flash_checked(port, kind, staging, files, report, say, wait_info_s)
    return report


def _copy_and_verify(port, staging, files, report, say):
    """mpremote: prepare the directories, copy what changed, verify every file's SHA-256."""
    dirs = sorted({str(p.parent) for p in files if str(p.parent) != "."},
                  key=lambda d: d.count("/"))
    # A module.py left on the board would shadow the module.mpy we copy (MicroPython tries .py
    # first), so an old source install must not survive a flash.
    shadows = [str(p.with_suffix(".py")) for p in files if p.suffix == ".mpy"]
    prepare = ("import os\nfor d in %r:\n try:\n  os.mkdir(d)\n except OSError:\n  pass\n"
               "removed = []\nfor f in %r:\n try:\n  os.remove(f)\n  removed.append(f)\n"
               " except OSError:\n  pass\nprint('removed', removed)\n" % (dirs, shadows))
    lines = mpremote(port, _chain([["exec", prepare]] +
                                   [["fs", "cp", str(p), ":" + str(p)] for p in files]),
                      cwd=staging)
    for line in lines:
        if line.startswith("removed ["):
            report.removed_shadows = [s.strip(" '") for s in line[9:-1].split(",") if s.strip()]
    up_to_date = {line.split(":", 1)[1].strip() for line in lines if line.startswith("Up to date:")}
    for p in files:
        (report.up_to_date if str(p) in up_to_date else report.updated).append(str(p))
    for name in report.updated:
        say("updated     %s" % name)
    for name in report.up_to_date:
        say("Up to date  %s" % name)

    # Verify: the board's SHA-256 of every file equals the image's.
    lines = mpremote(port, _chain([["fs", "sha256sum", ":" + str(p)] for p in files]))
    remote = {}
    current = None
    for line in lines:
        if line.startswith("sha256sum :"):
            current = line[len("sha256sum :"):].strip()
        elif current is not None and len(line.strip()) == 64:
            remote[current] = line.strip()
            current = None
    bad = [str(p) for p in files
           if remote.get(str(p)) != hashlib.sha256((Path(staging) / p).read_bytes()).hexdigest()]
    if bad:
        raise DeviceError("verification failed for %s: the board's copy differs from the image"
                          % ", ".join(bad))
    report.verified = True
    say("verified %d files (SHA-256)" % len(files))


def _line_check(dev, answers=8):
    """Frames the line damaged while the board answered INFO ``answers`` more times (about 300
    bytes back: a line that damages 1 % of bytes shows it all but certainly, a clean one takes
    milliseconds) — mpremote is only trusted with a line that damaged none."""
    for _ in range(answers):
        dev.request("INFO_REQ", answer=("INFO",))
    report = dev.link_report()
    return report.get("crc", 0) + report.get("truncated", 0) + report.get("runt", 0)


def _flash_checked(port, kind, staging, files, report, say, wait_info_s):
    """The copy, verification and reset of ``flash`` for a damaged line (``rig/rawline.py``)."""
    def hand_back():
        with Device(port, silence_s=2.0, progress=False) as dev:
            dev.repl()

    line, report.updated, report.up_to_date = copy_image(port, staging, files, say,
                                                         hand_back=hand_back)
    try:
        for name in report.updated:
            say("updated     %s" % name)
        for name in report.up_to_date:
            say("Up to date  %s" % name)
        report.verified = True
        say("verified %d files (SHA-256)" % len(files))
        line.reset(RESET_CODE[kind])
    finally:
        line.close()
    say("reset; waiting for the board to answer INFO")
    report.info = _wait_info(port, max(wait_info_s, 30.0))
    return report


def _wait_info(port, timeout_s):
    """INFO from a board that was just reset: first a frame with no 0x03 until the firmware's
    link answers anything (a NAK will do), then the session's own INFO. Raises BootStopped when the
    board answers as MicroPython's REPL instead."""
    deadline = time.monotonic() + timeout_s
    last = None
    probe = clean_frame(lambda s: encode_frame("INFO_REQ", s))[1]
    heard = bytearray()
    while time.monotonic() < deadline:
        if not _frames_from(port, probe, 1.0, heard):
            if at_repl(bytes(heard[-512:])):
                raise BootStopped(
                    "%s: the board restarted into MicroPython's REPL instead of its firmware: the "
                    "boot stopped (the files are verified; the line damaged nothing). See why with "
                    "mpremote connect %s exec \"import main; main.boot()\"" % (port, port))
            last = "no frame came back"
            time.sleep(0.1)  # (the port may be gone while the board restarts)
            continue
        try:
            with Device(port, silence_s=2.0, progress=False) as dev:
                return dict(dev.info)
        except DeviceError as exc:
            last = exc
            time.sleep(0.3)
    raise DeviceError("the board did not answer INFO within %.0f s after flashing (%s)" % (timeout_s, last))
