"""Fuzzification (paper §3.1, as docs/METHOD.md reads it): triangular numbers (m, a, b) from attributes.

A triangular number (m, a, b) has centre m, left spread a and right spread b (eq. 3.3). The paper's
rules are garbled in the text we have; our reading, with every constant in ``MethodConfig``:

* range r̃: m = r̂. Both spreads grow with the sonar's precision (a floor plus a part proportional
  to the range) and with how close θ̂ sits to the border of its constant-range region,
  border = |w_m| / (w_c / 2). A wide-beam sonar reports the *nearest* echo in its cone, so the true
  range is longer than the reading by about half the cone times the range's slope, and the slope
  shows in the region's width w_c (narrow region, steep slope): the long (right) side adds that
  expected shortfall (``range_bias_mm``), calibrated on simulated scenes with known truth.
* bearing θ̃: m = θ̂, symmetric spread that shrinks with |g| (a sharp edge locates well), bounded by
  the gaps w_sl, w_sr to the neighbouring edges (an edge cannot be where its neighbour is).

Functions take arrays (one entry per feature) and return (m, a, b) arrays.
"""

import math

import numpy as np

from omnihoming import units
from omnihoming.method.config import DEFAULT

_SQRT6 = math.sqrt(6.0)


def border_fraction(wc_deg, wm_deg):
    """How close θ̂ is to the border of its constant-range region: 0 at the centre, 1 at the edge."""
    wc = np.asarray(wc_deg, float)
    wm = np.abs(np.asarray(wm_deg, float))
    return np.clip(wm / np.maximum(wc / 2.0, 1e-9), 0.0, 1.0)


def _rcd_tolerance_mm(r_mm):
    """The edge detector's constant-range tolerance at r̂ (the feature record's: ``units``)."""
    return np.maximum(float(units.RCD_TOL_MM), units.RCD_TOL_PERMILLE / 1000.0 * r_mm)


def range_bias_mm(r_mm, wc_deg, cfg=DEFAULT):
    """Expected shortfall of a nearest-echo reading: true range ≈ r̂ + this (see MethodConfig)."""
    r = np.asarray(r_mm, float)
    wc = np.maximum(np.asarray(wc_deg, float), cfg.fz_r_min_wc_deg)
    return cfg.fz_r_slope_gain * cfg.fz_r_cone_deg * _rcd_tolerance_mm(r) / wc


def range_number(r_mm, wc_deg, wm_deg, cfg=DEFAULT, bias_gain=None):
    """r̃ = (m, a, b) in mm for each feature (§3.1 range rules, our reading).

    m = r̂ (rule 1); both spreads = noise (floor + proportional + border term); the long side adds
    the nearest-echo bias × ``bias_gain`` (default ``fz_r_bias_gain``; robust fusion reads r̃ with
    its own, ``robust_bias_gain``), so the true range sits inside the support and near its centre
    of area.
    """
    gain = cfg.fz_r_bias_gain if bias_gain is None else bias_gain
    r = np.asarray(r_mm, float)
    noise = (cfg.fz_r_base_mm + cfg.fz_r_rel * r
             + cfg.fz_r_border_mm * border_fraction(wc_deg, wm_deg) ** cfg.fz_r_border_pow)
    a = noise
    b = noise + gain * range_bias_mm(r, wc_deg, cfg)
    return r, a, b


def bearing_number(theta_deg, g, wsl_deg, wsr_deg, cfg=DEFAULT):
    """θ̃ = (m, a, b) in degrees for each feature (§3.1 bearing rules, our reading)."""
    theta = np.asarray(theta_deg, float)
    spread = cfg.fz_t_base_deg / (1.0 + np.abs(np.asarray(g, float)) / cfg.fz_t_g0)
    gap = cfg.fz_t_gap_frac * np.minimum(np.asarray(wsl_deg, float), np.asarray(wsr_deg, float))
    spread = np.maximum(np.minimum(spread, gap), cfg.fz_t_min_deg)
    return theta, spread, spread.copy()


def centroid(number):
    """The centroid of a triangle (m, a, b): m + (b − a)/3 (robust fusion's point value)."""
    return number[0] + (number[2] - number[1]) / 3.0


def sigma(number):
    """σ of a triangle (m, a, b), taken as a symmetric triangle of half-width (a + b)/2:
    (a + b)/(2√6)."""
    return (np.asarray(number[1]) + np.asarray(number[2])) / (2.0 * _SQRT6)


def singleton(number):
    """The same centres with zero spreads (the paper's 'fuzzy singleton' case)."""
    m = np.asarray(number[0], float)
    z = np.zeros_like(m)
    return m, z, z.copy()


def fuzzify_pairs(cur, tgt, ic, it, cfg=DEFAULT, bias_gain=None):
    """(r_t, r_c, θ_t, θ_c), each an (m, a, b) tuple of arrays over the matched pairs (``bias_gain``:
    as ``range_number``'s)."""
    r_t = range_number(tgt["r_mm"][it], tgt["wc_deg"][it], tgt["wm_deg"][it], cfg, bias_gain)
    r_c = range_number(cur["r_mm"][ic], cur["wc_deg"][ic], cur["wm_deg"][ic], cfg, bias_gain)
    th_t = bearing_number(tgt["theta_deg"][it], tgt["g"][it], tgt["wsl_deg"][it], tgt["wsr_deg"][it], cfg)
    th_c = bearing_number(cur["theta_deg"][ic], cur["g"][ic], cur["wsl_deg"][ic], cur["wsr_deg"][ic], cfg)
    return r_t, r_c, th_t, th_c
