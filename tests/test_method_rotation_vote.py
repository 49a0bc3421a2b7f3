"""The (φ, C − T) vote's counts: the chunked, clamped count equals a plain count of every vote.

``rotation._count_votes`` counts a few φ rows at a time, clamps the votes outside the grid into an
extra row and column instead of picking out the ones inside, and takes the 2×2 windows along the
flattened grid. The reference here does none of that: for each φ it takes every pair's vote
v = P − R(φ)·q, its cell floor(v / cell) and keeps the cells −(half − 1) … half − 1 (the
documented ±reach), counts each window (b, c) — cells b, b + 1 × c, c + 1 of that grid — in plain
Python, and takes the first best in (b, c) order; then each φ's score adds half of its two
neighbours'. Both must give the same scores and the same best windows at every φ, for any number
of rows counted at once (1, a number that does not divide the 180 rows, the default, all 180 at
once: the last takes the wider index lanes, since 180 grids of 42² cells exceed 16 bits).
"""

import dataclasses
import math

import numpy as np

import pytest

from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT


def _arrays(rng, n, r_lo, r_hi):
    """Feature arrays of n features at random bearings and ranges (the vote reads θ and r only)."""
    return {"theta_deg": rng.uniform(0.0, 360.0, n), "r_mm": rng.uniform(r_lo, r_hi, n)}


def _plain_count(tgt, cur, ci, tj, cfg):
    """(score, best) of the vote counted the plain way (module docstring)."""
    k_phi = int(round(360.0 / cfg.rot_hough_step_deg))
    cell = cfg.rot_vote_cell_mm
    half = int(math.ceil(cfg.match_vote_reach_mm / cell)) + 1
    n_cells = 2 * half - 1
    raw = np.zeros(k_phi)
    best = np.zeros(k_phi, int)
    for k in range(k_phi):
        phi = math.radians(k * 360.0 / k_phi)
        grid = np.zeros((n_cells, n_cells), int)
        for c_i, t_j in zip(ci, tj):
            tt, tc = math.radians(tgt["theta_deg"][t_j]), math.radians(cur["theta_deg"][c_i])
            rt, rc = tgt["r_mm"][t_j], cur["r_mm"][c_i]
            vx = rt * math.cos(tt) - rc * math.cos(tc + phi)
            vy = rt * math.sin(tt) - rc * math.sin(tc + phi)
            gx, gy = math.floor(vx / cell) + half - 1, math.floor(vy / cell) + half - 1
            if 0 <= gx < n_cells and 0 <= gy < n_cells:
                grid[gx, gy] += 1
        top, at = -1, 0
        for b in range(n_cells - 1):
            for c in range(n_cells - 1):
                got = grid[b, c] + grid[b + 1, c] + grid[b, c + 1] + grid[b + 1, c + 1]
                if got > top:
                    top, at = got, b * (n_cells - 1) + c
        raw[k], best[k] = top, at
    score = np.array([raw[k] + 0.5 * (raw[k - 1] + raw[(k + 1) % k_phi]) for k in range(k_phi)])
    return score, best


def _windows(votes):
    """The vote's best windows (b, c) as ``_plain_count`` numbers them, b·(n_cells − 1) + c: the
    vote keeps each as its index b·W + c on its counted grid, W = n_cells + 1 wide."""
    b, c = np.divmod(votes.best, votes.n_cells + 1)
    return b * (votes.n_cells - 1) + c


@pytest.fixture(scope="module")
def scene():
    """A target and a current scan of 14 and 12 features, every pair voting: ranges 0.3–4.5 m, so
    that at many φ a pair's vote lies beyond ±3 m (outside the grid, either side) and at others
    inside; the current's first five are the target's first five seen from 400 mm away, turned
    by 64°, so that one φ's windows hold a cluster (a count above 1, a clear best window)."""
    rng = np.random.default_rng(19)
    tgt = _arrays(rng, 14, 300.0, 4500.0)
    cur = _arrays(rng, 12, 300.0, 4500.0)
    tt = np.radians(tgt["theta_deg"][:5])
    px, py = tgt["r_mm"][:5] * np.cos(tt) - 400.0, tgt["r_mm"][:5] * np.sin(tt) - 150.0
    cur["theta_deg"][:5] = (np.degrees(np.arctan2(py, px)) - 64.0) % 360.0
    cur["r_mm"][:5] = np.hypot(px, py)
    ci, tj = (x.ravel() for x in np.meshgrid(np.arange(12), np.arange(14), indexing="ij"))
    return tgt, cur, ci, tj, _plain_count(tgt, cur, ci, tj, DEFAULT)


@pytest.mark.parametrize("rows", [1, 7, rotation._VOTE_CHUNK, 180])
def test_the_chunked_count_equals_the_plain_count(scene, rows, monkeypatch):
    tgt, cur, ci, tj, (score, best) = scene
    monkeypatch.setattr(rotation, "_VOTE_CHUNK", rows)
    votes = rotation._count_votes(tgt, cur, DEFAULT, ci, tj)
    assert votes.score.tolist() == score.tolist()
    assert _windows(votes).tolist() == best.tolist()
    # the scene is what the docstring says: the turn's cluster wins (five pairs in one window at
    # 64°, every other φ's best far below), and some φ's votes fall outside the grid
    k = int(np.argmax(votes.score))
    assert k == 32 and score[k] >= 5.0


def test_the_scene_puts_votes_outside_the_grid_at_some_phi(scene):
    tgt, cur, ci, tj, _ = scene
    half = int(math.ceil(DEFAULT.match_vote_reach_mm / DEFAULT.rot_vote_cell_mm)) + 1
    rt, tt = tgt["r_mm"][tj], np.radians(tgt["theta_deg"][tj])
    rc, tc = cur["r_mm"][ci], np.radians(cur["theta_deg"][ci])
    out = 0
    for k in range(180):
        phi = math.radians(2.0 * k)
        vx = rt * np.cos(tt) - rc * np.cos(tc + phi)
        vy = rt * np.sin(tt) - rc * np.sin(tc + phi)
        g = np.floor(np.stack([vx, vy]) / DEFAULT.rot_vote_cell_mm) + half - 1
        out += int(((g < 0) | (g >= 2 * half - 1)).any(axis=0).sum())
    assert 0 < out < 180 * len(ci)


def test_the_coarse_vote_scores_the_rows_it_counts_as_the_whole_vote_does(scene):
    # ``_Votes.coarse``: every third φ row, then the rows around those within
    # rot_vote_coarse_share of their best; a row's score is the whole vote's wherever the row and
    # both neighbours were counted, −inf (no peak) elsewhere; completing it gives the whole vote
    tgt, cur, ci, tj, (score, best) = scene
    # here every φ's best window holds a vote or more by chance, within the default share of the
    # best every third row's (so the coarse vote counts them all: the whole vote); a share that
    # only the cluster's rows reach counts a part
    votes = rotation._count_votes(tgt, cur, DEFAULT, ci, tj, whole=False)
    assert votes.coarse() and votes.score.tolist() == score.tolist()
    cfg = dataclasses.replace(DEFAULT, rot_vote_coarse_share=0.7)
    votes = rotation._count_votes(tgt, cur, cfg, ci, tj, whole=False)
    assert not votes.coarse()
    stride = cfg.rot_vote_coarse_stride
    known = votes.known.copy()
    assert known[::stride].all() and 60 <= known.sum() < 180
    exact = known & np.roll(known, 1) & np.roll(known, -1)
    assert votes.score[exact].tolist() == score[exact].tolist()
    assert np.isneginf(votes.score[~exact]).all()
    # the turn's cluster (64°, row 32: not a row of the stride) is among the rows scored, and the
    # coarse vote's three strongest peaks are the whole vote's (64° and 176° tie at the top: as a
    # set, the order of a tie is the sort's)
    assert exact[32]
    got = rotation._peaks(votes.score, 2.0, 3, cfg.rot_peak_sep_deg)
    want = rotation._peaks(score, 2.0, 3, cfg.rot_peak_sep_deg)
    assert sorted(got) == sorted(want) and (64.0, 1.0) in got
    votes.complete()
    assert votes.known.all()
    assert votes.score.tolist() == score.tolist()
    assert _windows(votes).tolist() == best.tolist()
