"""COBS (consistent overhead byte stuffing), the link's framing: no 0x00 inside an encoded frame.

Same encoding as the board's ``firmware/wire.py``: a block that reaches 254 data bytes at the very
end of the input gets no trailing code byte. ``decode`` accepts that and the other common form
(a trailing 0x01 after a final 0xFF block) alike; ``protocol/vectors`` pins the choice.
Slicing-based (``bytes.find`` / slices, no per-byte Python loop) because the host decoder's
throughput rests on it.
"""


class CobsError(ValueError):
    """The bytes are not a valid COBS encoding (a block runs past the end, or holds a 0x00)."""


def encode(data):
    """COBS-encode ``data`` (bytes-like); the result holds no 0x00 and no delimiter."""
    data = bytes(data)
    out = bytearray()
    n = len(data)
    start = 0
    while True:
        z = data.find(0, start, start + 254)
        if z < 0:
            block = data[start:start + 254]
            if len(block) == 254:
                out.append(0xFF)
                out += block
                start += 254
                if start == n:  # a full block at the very end: no trailing code byte
                    return bytes(out)
                continue
            out.append(len(block) + 1)
            out += block
            return bytes(out)
        out.append(z - start + 1)
        out += data[start:z]
        start = z + 1


def decode(enc):
    """Decode one COBS frame (without its delimiter); raises CobsError if it is not valid COBS."""
    n = len(enc)
    if not n:
        return b""
    if enc.find(0) >= 0:
        raise CobsError("0x00 inside a COBS frame")
    # Fast path: while no block is a full 0xff block, every code byte but the first stands
    # exactly where its implied 0x00 goes - zero them in a copy and drop the first byte.
    out = bytearray(enc)
    code = enc[0]
    i = code
    while i < n:
        if code == 0xFF:
            return _decode_blocks(enc)
        out[i] = 0
        code = enc[i]
        i += code
    if i > n:
        raise CobsError("COBS block runs %d bytes past the end (truncated)" % (i - n))
    del out[0]
    return bytes(out)


def _decode_blocks(enc):
    """The general decoder (any mix of blocks, full 0xff ones included)."""
    n = len(enc)
    parts = []
    i = 0
    while i < n:
        code = enc[i]
        j = i + code
        if j > n:
            raise CobsError("COBS block runs %d bytes past the end (truncated)" % (j - n))
        parts.append(enc[i + 1:j])
        if code != 0xFF and j < n:
            parts.append(b"\x00")
        i = j
    return b"".join(parts)
