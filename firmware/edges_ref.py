"""The bytecode reference passes of ``edges`` (pure integer Python), kept apart so a board that runs
the viper passes never loads them.

``edges.EdgeDetector`` imports this module the first time a detector takes the reference path:
always on the host (CPython), on a board only with ``EDGE_VIPER`` off (or the bench's timing of the
bytecode path). The viper twins in ``edges`` must match these passes exactly (the edges tests run
both); the parameter block's layout and the bounds are ``edges``' (``params_layout()``,
``RING_MASK``, ``MAX_COUNT``).

The host's conveniences are here as well (``extract``, ``counts_shift``, ``FIELDS``; ``edges``
exports them under CPython), so that a board does not hold their code either.
"""

from array import array

if "." in __name__:  # imported as part of a package (the host imports the tree as one)
    from .edges import (DEFAULT_HALF_WIDTH, DEFAULT_MAX_FEATURES, DEFAULT_THRESHOLD_Q8, MAX_COUNT,
                        RING_MASK, EdgeDetector, _clamp, params_layout)
else:  # a board: the firmware's modules are top-level
    from edges import (DEFAULT_HALF_WIDTH, DEFAULT_MAX_FEATURES, DEFAULT_THRESHOLD_Q8, MAX_COUNT,
                       RING_MASK, EdgeDetector, _clamp, params_layout)

# the parameter block's indices (edges' layout)
(P_N, P_W, P_THR, P_SEP, P_CAP, P_CNT, P_OVF, P_MU, P_HI, P_LO, P_START, P_COUNT,
 P_SUM) = params_layout()

# The feature record's fields in order (protocol/PROTOCOL.md), for the host.
FIELDS = ("theta_cdeg", "r_mm", "g_q8", "i_l_q8", "i_r_q8", "wc_ddeg", "wm_ddeg", "wsl_ddeg",
          "wsr_ddeg")


def _clean(raw, n, p):
    """Sample at circular position p (-n <= p < 2n), clamped to 12 bits, ADC spike codes replaced.

    RP2040 erratum E11: codes 512/1536/2560/3584 ((v & 0x3FF) == 0x200) come out far more often
    than they should; a lone one would be a step of up to hundreds of counts, i.e. a false edge.
    Such a sample is replaced by the mean of its neighbours that are not spike codes.
    """
    if p < 0:
        p += n
    elif p >= n:
        p -= n
    v = raw[p]
    if v > MAX_COUNT:
        v = MAX_COUNT
    if (v & 0x3FF) == 0x200:
        l = raw[p - 1] if p > 0 else raw[n - 1]
        r = raw[p + 1] if p + 1 < n else raw[0]
        if l > MAX_COUNT:
            l = MAX_COUNT
        if r > MAX_COUNT:
            r = MAX_COUNT
        lok = (l & 0x3FF) != 0x200
        rok = (r & 0x3FF) != 0x200
        if lok and rok:
            v = (l + r) >> 1
        elif lok:
            v = l
        elif rok:
            v = r
    return v


# --- the passes (the viper twins in edges must match them exactly) ---

def ref_sum(raw, prm):
    # sum of cleaned samples over [start, start+count): <= 4095 * n, < 2**30 for n <= 262144
    n = prm[P_N]
    s = 0
    p = prm[P_START]
    for _ in range(prm[P_COUNT]):
        if p >= n:
            p -= n
        s += _clean(raw, n, p)
        p += 1
    prm[P_SUM] = s


def ref_var(raw, ring, prm):
    # sum over i of (b_q2[i] - mu_q2)**2, b_q2 = box mean in quarter counts (<= 16380, so each
    # square < 2**28); carried into hi every time lo passes 2**24, so lo < 2**29 always.
    n = prm[P_N]
    w = prm[P_W]
    h = w >> 1
    mu = prm[P_MU]
    b = 0
    for p in range(-h, h + 1):
        c = _clean(raw, n, p)
        ring[p & RING_MASK] = c
        b += c
    hi = 0
    lo = 0
    for p in range(n):
        d = (b * 8 + w) // (2 * w) - mu
        lo += d * d
        if lo >= 0x1000000:
            hi += lo >> 24
            lo &= 0xFFFFFF
        c = _clean(raw, n, p + 1 + h)
        b += c - ring[(p - h) & RING_MASK]
        ring[(p + 1 + h) & RING_MASK] = c
    prm[P_HI] = hi
    prm[P_LO] = lo


def ref_peaks(raw, ring, cand, prm):
    # D[p] = sum_{k=1..W} c[p+k] - sum_{k=1..W} c[p-k]; |D| <= 4095 * 63 < 2**18.
    n = prm[P_N]
    w = prm[P_W]
    thr = prm[P_THR]
    sep = prm[P_SEP]
    cap = prm[P_CAP]
    rs = 0
    ls = 0
    for p in range(-1 - w, w):
        c = _clean(raw, n, p)
        ring[p & RING_MASK] = c
        if p > -1:
            rs += c
        elif p < -1:
            ls += c
    dm1 = rs - ls          # D at position -1
    c = _clean(raw, n, w)  # step to position 0
    ring[w & RING_MASK] = c
    rs += c - ring[0]
    ls += ring[RING_MASK] - ring[(-1 - w) & RING_MASK]
    d0 = rs - ls
    cnt = 0
    ovf = 0
    last_j = 0
    last = 0
    for j in range(n):
        c = _clean(raw, n, j + 1 + w)
        ring[(j + 1 + w) & RING_MASK] = c
        rs += c - ring[(j + 1) & RING_MASK]
        ls += ring[j & RING_MASK] - ring[(j - w) & RING_MASK]
        dp1 = rs - ls
        m = d0 if d0 >= 0 else -d0
        a = dm1 if dm1 >= 0 else -dm1
        e = dp1 if dp1 >= 0 else -dp1
        if m >= thr and m > a and m >= e:
            slot = -1
            if cnt > 0 and j - last_j < sep:
                o = cand[4 * last + 2]
                if o < 0:
                    o = -o
                if m > o:
                    slot = last
            elif cnt < cap:
                slot = cnt
                cnt += 1
            else:
                ovf = 1
                weakest = 0
                wm = 0x3FFFFFFF
                for k in range(cap):
                    o = cand[4 * k + 2]
                    if o < 0:
                        o = -o
                    if o < wm:
                        wm = o
                        weakest = k
                if m > wm:
                    slot = weakest
            if slot >= 0:
                # stored oriented by the peak's sign, so that the strength at +2 is never negative
                # (viper reads ptr32 items zero-extended on 64-bit ports: negatives would compare
                # as huge); the sign rides in bit 0 of the position
                if d0 < 0:
                    cand[4 * slot] = 2 * j + 1
                    cand[4 * slot + 1] = -dm1
                    cand[4 * slot + 3] = -dp1
                else:
                    cand[4 * slot] = 2 * j
                    cand[4 * slot + 1] = dm1
                    cand[4 * slot + 3] = dp1
                cand[4 * slot + 2] = m
                last = slot
                last_j = j
        dm1 = d0
        d0 = dp1
    prm[P_CNT] = cnt
    prm[P_OVF] = ovf


# --- the host's conveniences (edges exports them under CPython) -----------------------------

def counts_shift(max_count):
    """Right shift that brings samples up to ``max_count`` into 12 bits (0 for a 12-bit sensor)."""
    s = 0
    while (max_count >> s) > MAX_COUNT:
        s += 1
    return s


def extract(intensity, ranges_mm, threshold_q8=DEFAULT_THRESHOLD_Q8, half_width=DEFAULT_HALF_WIDTH,
            max_features=DEFAULT_MAX_FEATURES, min_sep=0, viper=None):
    """Host convenience: the features of one scan as a list of record tuples (see module doc).

    Samples are 12-bit counts; a recording with larger values (a 16-bit sensor) is shifted right
    until it fits (``counts_shift``), as the virtual board's replay does, so both give the same
    features. Negative values count as 0.
    """
    det = EdgeDetector(len(intensity), len(ranges_mm), max_features, viper)
    ints = [_clamp(int(v), 0, 65535) for v in intensity]
    shift = counts_shift(max(ints) if ints else 0)
    raw = array("H", [v >> shift for v in ints])
    rng = array("H", [_clamp(int(v), 0, 65535) for v in ranges_mm])
    cnt = det.run(raw, rng, threshold_q8, half_width, min_sep)
    return [det.record(k) for k in range(cnt)]
