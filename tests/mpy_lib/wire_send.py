"""A board vector's frame reproduced with the board's Sender (firmware/wire.py), under CPython and
under the unix port alike: tests/test_firmware_wire.py (CPython) and cases_wire.py (MicroPython).

A vector is given as ``(type, seq, args, extra)``: the packet's type name, its sequence number, the
call's integer arguments in the Sender's order, and what the call takes beside them (FEATURES: the
records, each 9 ints; SCAN_END: the records its CRC covers; RAW: the samples; LOG: the text).
``prepare`` builds what the call needs from ``extra``; ``send`` makes the call, allocating nothing
(it runs under ``micropython.heap_lock()`` on the unix port). The module imports no firmware: the
caller gives it ``wire``.
"""

from array import array

#: the byte offset of the records in FEATURES' buffer: the Sender honours an offset
FEATURES_OFFSET = 18
#: the samples' offset in RAW's array
RAW_OFFSET = 2


def prepare(wire, t, extra):
    """What the call of type ``t`` takes beside its integers, built from ``extra``."""
    size = wire.FEATURE_SIZE
    if t == "FEATURES":
        recs = bytearray(size * (len(extra) + 1))
        for i, r in enumerate(extra):
            wire.pack_feature_into(recs, FEATURES_OFFSET + size * i, tuple(r))
        return recs
    if t == "SCAN_END":
        crec = bytearray(size * len(extra))
        for i, r in enumerate(extra):
            wire.pack_feature_into(crec, size * i, tuple(r))
        return crec, wire.Crc32()
    if t == "RAW":
        return array('H', [0] * RAW_OFFSET + list(extra))
    if t == "LOG":
        return extra.encode()
    return None


def send(wire, tx, t, seq, a, w):
    """The Sender's call for a packet of type ``t`` with sequence number ``seq``, integers ``a`` and
    what ``prepare`` made (``w``)."""
    tx.seq = seq
    if t == "INFO":
        tx.info(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12])
    elif t == "ACK":
        tx.ack(a[0], a[1], a[2])
    elif t == "NAK":
        tx.nak(a[0], a[1], a[2])
    elif t == "PROGRESS":
        tx.progress(a[0], a[1], a[2], a[3])
    elif t == "FEATURES":
        tx.features(a[0], a[1], w, FEATURES_OFFSET, a[2])
    elif t == "SCAN_END":
        crec, crc = w
        crc.reset()
        crc.update(crec, 0, len(crec))
        tx.scan_end(a[0], a[1], crc, a[2], a[3], a[4], a[5], a[6], a[7], a[8])
    elif t == "RAW":
        tx.raw(a[0], a[1], a[2], w, RAW_OFFSET, a[3])
    elif t == "ERROR":
        tx.error(a[0], a[1], a[2])
    elif t == "LOG":
        tx.log(a[0], w)
    elif t == "POSE":
        tx.pose(a[0], a[1], a[2], a[3])
    else:
        raise ValueError("no Sender call for %s" % t)
