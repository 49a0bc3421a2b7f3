"""Cases of the board codec (firmware/wire.py) under the unix port: tests/test_firmware_wire.py."""

import binascii

import micropython

import cases
import wire
import wire_ref
import wire_send


def vectors(board, received):
    """Every vector through the board codec, one line each, as the test reads them:

    - ``FP <fingerprint> <CRC-32 of "123456789">``;
    - per board vector ``[name, type, seq, args, extra]`` (wire_send): ``B:<name> <frame hex>``,
      the frame the Sender wrote with the heap locked;
    - per received vector ``[name, frame hex]``: ``R:<name>;<statuses>;<type>;<seq>;<code>;
      <fields>;<crc_errors>,<cobs_errors>,<runts>,<oversize>``, the frame fed in 3-byte pieces
      with the heap locked (the statuses of the frames to act on), then the command decoded.
    """
    lines = []
    out = bytearray(300)
    n_out = [0]

    def write(buf, n):
        for i in range(n):
            out[i] = buf[i]
        n_out[0] = n

    tx = wire.Sender(write)
    c = wire.Crc32()
    c.update(b'123456789', 0, 9)
    lines.append('FP %d %d' % (wire.FINGERPRINT, c.value()))
    for name, t, seq, args, extra in board:
        w = wire_send.prepare(wire, t, extra)
        micropython.heap_lock()
        wire_send.send(wire, tx, t, seq, args, w)
        micropython.heap_unlock()
        lines.append(name + ' ' + binascii.hexlify(memoryview(out)[:n_out[0]]).decode())
    ev_status = bytearray(4)

    def feed_all(rx, data):
        # feed in 3-byte pieces, recording each frame the caller must act on (no allocation)
        used = 0
        ev_n = 0
        while used < len(data):
            k = 3 if len(data) - used > 3 else len(data) - used
            used += rx.feed(data, used, k)
            if rx.status >= 0 and ev_n < 4:
                ev_status[ev_n] = rx.status
                ev_n += 1
        return ev_n

    for name, frame_hex in received:
        rx = wire.Receiver()
        data = binascii.unhexlify(frame_hex)
        # under heap_lock: the receive path; the command decoder (may allocate) runs after
        micropython.heap_lock()
        ev_n = feed_all(rx, data)
        micropython.heap_unlock()
        cmd = rx.command() if ev_n and ev_status[0] == 0 else (-1, ())
        lines.append(name + ';' + ','.join([str(x) for x in ev_status[:ev_n]])
                     + ';%d;%d;%d;' % (rx.type, rx.seq, cmd[0])
                     + ','.join([str(x) for x in (cmd[1] or ())])
                     # crc_errors, cobs_errors, runts, oversize (RX_COUNTS)
                     + ';%d,%d,%d,%d' % (rx.counts[1], rx.counts[4], rx.counts[3], rx.counts[2]))
    return lines


def viper_twins(trials=60, seed=12345):
    """Random buffers (bytearray and bytes sources, odd offsets, every third a run of non-zero
    bytes) through the viper twins and the plain-Python reference (CRC, COBS, copy): [trials that
    agree, the COBS encoder in use is the viper twin]. A disagreement stops the case, naming it."""
    state = [seed]

    def rnd():
        state[0] = (state[0] * 1103515245 + 12345) & 0x7FFFFFFF
        return state[0] >> 8

    ok = 0
    for trial in range(trials):
        n = rnd() % 300
        nonzero = trial % 3 == 0
        src = bytearray((rnd() % 255 + 1) if nonzero else (rnd() % 256) for _ in range(n))
        if trial % 2:
            src = bytes(src)
        a = bytearray(320)
        b = bytearray(320)
        ka = wire_ref.cobs_encode(src, n, a)
        kb = wire._cobs_encode_v(src, n, b)
        if not (ka == kb and a == b):
            raise ValueError("cobs differs in trial %d" % trial)
        off = rnd() % (n + 1)
        sa = wire.array("H", (0xFFFF, 0xFFFF))
        sb = wire.array("H", (0xFFFF, 0xFFFF))
        wire_ref.crc_update(sa, src, off, n - off)
        wire._crc_update_v(sb, src, off, n - off)
        if sa != sb:
            raise ValueError("crc differs in trial %d" % trial)
        da = bytearray(320)
        db = bytearray(320)
        wire_ref.copy(da, 7, src, off, n - off)
        wire._copy_v(db, 7, src, off, n - off)
        if da != db:
            raise ValueError("copy differs in trial %d" % trial)
        ok += 1
    return [ok, wire._cobs_encode is wire._cobs_encode_v]


def receive_garbage(data_hex):
    """The bytes fed to one Receiver with the heap locked: [the type of each command it delivered
    (at most 64), some count but frames_ok rose]."""
    data = binascii.unhexlify(data_hex)
    rx = wire.Receiver()
    got = bytearray(64)

    def run():
        used = 0
        k = 0
        n = len(data)
        while used < n:
            used += rx.feed(data, used, n - used)
            if rx.status == 0 and k < 64:
                got[k] = rx.type
                k += 1
        return k

    micropython.heap_lock()
    k = run()
    micropython.heap_unlock()
    return [list(got[:k]), sum(rx.counts) - rx.counts[0] > 0]  # the counts but frames_ok


if __name__ == "__main__":
    cases.main(globals())
