"""Stepper acceleration ramp as a table of step periods, in integer arithmetic (imports under CPython).

The periods follow D. Austin, "Generate stepper-motor speed profiles in real time" (Embedded Systems
Programming, 2005): c0 = 0.676·f·sqrt(2/a) (eq. 15, the first-step correction), then
c_n = c_{n-1} - 2·c_{n-1}/(4n + 1) (eq. 13), which tracks constant acceleration a; the table ends at
the first period not longer than the cruise period f/rate. Periods are in clock cycles of the
machine that times the steps (the PIO), kept in 24.8 fixed point while iterating so every
intermediate stays inside 31 bits, as on the board.
"""

from array import array

try:
    from micropython import const
except ImportError:
    const = lambda x: x  # noqa: E731

_MIN_FREQ_HZ = const(10_000)
_MAX_FREQ_HZ = const(10_000_000)
_MIN_ACCEL = const(100)          # steps/s²; below this the first period overflows the fixed point
_MAX_ACCEL = const(1_000_000)
_MAX_RATE_HZ = const(100_000)
_MAX_RAMP_STEPS = const(2000)    # 8 KB of table; more is a configuration mistake on a 264 KB part
_FRAC_BITS = const(8)


def isqrt(n):
    """floor(sqrt(n)) for 0 <= n < 2**31, by Newton's iteration from above."""
    if n < 0:
        raise ValueError("isqrt of negative %d" % n)
    if n < 2:
        return n
    x = n
    y = (x + 1) >> 1
    while y < x:
        x = y
        y = (x + n // x) >> 1
    return x


def check(freq_hz, rate_hz, accel):
    if not _MIN_FREQ_HZ <= freq_hz <= _MAX_FREQ_HZ or freq_hz % 1000:
        raise ValueError("invalid step clock: %d Hz (whole kHz, 10 kHz..10 MHz)" % freq_hz)
    if not 0 < rate_hz <= _MAX_RATE_HZ or freq_hz // rate_hz < 16:
        raise ValueError("invalid step rate: %d Hz" % rate_hz)
    if not _MIN_ACCEL <= accel <= _MAX_ACCEL:
        raise ValueError("invalid acceleration: %d steps/s^2" % accel)


def cruise_period(freq_hz, rate_hz):
    """Cycles per step at the cruise rate."""
    return freq_hz // rate_hz


def first_period(freq_hz, accel):
    """Austin's c0 = 0.676·f·sqrt(2/a) in cycles, without leaving 31 bits.

    sqrt(2/a) = sqrt(q)/sqrt(1e9)·1e3 with q = 2e9/a; q is scaled by 4**k to keep isqrt precise, so
    c0 = f_kHz · isqrt(q·4**k) / 2**k / (sqrt(1000)/0.676), and sqrt(1000)/0.676 = 46.779.
    """
    q = 2_000_000_000 // accel
    k = 0
    while q < (1 << 28):
        q <<= 2
        k += 1
    t = ((freq_hz // 1000) * isqrt(q)) >> k          # < 1e4 · 46341: inside 31 bits
    return t // 46779 * 1000 + (t % 46779) * 1000 // 46779


def ramp_periods(freq_hz, rate_hz, accel):
    """array('I') of step periods in cycles from rest up to the cruise period (last entry)."""
    check(freq_hz, rate_hz, accel)
    n = _iterate(freq_hz, rate_hz, accel, None)
    if n > _MAX_RAMP_STEPS:
        raise ValueError("ramp of %d steps exceeds %d: raise the acceleration or lower the rate"
                         % (n, _MAX_RAMP_STEPS))
    table = array("I", bytes(4 * n))
    _iterate(freq_hz, rate_hz, accel, table)
    return table


def _iterate(freq_hz, rate_hz, accel, out):
    cruise = cruise_period(freq_hz, rate_hz)
    c = first_period(freq_hz, accel) << _FRAC_BITS
    n = 0
    while True:
        p = c >> _FRAC_BITS
        if p <= cruise:
            if out is not None:
                out[n] = cruise
            return n + 1
        if out is not None:
            out[n] = p
        n += 1
        if n > _MAX_RAMP_STEPS:      # counting pass only: report the size, never loop unbounded
            return n + 1
        d = 4 * n + 1
        c -= (2 * c + (d >> 1)) // d
