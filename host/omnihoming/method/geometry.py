"""The plane geometry the method rests on, written once: angle wrapping, the homing vector of one
landmark seen from two places (paper eq. 2.1), and an answer's error against the true places.

Conventions (docs/ARCHITECTURE.md "Units"): millimetres, degrees counter-clockwise from the board's
zero bearing; the homing vector points from the target place T to the current place C, so the
heading that drives home is α + 180°.
"""

import math

import numpy as np


def wrap180(x_deg):
    """An angle (or a difference of two) folded into [−180, 180) degrees; scalars stay scalars."""
    if isinstance(x_deg, (int, float)):
        return (x_deg + 180.0) % 360.0 - 180.0
    return (np.asarray(x_deg, float) + 180.0) % 360.0 - 180.0


def wrap360(x_deg):
    """An angle folded into [0, 360) degrees; scalars stay scalars."""
    if isinstance(x_deg, (int, float)):
        return x_deg % 360.0
    return np.asarray(x_deg, float) % 360.0


def pair_vectors_mm(r_t, r_c, theta_t_deg, theta_c_deg):
    """Eq. 2.1: C − T = r_t·u(θ_t) − r_c·u(θ_c) for a landmark at range r and bearing θ from the
    target (t) and current (c) places; arrays in, shape (n, 2) out (mm)."""
    tt = np.radians(theta_t_deg)
    tc = np.radians(theta_c_deg)
    return np.stack([r_t * np.cos(tt) - r_c * np.cos(tc), r_t * np.sin(tt) - r_c * np.sin(tc)], axis=-1)


def pair_polar(r_t, r_c, theta_t_deg, theta_c_deg):
    """Eq. 2.1 in polar form (eq. 3.1 on crisp values): (l_mm, α_deg in [0, 360)) arrays; α is NaN
    where l = 0 (a landmark seen alike from both places says nothing about the bearing)."""
    v = pair_vectors_mm(r_t, r_c, theta_t_deg, theta_c_deg)
    x, y = v[..., 0], v[..., 1]
    l = np.hypot(x, y)
    a = np.where(l > 0, np.degrees(np.arctan2(y, x)) % 360.0, np.nan)
    return l, a


def polar_to_xy(l_mm, alpha_deg):
    """(x, y) of the vector of length ``l_mm`` at bearing ``alpha_deg``."""
    return l_mm * math.cos(math.radians(alpha_deg)), l_mm * math.sin(math.radians(alpha_deg))


def errors_vs_truth(l_mm, alpha_deg, truth_l_mm, truth_alpha_deg):
    """(|l − l_true| mm, |α − α_true| degrees, position error |v − v_true| mm) of an answer; a
    missing answer (None) is an infinite error in all three."""
    if l_mm is None or alpha_deg is None:
        return math.inf, math.inf, math.inf
    x, y = polar_to_xy(l_mm, alpha_deg)
    tx, ty = polar_to_xy(truth_l_mm, truth_alpha_deg)
    return (abs(l_mm - truth_l_mm), abs(wrap180(alpha_deg - truth_alpha_deg)),
            math.hypot(x - tx, y - ty))


def truth_from_places(target_xy_mm, current_xy_mm):
    """The true homing vector (l_mm, α_deg in [0, 360)) between two known places, or None."""
    if target_xy_mm is None or current_xy_mm is None:
        return None
    dx = current_xy_mm[0] - target_xy_mm[0]
    dy = current_xy_mm[1] - target_xy_mm[1]
    return math.hypot(dx, dy), math.degrees(math.atan2(dy, dx)) % 360.0


def errors_vs_places(l_mm, alpha_deg, target_xy_mm, current_xy_mm):
    """(position error mm, signed bearing error degrees in [−180, 180)) of an answer (l, α) against
    the true places, or None when either place or the answer is unknown."""
    if l_mm is None or alpha_deg is None or target_xy_mm is None or current_xy_mm is None:
        return None
    dx = current_xy_mm[0] - target_xy_mm[0]
    dy = current_xy_mm[1] - target_xy_mm[1]
    ex, ey = polar_to_xy(l_mm, alpha_deg)
    true_alpha = math.degrees(math.atan2(dy, dx)) % 360.0
    return math.hypot(ex - dx, ey - dy), wrap180(alpha_deg - true_alpha)
