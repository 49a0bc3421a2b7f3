"""The fuzzy pair of paper eq. 3.2 computed with scikit-fuzzy 0.5.0, as a user of that library would.

Each input is a triangular membership (``skfuzzy.trimf``) on a discretised universe of ``n`` points.
The formula is built one operation at a time with ``skfuzzy.fuzzy_op`` / ``fuzzy_sub`` /
``fuzzy_mult`` / ``fuzzy_add`` (the extension principle for one binary operation over two discrete
universes), in the textbook forms::

    l² = r_t² + r_c² − 2·r_t·r_c·cos(θ_t − θ_c)       (law of cosines)
    α  = atan2(r_t sin θ_t − r_c sin θ_c, r_t cos θ_t − r_c cos θ_c)

A function of one variable (cos, sin, √) maps the universe and keeps the memberships (the extension
principle for one input).  Each binary result (n² points) is resampled onto an n-point universe by
taking the largest membership in each cell — without that the chain grows as n^(2^depth).  Every
binary operation treats its operands as independent, so a variable that appears several times
(r_t, r_c, θ_t, θ_c each appear two or three times) widens the result: this is why the chain
overestimates.  Bearings are computed relative to the crisp eq. 2.1 bearing, so the atan2 branch cut
stays away from the answer.  Defuzzification is ``skfuzzy.defuzz(x, mf, 'centroid')``.
"""

import numpy as np

from omnihoming.method.geometry import wrap180


def _resample(z, mf, n):
    """The upper envelope of membership (z, mf) on n uniform cells spanning z."""
    lo, hi = float(np.min(z)), float(np.max(z))
    if hi <= lo:
        return np.array([lo]), np.array([float(np.max(mf))])
    u = np.linspace(lo, hi, n)
    cell = np.clip(np.rint((z - lo) / (hi - lo) * (n - 1)).astype(int), 0, n - 1)
    out = np.zeros(n)
    np.maximum.at(out, cell, mf)
    return u, out


def _unary(x, mf, fn, n):
    return _resample(fn(x), mf, n)


def _tri_universe(tri, n):
    import skfuzzy

    m, a, b = (float(v) for v in tri)
    if a == 0 and b == 0:
        return np.array([m]), np.array([1.0])
    x = np.linspace(m - a, m + b, n)
    return x, skfuzzy.trimf(x, [m - a, m, m + b])


def _cut(x, mf, h):
    sel = mf >= max(h, 1e-9) - 1e-12
    if not np.any(sel):
        sel = mf >= mf.max()
    return float(x[sel].min()), float(x[sel].max())


def pair(r_t, r_c, theta_t, theta_c, levels, n=101):
    """One pair through scikit-fuzzy: defuzzified (l, α) and the cuts of its results.

    Parameters
    ----------
    r_t, r_c : array_like, shape (3,)
        Ranges (m, a, b) in mm.
    theta_t, theta_c : array_like, shape (3,)
        Bearings (m, a, b) in degrees.
    levels : array_like, shape (K,)
        Levels at which to report the cuts of the chained results.
    n : int
        Points per universe (the cost grows as n⁴ per operation inside ``fuzzy_op``).

    Returns
    -------
    dict
        ``l`` (mm), ``alpha_deg`` in [0, 360) (centroids); ``l_lo``, ``l_hi``, ``alpha_lo``,
        ``alpha_hi``: arrays of shape (K,) (degrees unwrapped around the crisp bearing).
    """
    import skfuzzy
    from skfuzzy.fuzzymath.fuzzy_ops import fuzzy_op

    rt = _tri_universe(r_t, n)
    rc = _tri_universe(r_c, n)
    tt = _tri_universe(theta_t, n)
    tc = _tri_universe(theta_c, n)
    deg = np.pi / 180.0

    # l by the law of cosines, one library operation at a time.
    dt = _resample(*skfuzzy.fuzzy_sub(*tt, *tc), n)
    cos_d = _unary(*dt, lambda x: np.cos(x * deg), n)
    rt2 = _resample(*skfuzzy.fuzzy_mult(*rt, *rt), n)
    rc2 = _resample(*skfuzzy.fuzzy_mult(*rc, *rc), n)
    rtrc = _resample(*skfuzzy.fuzzy_mult(*rt, *rc), n)
    two_rtrc_cos = _resample(*skfuzzy.fuzzy_mult(*rtrc, *_unary(*cos_d, lambda x: 2.0 * x, n)), n)
    sq = _resample(*skfuzzy.fuzzy_add(*rt2, *rc2), n)
    l2 = _resample(*skfuzzy.fuzzy_sub(*sq, *two_rtrc_cos), n)
    lx, lmf = _unary(*l2, lambda x: np.sqrt(np.maximum(x, 0.0)), n)

    # α from the Cartesian differences.
    def comp(fn):
        at = _resample(*skfuzzy.fuzzy_mult(*rt, *_unary(*tt, lambda x: fn(x * deg), n)), n)
        ac = _resample(*skfuzzy.fuzzy_mult(*rc, *_unary(*tc, lambda x: fn(x * deg), n)), n)
        return _resample(*skfuzzy.fuzzy_sub(*at, *ac), n)

    vx, vy = comp(np.cos), comp(np.sin)
    ref = np.degrees(np.arctan2(
        r_t[0] * np.sin(theta_t[0] * deg) - r_c[0] * np.sin(theta_c[0] * deg),
        r_t[0] * np.cos(theta_t[0] * deg) - r_c[0] * np.cos(theta_c[0] * deg)))

    def rel_atan2(y, x):
        return ref + wrap180(np.degrees(np.arctan2(y, x)) - ref)

    ax, amf = _resample(*fuzzy_op(*vy, *vx, rel_atan2), n)

    def centroid(x, mf):
        if x.size == 1 or np.ptp(x) == 0 or mf.sum() == 0:
            return float(x[np.argmax(mf)])
        return float(skfuzzy.defuzz(x, mf, "centroid"))

    lv = np.asarray(levels, dtype=float)
    lcut = np.array([_cut(lx, lmf, h) for h in lv])
    acut = np.array([_cut(ax, amf, h) for h in lv])
    return {
        "l": centroid(lx, lmf),
        "alpha_deg": centroid(ax, amf) % 360.0,
        "l_lo": lcut[:, 0], "l_hi": lcut[:, 1],
        "alpha_lo": acut[:, 0], "alpha_hi": acut[:, 1],
    }


def solve_pairs(r_t, r_c, theta_t, theta_c, levels, n=101):
    """:func:`pair` over P pairs (inputs shape (P, 3)); returns l, alpha arrays of shape (P,)."""
    out = [pair(a, b, c, d, levels, n) for a, b, c, d in zip(np.asarray(r_t, float), np.asarray(r_c, float),
                                                           np.asarray(theta_t, float), np.asarray(theta_c, float))]
    return np.array([o["l"] for o in out]), np.array([o["alpha_deg"] for o in out])
