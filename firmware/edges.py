"""Vertical-edge features from a 360-degree intensity profile and a sonar profile (paper, section 2.3).

Integer arithmetic only, so the board and the host (which imports this very file under CPython) give
the same features bit for bit. The steps, as docs/METHOD.md ("Features") reads the paper:

1. low-pass: a circular box filter of W = 2h+1 samples (after replacing RP2040 ADC spike codes);
2. scaling: zero mean / unit deviation of the low-passed profile (mean and sigma in Q4 counts,
   sigma by integer square root) -- applied to the threshold and to each feature's attributes
   instead of to every sample, so no normalised working copy of the profile is ever stored;
3. first-order derivative: D[i] = B[i+h+1] - B[i-h-1], the difference of two adjacent boxes (the
   derivative of the box-filtered profile over one filter width, i.e. of a triangular low-pass);
4. features: local maxima of |D| above the threshold, at least ``min_sep`` samples apart, located to
   a fraction of a step by a parabola through |D| at i-1, i, i+1.

Feature records are tuples in the wire's units (protocol/PROTOCOL.md "Feature record")::

    (theta_cdeg, r_mm, g_q8, i_l_q8, i_r_q8, wc_ddeg, wm_ddeg, wsl_ddeg, wsr_ddeg)

The board uses ``EdgeDetector`` (every buffer preallocated; ``run`` fills ``records``, an
``array('i')`` of RECORD_LEN ints per feature). The host uses ``extract(...)`` -> list of tuples
(defined in ``edges_ref.py`` and exported here under CPython only: a board never holds it).
The per-sample loops have a ``@micropython.viper`` twin used under MicroPython beside their bytecode
reference (``edges_ref.py``, loaded only by a detector that runs without viper, so a board on the
viper path does not hold it in RAM); every value in them
is bounded well inside 32 bits (see the bounds beside each pass), so viper (64-bit ints on the unix
port, 32-bit on the board) and the reference give identical results.
"""

import sys
from array import array

try:
    from micropython import const
except ImportError:  # CPython (the host runs this module on recorded scans)
    def const(x):
        return x

_MPY = sys.implementation.name == "micropython"
if _MPY:
    import micropython

# --- units of a feature record: the protocol's (PROTOCOL.md "Feature record"). The host defines them
# in its units module; a board imports no host code, so they are literals here, checked equal to it.
#: theta_cdeg / THETA_PER_DEG = degrees (0.01 degree units, 0..35999).
THETA_PER_DEG = const(100)
#: g_q8, i_l_q8, i_r_q8 / Q8_ONE = sigma units (g: sigma of the low-passed profile per degree).
Q8_ONE = const(256)
#: wc/wm/wsl/wsr_ddeg / W_PER_DEG = degrees (0.1 degree units).
W_PER_DEG = const(10)
#: r_mm is millimetres, 0 = no echo. (The field names: ``FIELDS``, on the host.)
RECORD_LEN = const(9)
F_THETA = const(0)
F_R = const(1)
F_G = const(2)
F_IL = const(3)
F_IR = const(4)
F_WC = const(5)
F_WM = const(6)
F_WSL = const(7)
F_WSR = const(8)

# --- defaults (the SCAN packet may override threshold and half width) ------------------------------
#: Low-pass half width h in samples: W = 9 samples = 0.9 degree at 0.1 degree steps. Wide enough
#: that 12-bit ADC noise (~2 counts rms) gives |D| noise of ~10 counts against ~W*contrast for a
#: real edge; narrow enough that the derivative spans 1 degree, so edges 1 degree apart resolve.
#: Homing on 96 generated scene pairs (host omnihoming.evaluation.scenes.generate_pairs(96, 30000), fuzzy
#: mode, position error median / 90th percentile): h = 2, 3, 4: 10.8-10.9 / 35-36 mm; h = 6: 12.4 /
#: 44 mm; h = 8: 11.3 / 41 mm. 4 is the widest (most noise-robust) of the equally good ones.
DEFAULT_HALF_WIDTH = const(4)
#: Edge threshold on |dI/dtheta| in Q8 sigma per degree (64 = 0.25 sigma/degree). With W = 9 a
#: fully resolved step of c sigma gives |g| ~ c sigma/degree, so this keeps steps of >= 0.25 sigma:
#: on the default world it gives 20-40 features, while shading along walls and ADC noise stay far
#: below it (tests/test_firmware_virtual_world.py: default world, plain room). Homing on the same 96 pairs
#: as above is flat from 8 to 64 (median 10.1-10.9 mm, p90 35-37 mm) and worse above (48 pairs:
#: 128 -> p90 60 mm, 256 -> 77 mm): 64 is the highest threshold before accuracy drops, keeping the
#: fewest features (less to send and match) and the widest margin over noise.
DEFAULT_THRESHOLD_Q8 = const(64)
#: Regions of constant range (the protocol's too, as the units above: the tolerance gives w_c its
#: meaning): a sonar sample belongs to the region of the feature's sample while it is within
#: max(RCD_TOL_MM, RCD_TOL_PERMILLE of that range) of it: 60 mm is ~4 sigma of the sonar's range
#: noise at 2 m, and 4 % covers the noise growing with range. Homing on the 96 pairs above
#: (median / p90): (30 mm, 2 %) 11.6 / 37 mm; (60, 4 %) 10.9 / 35; (120, 8 %) 12.3 / 38;
#: (240, 16 %) 14.9 / 37.
RCD_TOL_MM = const(60)
RCD_TOL_PERMILLE = const(40)
#: A profile whose low-passed deviation is below 4 counts (Q4: 64) has no edges: ADC noise after
#: the low-pass is < 1 count rms, so normalising such a profile would only amplify noise.
MIN_SIGMA_Q4 = const(64)
#: Largest half width (the ring of cleaned samples holds 2W+2 <= 128 samples).
MAX_HALF_WIDTH = const(31)
#: Raw samples are 12-bit counts; larger values are clamped (bounds every sum below).
MAX_COUNT = const(4095)
DEFAULT_MAX_FEATURES = const(64)

RING_MASK = const(127)
# params array layout shared by the viper passes and the reference passes (edges_ref.py takes it
# from params_layout(): module-private consts here, so a board keeps no global for them)
_P_N = const(0)       # samples per revolution
_P_W = const(1)       # filter width W = 2h+1
_P_THR = const(2)     # threshold on |D| (raw box-sum units)
_P_SEP = const(3)     # minimum separation of two features, samples
_P_CAP = const(4)     # candidate capacity
_P_CNT = const(5)     # out: candidates found
_P_OVF = const(6)     # out: 1 if candidates had to be dropped for lack of room
_P_MU = const(7)      # in: mean of the profile, Q2 counts
_P_HI = const(8)      # out: sum of squares, high part (units of 2**24)
_P_LO = const(9)      # out: sum of squares, low part (< 2**24)
_P_START = const(10)  # in: first position of a sum
_P_COUNT = const(11)  # in: number of samples of a sum
_P_SUM = const(12)    # out: the sum
_P_LEN = const(13)

# EdgeDetector's integer state: one array('i') (``_geo``) at these indices, not an attribute each
# (an instance's attribute table is reallocated as it fills, leaving the smaller ones behind as
# holes; a board makes its detector late in the boot)
_G_N = const(0)        # samples per scan
_G_MAXF = const(1)     # feature capacity
_G_CAP = const(2)      # candidate capacity: max features + 16 (the tidy-up may still drop some)
_G_T_NUM = const(3)    # theta_cdeg = position * t_num / t_den
_G_T_DEN = const(4)
_G_E_NUM = const(5)    # e_num / e_den = 8 n / 45 reduced (see run)
_G_E_DEN = const(6)
_G_K1 = const(7)       # W (W + 1) of the last run
_G_COUNT = const(8)    # features of the last run
_G_MEAN = const(9)     # mean of the last run's low-passed profile, Q4 counts
_G_LEN = const(10)


def params_layout():
    """The parameter block's indices for the reference passes (edges_ref.py), in the order
    N, W, THR, SEP, CAP, CNT, OVF, MU, HI, LO, START, COUNT, SUM."""
    return (_P_N, _P_W, _P_THR, _P_SEP, _P_CAP, _P_CNT, _P_OVF, _P_MU, _P_HI, _P_LO, _P_START,
            _P_COUNT, _P_SUM)


# --- viper twins (MicroPython only; identical arithmetic, the spike cleaning inlined) ---------------

if _MPY:
    @micropython.viper
    def _vip_clean(raw_obj, n: int, p: int) -> int:
        raw = ptr16(raw_obj)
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
            if (l & 0x3FF) != 0x200:
                if (r & 0x3FF) != 0x200:
                    v = (l + r) >> 1
                else:
                    v = l
            elif (r & 0x3FF) != 0x200:
                v = r
        return v

    # The loops below inline _vip_clean's fast path (a sample that is not a spike code) and call
    # it only for spike codes: a call per sample would cost more than the rest of the loop.

    @micropython.viper
    def _vip_sum(raw_obj, prm_obj):
        raw = ptr16(raw_obj)
        prm = ptr32(prm_obj)
        n = prm[_P_N]
        s = 0
        p = prm[_P_START]
        k = prm[_P_COUNT]
        while k > 0:
            k -= 1
            if p >= n:
                p -= n
            v = raw[p]
            if v > MAX_COUNT or (v & 0x3FF) == 0x200:
                v = int(_vip_clean(raw_obj, n, p))
            s += v
            p += 1
        prm[_P_SUM] = s

    @micropython.viper
    def _vip_var(raw_obj, ring_obj, prm_obj):
        raw = ptr16(raw_obj)
        ring = ptr16(ring_obj)
        prm = ptr32(prm_obj)
        n = prm[_P_N]
        w = prm[_P_W]
        h = w >> 1
        mu = prm[_P_MU]
        b = 0
        p = 0 - h
        while p <= h:
            c = int(_vip_clean(raw_obj, n, p))
            ring[p & RING_MASK] = c
            b += c
            p += 1
        hi = 0
        lo = 0
        w2 = 2 * w
        p = 0
        while p < n:
            d = (b * 8 + w) // w2 - mu
            lo += d * d
            if lo >= 0x1000000:
                hi += lo >> 24
                lo &= 0xFFFFFF
            q = p + 1 + h
            if q >= n:
                q -= n
            c = raw[q]
            if c > MAX_COUNT or (c & 0x3FF) == 0x200:
                c = int(_vip_clean(raw_obj, n, q))
            b += c - ring[(p - h) & RING_MASK]
            ring[(p + 1 + h) & RING_MASK] = c
            p += 1
        prm[_P_HI] = hi
        prm[_P_LO] = lo

    @micropython.viper
    def _vip_peaks(raw_obj, ring_obj, cand_obj, prm_obj):
        raw = ptr16(raw_obj)
        ring = ptr16(ring_obj)
        cand = ptr32(cand_obj)
        prm = ptr32(prm_obj)
        n = prm[_P_N]
        w = prm[_P_W]
        thr = prm[_P_THR]
        sep = prm[_P_SEP]
        cap = prm[_P_CAP]
        rs = 0
        ls = 0
        p = -1 - w
        while p < w:
            c = int(_vip_clean(raw_obj, n, p))
            ring[p & RING_MASK] = c
            if p > -1:
                rs += c
            elif p < -1:
                ls += c
            p += 1
        dm1 = rs - ls
        c = int(_vip_clean(raw_obj, n, w))
        ring[w & RING_MASK] = c
        rs += c - ring[0]
        ls += ring[RING_MASK] - ring[(-1 - w) & RING_MASK]
        d0 = rs - ls
        cnt = 0
        ovf = 0
        last_j = 0
        last = 0
        j = 0
        while j < n:
            q = j + 1 + w
            if q >= n:
                q -= n
            c = raw[q]
            if c > MAX_COUNT or (c & 0x3FF) == 0x200:
                c = int(_vip_clean(raw_obj, n, q))
            ring[(j + 1 + w) & RING_MASK] = c
            rs += c - ring[(j + 1) & RING_MASK]
            ls += ring[j & RING_MASK] - ring[(j - w) & RING_MASK]
            dp1 = rs - ls
            m = d0 if d0 >= 0 else 0 - d0
            a = dm1 if dm1 >= 0 else 0 - dm1
            e = dp1 if dp1 >= 0 else 0 - dp1
            if m >= thr and m > a and m >= e:
                slot = -1
                if cnt > 0 and j - last_j < sep:
                    o = cand[4 * last + 2]
                    if o < 0:
                        o = 0 - o
                    if m > o:
                        slot = last
                elif cnt < cap:
                    slot = cnt
                    cnt += 1
                else:
                    ovf = 1
                    weakest = 0
                    wm = 0x3FFFFFFF
                    k = 0
                    while k < cap:
                        o = cand[4 * k + 2]
                        if o < 0:
                            o = 0 - o
                        if o < wm:
                            wm = o
                            weakest = k
                        k += 1
                    if m > wm:
                        slot = weakest
                if slot >= 0:
                    if d0 < 0:
                        cand[4 * slot] = 2 * j + 1
                        cand[4 * slot + 1] = 0 - dm1
                        cand[4 * slot + 3] = 0 - dp1
                    else:
                        cand[4 * slot] = 2 * j
                        cand[4 * slot + 1] = dm1
                        cand[4 * slot + 3] = dp1
                    cand[4 * slot + 2] = m
                    last = slot
                    last_j = j
            dm1 = d0
            d0 = dp1
            j += 1
        prm[_P_CNT] = cnt
        prm[_P_OVF] = ovf


def _reference():
    """The reference passes (edges_ref.py), imported the first time a detector runs without viper:
    a board on the viper path never holds their bytecode."""
    if "." in __name__:  # imported as part of a package (the host imports the tree as one)
        from . import edges_ref
    else:  # a board: the firmware's modules are top-level
        import edges_ref
    return edges_ref


def isqrt(x):
    """floor(sqrt(x)) for 0 <= x < 2**30, by bits (no floats; small ints on a 32-bit board)."""
    if x <= 0:
        return 0
    r = 0
    bit = 1 << 28   # the largest power of 4 below 2**30
    while bit > x:
        bit >>= 2
    while bit:
        if x >= r + bit:
            x -= r + bit
            r = (r >> 1) + bit
        else:
            r >>= 1
        bit >>= 2
    return r


def _rdiv(num, den):
    """num / den rounded half away from zero (den > 0), identical on CPython and MicroPython."""
    if num >= 0:
        return (num + den // 2) // den
    return -((-num + den // 2) // den)


def _clamp(v, lo, hi):
    return lo if v < lo else (hi if v > hi else v)


def _gcd(a, b):
    while b:
        a, b = b, a % b
    return a


def half_width_fits(half_width, n):
    """Whether a low-pass half width can run on an ``n``-sample profile (``run`` refuses others):
    at most MAX_HALF_WIDTH (32-bit bounds above), and the filter and derivative span (4h + 4
    samples) within one revolution."""
    return 0 < half_width <= MAX_HALF_WIDTH and 4 * half_width + 4 <= n


def work_arrays(max_features=DEFAULT_MAX_FEATURES):
    """A detector's arrays for ``max_features`` features: (records, candidates, gaps, ring,
    parameters), as ``EdgeDetector(..., arrays=)`` takes them. They do not depend on the profiles'
    sizes, so a board makes them once at boot, before its heap fragments (main.reserve)."""
    cap = max_features + 16   # room for candidates that the tidy-up may still drop
    return (array("i", bytes(4 * RECORD_LEN * max_features)), array("i", bytes(16 * cap)),
            array("h", bytes(2 * cap)),           # gap means, clamped to +-32767
            array("H", bytes(2 * (RING_MASK + 1))),   # cleaned samples <= MAX_COUNT
            array("i", bytes(4 * _P_LEN)))


class EdgeDetector:
    """Preallocated edge detector for ``n_samples`` intensity and ``n_ranges`` sonar samples.

    ``run(intensity, ranges, threshold_q8, half_width)`` returns the feature count and leaves the
    records in ``records`` (RECORD_LEN ints each, in increasing theta). ``intensity`` and ``ranges``
    are ``array('H')`` (or any int sequences on the reference path). ``run`` allocates nothing:
    every intermediate stays a small int on a 32-bit board for n_samples <= 7200, n_ranges <= 3600 and
    half widths up to MAX_HALF_WIDTH (larger boards still compute exactly, with long ints). The ``viper`` fast
    path is used under MicroPython unless ``viper=False``. ``arrays``: ``work_arrays(max_features)``
    made earlier (used by one detector at a time; others are made here).
    """

    def __init__(self, n_samples=3600, n_ranges=360, max_features=DEFAULT_MAX_FEATURES, viper=None,
                 arrays=None):
        if n_samples < 16 or n_samples > 65536:
            raise ValueError("invalid sample count: %d" % n_samples)
        if n_ranges < 1 or n_ranges > 36000:
            raise ValueError("invalid range count: %d" % n_ranges)
        if max_features < 1 or max_features > 4096:
            raise ValueError("invalid feature capacity: %d" % max_features)
        geo = array("i", bytes(4 * _G_LEN))
        self._geo = geo
        geo[_G_N] = n_samples
        self.n_ranges = n_ranges
        geo[_G_MAXF] = max_features
        self.use_viper = _MPY if viper is None else (bool(viper) and _MPY)
        self._ref = None if self.use_viper else _reference()
        geo[_G_CAP] = max_features + 16   # room for candidates that the tidy-up may still drop
        if arrays is None or len(arrays[0]) != RECORD_LEN * max_features:
            arrays = work_arrays(max_features)
        self.records, self._cand, self._gap_q8, self._ring, self._prm = arrays
        g = _gcd(36000, n_samples)
        geo[_G_T_NUM] = 36000 // g   # theta_cdeg = position * t_num / t_den
        geo[_G_T_DEN] = n_samples // g
        # g_q8 = u * e_num / (e_den * sigma_q4) where
        # u = D * 64 / (W (W+1)) (see run); e_num / e_den = 8 n / 45 reduced (640 / 1 at n = 3600)
        g = _gcd(8 * n_samples, 45)
        geo[_G_E_NUM] = 8 * n_samples // g
        geo[_G_E_DEN] = 45 // g
        geo[_G_K1] = 90
        self.sigma_q4 = 0          # sigma of the low-passed profile, Q4 counts (last run)
        self.overflow = False      # more edges than max_features (the weakest were dropped)

    def _sum(self, raw, start, count):
        prm = self._prm
        prm[_P_START] = start
        prm[_P_COUNT] = count
        if self.use_viper:
            _vip_sum(raw, prm)
        else:
            self._ref.ref_sum(raw, prm)
        return prm[_P_SUM]

    def run(self, intensity, ranges, threshold_q8=DEFAULT_THRESHOLD_Q8,
            half_width=DEFAULT_HALF_WIDTH, min_sep=0):
        """Detect the edges of one scan; returns the number of records written to ``records``."""
        geo = self._geo
        n = geo[_G_N]
        if len(intensity) != n:
            raise ValueError("intensity has %d samples, expected %d" % (len(intensity), n))
        if len(ranges) != self.n_ranges:
            raise ValueError("ranges has %d samples, expected %d" % (len(ranges), self.n_ranges))
        if threshold_q8 <= 0:
            threshold_q8 = DEFAULT_THRESHOLD_Q8
        if half_width <= 0:
            half_width = DEFAULT_HALF_WIDTH
        if not half_width_fits(half_width, n):
            raise ValueError("invalid half width: %d" % half_width)
        w = 2 * half_width + 1
        if min_sep <= 0:
            min_sep = w + 1  # the derivative spans W+1 samples: closer edges do not resolve
        prm = self._prm
        prm[_P_N] = n
        prm[_P_W] = w
        geo[_G_COUNT] = 0
        self.overflow = False
        # 1. mean
        total = self._sum(intensity, 0, n)             # <= 4095 * n
        prm[_P_MU] = (8 * total + n) // (2 * n)        # round(4 * total / n), Q2
        geo[_G_MEAN] = (32 * total + n) // (2 * n)     # Q4, for I_l / I_r
        # 2. deviation of the low-passed profile
        if self.use_viper:
            _vip_var(intensity, self._ring, prm)
        else:
            self._ref.ref_var(intensity, self._ring, prm)
        hi = prm[_P_HI]
        lo = prm[_P_LO]
        # var (Q4 counts**2) = (hi * 2**24 + lo) // n by long division in 12-bit digits
        q1 = hi // n
        x = (hi - q1 * n) * 4096 + (lo >> 12)
        q2 = x // n
        q3 = ((x - q2 * n) * 4096 + (lo & 4095)) // n
        var_q4 = (q1 << 24) + (q2 << 12) + q3
        sigma_q4 = isqrt(var_q4 << 4) if var_q4 < (1 << 26) else isqrt(var_q4) << 2
        self.sigma_q4 = sigma_q4
        if sigma_q4 < MIN_SIGMA_Q4:
            return 0
        # 3.-4. derivative and peaks. g (sigma/degree) = (D / W) / sigma / ((W+1) * 360 / n):
        # in Q8 with sigma_q4 = 16 sigma, g_q8 = D * 4096 n / (W (W+1) 360 sigma_q4), computed in
        # stages that stay small ints on a 32-bit board (n = 3600, W <= 63, |D| < 2**18):
        # u = D * 64 / (W (W+1)), g_q8 = u * (8n/45) / sigma_q4. The threshold on |D| inverts it:
        # |D| >= thr_q8 * sigma_q4 / e_num * e_den * W (W+1) / 64 (each step rounded up).
        k1 = w * (w + 1)
        geo[_G_K1] = k1
        if threshold_q8 > 4095:
            threshold_q8 = 4095   # clamp at 16 sigma/degree: keeps the products below 2**30
        e_num = geo[_G_E_NUM]
        t = (threshold_q8 * sigma_q4 + e_num - 1) // e_num
        thr = (t * geo[_G_E_DEN] * k1 + 63) // 64
        if thr < 1:
            thr = 1
        prm[_P_THR] = thr
        prm[_P_SEP] = min_sep
        prm[_P_CAP] = geo[_G_CAP]
        if self.use_viper:
            _vip_peaks(intensity, self._ring, self._cand, prm)
        else:
            self._ref.ref_peaks(intensity, self._ring, self._cand, prm)
        cnt = prm[_P_CNT]
        self.overflow = bool(prm[_P_OVF])
        cnt = self._tidy(cnt, n, min_sep)
        self._attributes(intensity, ranges, cnt)
        geo[_G_COUNT] = cnt
        return cnt

    # -- post-processing, per feature (plain Python: a few dozen features, not 3600 samples) --------

    def _strength(self, k):
        return self._cand[4 * k + 2]

    def _drop(self, k, cnt):
        cand = self._cand
        for i in range(4 * k, 4 * (cnt - 1)):
            cand[i] = cand[i + 4]
        return cnt - 1

    def _tidy(self, cnt, n, min_sep):
        cand = self._cand
        # order by position (only needed after a candidate replaced a weaker one); insertion sort
        for i in range(1, cnt):
            k = i
            while k > 0 and cand[4 * (k - 1)] > cand[4 * k]:
                for f in range(4):
                    a = 4 * (k - 1) + f
                    cand[a], cand[a + 4] = cand[a + 4], cand[a]
                k -= 1
        # the separation rule across 0 degrees (positions are stored as 2j + sign)
        if cnt >= 2 and (cand[0] >> 1) + n - (cand[4 * (cnt - 1)] >> 1) < min_sep:
            if self._strength(0) > self._strength(cnt - 1):
                cnt -= 1
            else:
                cnt = self._drop(0, cnt)
        # keep the strongest max_features
        while cnt > self._geo[_G_MAXF]:
            weakest = 0
            for k in range(1, cnt):
                if self._strength(k) < self._strength(weakest):
                    weakest = k
            cnt = self._drop(weakest, cnt)
            self.overflow = True
        return cnt

    def _attributes(self, intensity, ranges, cnt):
        geo = self._geo
        n = geo[_G_N]
        m = self.n_ranges
        cand = self._cand
        rec = self.records
        gap = self._gap_q8
        mu = geo[_G_MEAN]
        sig = self.sigma_q4
        t_num = geo[_G_T_NUM]
        t_den = geo[_G_T_DEN]
        k1 = geo[_G_K1]
        e_num = geo[_G_E_NUM]
        e_den = geo[_G_E_DEN]
        # mean normalised intensity of the samples strictly between feature k and feature k+1
        for k in range(cnt):
            j0 = cand[4 * k] >> 1
            j1 = (cand[4 * (k + 1)] >> 1) if k + 1 < cnt else (cand[0] >> 1) + n
            count = j1 - j0 - 1
            if count < 1:
                s = self._sum(intensity, j0, 1)
                count = 1
            else:
                s = self._sum(intensity, j0 + 1, count)
            gap[k] = _clamp(_rdiv(((16 * s) // count - mu) * 256, sig), -32767, 32767)
        for k in range(cnt):
            o = RECORD_LEN * k
            j = cand[4 * k] >> 1
            neg = cand[4 * k] & 1
            a = cand[4 * k + 1]   # |D| side values, oriented by the peak's sign
            p = cand[4 * k + 2]
            c = cand[4 * k + 3]
            # vertex of the parabola through (-1, a), (0, p), (1, c), in 1/1024 sample
            den = a - 2 * p + c
            x_q10 = 0 if den == 0 else _clamp(((a - c) * 512) // den, -512, 512)
            theta = (((j * 1024 + x_q10) * t_num + t_den * 512) // (t_den * 1024)) % 36000
            rec[o + F_THETA] = theta
            u = _rdiv((-p if neg else p) * 64, k1)
            g = _rdiv(u * e_num, e_den * sig)
            rec[o + F_G] = _clamp(g, -32767, 32767)
            rec[o + F_IL] = gap[k - 1] if k > 0 else gap[cnt - 1]
            rec[o + F_IR] = gap[k]
            if cnt == 1:
                rec[o + F_WSL] = 3600
                rec[o + F_WSR] = 3600
            self._range_attrs(ranges, m, theta, o)
        for k in range(cnt):
            o = RECORD_LEN * k
            if cnt > 1:
                prev = rec[RECORD_LEN * (k - 1 if k > 0 else cnt - 1) + F_THETA]
                nxt = rec[RECORD_LEN * (k + 1 if k + 1 < cnt else 0) + F_THETA]
                t = rec[o + F_THETA]
                rec[o + F_WSL] = _rdiv((t - prev) % 36000, 10)
                rec[o + F_WSR] = _rdiv((nxt - t) % 36000, 10)
        # sub-step interpolation can carry the first edge below 0 (to ~359.9 degrees) or the last
        # past 360 (to ~0): rotate by one record so that theta increases through the list
        if cnt > 1:
            if rec[F_THETA] > rec[RECORD_LEN + F_THETA]:
                for k in range(cnt - 1):
                    self._swap_records(k, k + 1)
            elif rec[RECORD_LEN * (cnt - 1) + F_THETA] < rec[RECORD_LEN * (cnt - 2) + F_THETA]:
                for k in range(cnt - 1, 0, -1):
                    self._swap_records(k, k - 1)

    def _swap_records(self, a, b):
        rec = self.records
        a *= RECORD_LEN
        b *= RECORD_LEN
        for f in range(RECORD_LEN):
            rec[a + f], rec[b + f] = rec[b + f], rec[a + f]

    def _range_attrs(self, ranges, m, theta, o):
        """r at theta and the region of constant range (RCD) on the sonar profile containing it."""
        rec = self.records
        k = ((theta * m + 18000) // 36000) % m
        seed = ranges[k]
        if seed > 65535:
            seed = 65535
        rec[o + F_R] = seed
        tol = (seed * RCD_TOL_PERMILLE) // 1000
        if tol < RCD_TOL_MM:
            tol = RCD_TOL_MM
        left = 0
        while left < m - 1:
            v = ranges[(k - left - 1) % m]
            if (v == 0) != (seed == 0) or (seed and (v - seed > tol or seed - v > tol)):
                break
            left += 1
        right = 0
        while left + right < m - 1:
            v = ranges[(k + right + 1) % m]
            if (v == 0) != (seed == 0) or (seed and (v - seed > tol or seed - v > tol)):
                break
            right += 1
        width = left + right + 1
        if width >= m:
            rec[o + F_WC] = 3600
            rec[o + F_WM] = 0
            return
        rec[o + F_WC] = _rdiv(width * 3600, m)
        # centre of samples k-left .. k+right at angle (k + (right-left)/2) * 360/m
        centre_cdeg = ((2 * k + right - left) * 18000) // m
        wm = (theta - centre_cdeg) % 36000
        if wm >= 18000:
            wm -= 36000
        rec[o + F_WM] = _rdiv(wm, 10)

    def record(self, k):
        """Feature k of the last run, as a tuple (allocates: for the host and for tests)."""
        o = RECORD_LEN * k
        return tuple(self.records[o:o + RECORD_LEN])


if not _MPY:
    # the host's conveniences (extract, counts_shift, FIELDS) live with the reference passes in
    # edges_ref.py, which a board on the viper path never loads
    _host = _reference()
    FIELDS = _host.FIELDS
    counts_shift = _host.counts_shift
    extract = _host.extract
