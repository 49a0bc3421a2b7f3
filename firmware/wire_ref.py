"""The plain-Python byte loops of ``wire`` (CRC-32 update, COBS encode, copy): the reference its
viper twins are checked against, kept apart so that a board, which runs the viper twins, never
loads their bytecode; and CPython's ``stream_writer``.

``wire`` uses these loops under CPython (the host); under MicroPython only the tests import this
module, to compare the twins with it (tests/test_firmware_wire.py).
"""


def crc_update(state, buf, off, n):
    """CRC-32 over buf[off:off+n] on ``state`` = [lo16, hi16] (before the final xor), bit by bit
    (reflected polynomial 0xEDB88320 in halves: see ``wire``)."""
    lo = state[0]
    hi = state[1]
    for i in range(off, off + n):
        lo ^= buf[i]
        for _ in range(8):
            if lo & 1:
                lo = ((lo >> 1) | ((hi & 1) << 15)) ^ 0x8320
                hi = (hi >> 1) ^ 0xEDB8
            else:
                lo = (lo >> 1) | ((hi & 1) << 15)
                hi >>= 1
    state[0] = lo
    state[1] = hi


def cobs_encode(src, n, dst):
    """COBS of src[0:n] into dst (no delimiter); returns its length (``wire.cobs_encode_into``)."""
    code_i = 0
    o = 1
    code = 1
    last = n - 1
    for i in range(n):
        b = src[i]
        if b:
            dst[o] = b
            o += 1
            code += 1
            if code != 0xFF:
                continue
            if i == last:
                dst[code_i] = 0xFF
                return o
        dst[code_i] = code
        code_i = o
        o += 1
        code = 1
    dst[code_i] = code
    return o


def copy(dst, doff, src, soff, n):
    """dst[doff:doff+n] = src[soff:soff+n], element by element (no slice)."""
    for i in range(n):
        dst[doff + i] = src[soff + i]


def stream_writer(stream):
    """``wire.stream_writer`` for a CPython stream: a memoryview slice per write (a MicroPython
    stream takes ``write(buf, off, n)`` instead)."""
    w = stream.write

    def write(buf, n):
        mv = memoryview(buf)
        off = 0
        while off < n:
            k = w(mv[off:n])
            off += n - off if k is None else k
    return write
