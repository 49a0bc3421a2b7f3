"""The checked raw-REPL copy that flashing falls back to on a damaged line
(host/omnihoming/rig/rawline.py), against the virtual board's real MicroPython REPL on a clean
line: what it changes only changes when the command arrived exactly, and every step is safe to run
twice. (Through the fault line it takes tens of seconds: that is measured by hand, not here.)
"""

import hashlib

import pytest

from omnihoming.link.ports import first_contact
from omnihoming.rig import rawline
from omnihoming.rig.virtual import VirtualBoard


@pytest.fixture(scope="module")
def line():
    with VirtualBoard() as board:
        dev = first_contact(board.device)
        dev.repl()
        dev.close()
        rl = rawline.RawLine(board.device, deadline_s=60).open()
        try:
            rl.enter()
            yield rl
        finally:
            rl.close()


def test_nothing_sent_is_one_bit_flip_from_leaving_the_raw_repl_or_executing():
    # 0x02 leaves the raw REPL, 0x04 executes (soft reset on an empty line): the characters one
    # flipped bit away from them are B " (0x42, 0x22) and D $ (0x44, 0x24)
    unsafe = {c for c in range(256) for bit in range(8) if c ^ (1 << bit) in (0x02, 0x04)
              and 0x20 <= c < 0x7F}
    assert unsafe == set(b'BD"$') == rawline._UNSAFE
    with pytest.raises(ValueError):
        rawline.RawLine("/dev/null", 1).ask("print(\"x\")", lambda o: True)


@pytest.mark.slow
def test_a_file_arrives_whole_through_new_and_rename_and_renaming_twice_keeps_it(line):
    data = bytes(range(256)) * 3 + b"tail"  # 772 bytes: several chunks
    digest = hashlib.sha256(data).hexdigest()
    line.write("t.bin.new", data)
    assert line.sha256("t.bin.new") == digest
    assert line.sha256("t.bin") == ""  # not there yet: nothing replaced before the rename
    line.rename_new(["t.bin"])
    line.rename_new(["t.bin"])  # its answer lost, sent again: the file must stay
    assert line.sha256("t.bin") == digest and line.sha256("t.bin.new") == ""


@pytest.mark.slow
def test_a_command_that_arrived_damaged_changes_nothing(line):
    # a chunk whose CRC does not match what arrived (as after a flipped data byte) is refused
    line.write("u.bin", b"good bytes")
    out = line.ask("_o('u.bin',%d)" % rawline._crc(b"u.bim"), lambda o: True)
    assert out.strip() == "bad"  # the name arrived as another one: not opened (not truncated)
    crc = rawline._crc(b"evil", 0)
    out = line.ask("_w(0,'%s',%d)" % (b"evik".hex(), crc), lambda o: True)
    assert out.strip() == "bad"
    assert line.sha256("u.bin") == hashlib.sha256(b"good bytes").hexdigest()


@pytest.mark.slow
def test_a_command_slower_than_the_quiet_wait_is_not_stopped_by_its_own_retry(line):
    # the raw REPL says OK at once and answers when the command is done; a command that runs
    # longer than the 0.12 s of quiet an exchange waits for (a slow board compiling the helpers)
    # was stopped by the next try's Ctrl-C, every time alike: on a clean line, every exchange
    # "damaged". Once OK has come the exchange waits for the end
    before = (line.exchanges, line.unanswered, line.garbled)
    out = line.ask("import time;time.sleep_ms(500);print(6*7)", lambda o: o.strip() == "42",
                   tries=3)
    assert out is not None and out.strip() == "42"
    assert (line.exchanges, line.unanswered, line.garbled) == (before[0] + 1,) + before[1:]
