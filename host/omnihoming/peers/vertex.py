"""Dong & Shah's vertex method (1987) for the fuzzy pair of paper eq. 3.2: a peer of omnihoming.method.fuzzy.

At each level, f is evaluated at the 2⁴ = 16 corners of the box of input cuts and the cut is taken
as [min, max] of those values.  That is exact when f is monotone in each input over the box, and too
narrow when an extremum is interior — for l, whenever the two annular sectors overlap (min l = 0) or
the projection r_t·cos Δ falls inside the r_c cut; for α, whenever a ray from the origin is tangent
to an arc.  Bearings are unwrapped around the core bearing, as ours are.
"""

import numpy as np

from omnihoming.method import fuzzy

_DEG = np.pi / 180.0


def cuts(r_t, r_c, theta_t, theta_c, levels):
    """Vertex-method cuts of l and α.

    Parameters
    ----------
    r_t, r_c : array_like, shape (P, 3)
        Ranges (m, a, b) in mm.
    theta_t, theta_c : array_like, shape (P, 3)
        Bearings (m, a, b) in degrees.
    levels : array_like, shape (K,)
        Membership levels in [0, 1].

    Returns
    -------
    dict of ndarray, shape (P, K)
        ``l_lo``, ``l_hi`` (mm); ``alpha_lo``, ``alpha_hi`` (degrees, unwrapped around the core
        bearing); ``defined`` (the vertex method's own view: no corner has l = 0, always True unless
        a corner coincides).
    """
    tris, box = fuzzy.input_boxes(r_t, r_c, theta_t, theta_c, levels)
    alpha0, _ = fuzzy.core_alpha(tris)
    (rt_lo, rt_hi), (rc_lo, rc_hi), (tt_lo, tt_hi), (tc_lo, tc_hi) = box
    rts = np.stack([rt_lo, rt_hi])[:, None, None, None]
    rcs = np.stack([rc_lo, rc_hi])[None, :, None, None]
    tts = (np.stack([tt_lo, tt_hi]) - alpha0[:, None]) * _DEG
    tcs = (np.stack([tc_lo, tc_hi]) - alpha0[:, None]) * _DEG
    vx = rts * np.cos(tts)[None, None, :, None] - rcs * np.cos(tcs)[None, None, None, :]
    vy = rts * np.sin(tts)[None, None, :, None] - rcs * np.sin(tcs)[None, None, None, :]
    shape = (16,) + rt_lo.shape
    ll = np.hypot(vx, vy).reshape(shape)
    rel = (np.arctan2(vy, vx) / _DEG).reshape(shape)
    a0 = alpha0[:, None]
    return {
        "l_lo": ll.min(axis=0), "l_hi": ll.max(axis=0),
        "alpha_lo": a0 + rel.min(axis=0), "alpha_hi": a0 + rel.max(axis=0),
        "defined": ll.min(axis=0) > 0.0,
    }


def solve_pair(r_t, r_c, theta_t, theta_c, levels):
    """Defuzzified (l, α) per pair from the vertex-method cuts, by the same COA as ours.

    Returns
    -------
    l, alpha : ndarray, shape (P,)
        Distance (mm) and bearing (degrees in [0, 360)).
    """
    c = cuts(r_t, r_c, theta_t, theta_c, levels)
    return (fuzzy.coa(levels, c["l_lo"], c["l_hi"]),
            fuzzy.coa_angle(levels, c["alpha_lo"], c["alpha_hi"], c["defined"]))
