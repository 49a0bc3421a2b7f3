"""Two baselines a user might pick instead of the paper's method, on the same scans.

* **Average Landmark Vector** (ALV; Lambrinos et al. 2000): bearing-only, from the same features
  (no ranges, no matching; needs the fixed heading our method assumes too). The ALV of a place is
  the mean unit vector towards its landmarks; moving by δ changes it by about −M·δ with M positive
  definite, so ALV(T) − ALV(C) points roughly from the target to the current place. It gives a
  direction and no distance — the kind of answer Hong et al.'s 1-D signature homing gives.
* **Translation-only ICP** on the sonar range profiles (point-to-point, trimmed): the range-only
  answer. A coarse grid search over translations seeds it, because ICP alone needs an initial guess
  within its basin and homing gives none.

Both return (l_mm or None, alpha_deg) for the vector from target to current (docs/METHOD.md "Units and conventions").
"""

import math

import numpy as np


def alv(target_features, current_features):
    """(None, α_deg): the Average Landmark Vector homing direction, target → current."""
    def vec(features):
        th = np.radians([f.theta_deg for f in features])
        if len(th) == 0:
            return None
        return np.array([np.cos(th).mean(), np.sin(th).mean()])

    a_t = vec(target_features)
    a_c = vec(current_features)
    if a_t is None or a_c is None:
        return None, None
    d = a_t - a_c
    if np.hypot(*d) < 1e-12:
        return None, None
    return None, math.degrees(math.atan2(d[1], d[0])) % 360.0


def profile_points(ranges_mm, step_deg, max_mm):
    """(n, 2) points in the place's own frame from a range profile; no-echo and max readings dropped."""
    r = np.asarray(ranges_mm, float)
    th = np.radians(np.arange(len(r)) * step_deg)
    ok = (r > 0) & (r < max_mm)
    return np.stack([r[ok] * np.cos(th[ok]), r[ok] * np.sin(th[ok])], axis=1)


def _nn_dist2(a, b):
    """Squared distance from each point of a to its nearest point of b, and that point's index."""
    d2 = (a[:, 0, None] - b[None, :, 0]) ** 2 + (a[:, 1, None] - b[None, :, 1]) ** 2
    j = np.argmin(d2, axis=1)
    return d2[np.arange(len(a)), j], j


def icp_translation(target_pts, current_pts, search_mm=1600.0, grid_mm=100.0, trim=0.7, iters=30):
    """Translation d (mm) with current_pts + d ≈ target_pts (C − T in the target frame), or None."""
    if len(target_pts) < 3 or len(current_pts) < 3:
        return None
    # Coarse seed: trimmed mean nearest-neighbour distance on a grid of translations (subsampled).
    sub_t = target_pts[:: max(1, len(target_pts) // 90)]
    sub_c = current_pts[:: max(1, len(current_pts) // 90)]
    g = np.arange(-search_mm, search_mm + 1e-9, grid_mm)
    best, best_d = np.inf, np.zeros(2)
    k = max(3, int(trim * len(sub_c)))
    # one row of the grid (every dy at one dx) per numpy call: (dy, current point, target point)
    ex2 = (sub_c[:, 0][None, :, None] + g[:, None, None] - sub_t[:, 0][None, None, :]) ** 2
    ey2 = (sub_c[:, 1][None, :, None] + g[:, None, None] - sub_t[:, 1][None, None, :]) ** 2
    for ix, dx in enumerate(g):
        nearest = (ex2[ix][None, :, :] + ey2).min(axis=2)  # (dy, current point)
        m = np.partition(nearest, k - 1, axis=1)[:, :k].mean(axis=1)
        iy = int(np.argmin(m))  # the first of equal minima, as a scan over dy would keep
        if m[iy] < best:
            best, best_d = float(m[iy]), np.array([dx, g[iy]])
    d = best_d
    k = max(3, int(trim * len(current_pts)))
    for _ in range(iters):
        d2, j = _nn_dist2(current_pts + d, target_pts)
        keep = np.argsort(d2)[:k]
        step = (target_pts[j[keep]] - (current_pts[keep] + d)).mean(axis=0)
        d = d + step
        if np.hypot(*step) < 0.05:
            break
    return d


def icp(target_scan, current_scan):
    """(l_mm, α_deg) from translation-only ICP on the two scans' range profiles, or (None, None)."""
    if target_scan.ranges_mm is None or current_scan.ranges_mm is None:
        return None, None
    pt = profile_points(target_scan.ranges_mm, target_scan.range_step_deg, target_scan.max_mm)
    pc = profile_points(current_scan.ranges_mm, current_scan.range_step_deg, current_scan.max_mm)
    d = icp_translation(pt, pc)
    if d is None:
        return None, None
    return float(np.hypot(*d)), math.degrees(math.atan2(d[1], d[0])) % 360.0
