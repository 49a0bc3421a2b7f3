"""Figures for ``homing bench``: our exact cuts beside the peers, on the same inputs, in one run.

Shaped like a bench section (``SECTION``, ``run(quick) -> dict``) so the bench package can expose
it as is.  The scene is 40 scene-like pairs (``fuzzy.random_pairs(…, "scene")``) at 21 levels, as
in one 40-feature solve.  scikit-fuzzy costs 1.5–2 s per pair on a 101-point universe (measured
here), so it is timed on a few of those pairs and its figure is per pair; every other figure
covers all 40.
"""

import numpy as np

SECTION = "fuzzy"

N_PAIRS = 40
N_LEVELS = 21


def run(quick: bool) -> dict:
    from omnihoming import fuzzy
    from omnihoming.bench import median_time_s
    from omnihoming.peers import skfuzzy_chain, vertex

    rng = np.random.default_rng(2026)
    args = fuzzy.random_pairs(N_PAIRS, rng, "scene")
    lv = np.linspace(0.0, 1.0, N_LEVELS)
    repeats = 3 if quick else 7

    def ours():
        lo, hi = fuzzy.l_cuts(*args, lv)
        alo, ahi, d = fuzzy.alpha_cuts(*args, lv)
        return fuzzy.coa(lv, lo, hi), fuzzy.coa_angle(lv, alo, ahi, d)

    def ours_shared():
        lo, hi, alo, ahi, d = fuzzy.pair_cuts(*args, lv)
        return fuzzy.coa(lv, lo, hi), fuzzy.coa_angle(lv, alo, ahi, d)

    def peer_vertex():
        return vertex.solve_pair(*args, lv)

    t_ours = median_time_s(ours, repeats=repeats)
    t_shared = median_time_s(ours_shared, repeats=repeats)
    t_vertex = median_time_s(peer_vertex, repeats=repeats)
    l_ours, a_ours = ours()
    l_vert, a_vert = peer_vertex()

    sk_n = 31 if quick else 101
    sk_pairs = 2 if quick else 5
    sk_args = [a[:sk_pairs] for a in args]
    t_sk = median_time_s(lambda: skfuzzy_chain.solve_pairs(*sk_args, lv, n=sk_n),
                         repeats=1 if quick else 3, min_time_s=0.0) / sk_pairs
    l_sk, a_sk = skfuzzy_chain.solve_pairs(*sk_args, lv, n=sk_n)

    def dang(a, b):
        return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)

    # The FIELD-NOTES cases, level 0: where each peer goes wrong.
    sep = [np.array([t], float) for t in ((5, .5, .5), (4, .4, .4), (30, 5, 5), (40, 5, 5))]
    near = [np.array([t], float) for t in ((5, .5, .5), (5.2, .5, .5), (30, 5, 5), (31, 5, 5))]
    sep_l = fuzzy.l_cuts(*sep, [0.0])
    sep_sk = skfuzzy_chain.pair(*(t[0] for t in sep), [0.0], n=sk_n)
    near_l = fuzzy.l_cuts(*near, [0.0])
    near_v = vertex.cuts(*near, [0.0])

    exact = fuzzy.exactness_report(24 if quick else 200, np.random.default_rng(7))
    per_pair_ours_ms = 1e3 * t_ours / N_PAIRS
    return {
        "pairs": N_PAIRS,
        "levels": N_LEVELS,
        "cuts_coa_ms": 1e3 * t_ours,
        "pair_cuts_coa_ms": 1e3 * t_shared,
        "vertex_ms": 1e3 * t_vertex,
        "skfuzzy_ms_per_pair": 1e3 * t_sk,
        "skfuzzy_universe_points": sk_n,
        "skfuzzy_pairs_timed": sk_pairs,
        "skfuzzy_over_ours_per_pair": (1e3 * t_sk) / per_pair_ours_ms,
        "vertex_vs_ours_max_dl_mm": float(np.max(np.abs(l_vert - l_ours))),
        "vertex_vs_ours_max_dalpha_deg": float(np.nanmax(dang(a_vert, a_ours))),
        "skfuzzy_vs_ours_max_dl_mm": float(np.max(np.abs(l_sk - l_ours[:sk_pairs]))),
        "skfuzzy_vs_ours_max_dalpha_deg": float(np.nanmax(dang(a_sk, a_ours[:sk_pairs]))),
        "separated_l_cut0_ours": [float(sep_l[0][0, 0]), float(sep_l[1][0, 0])],
        "separated_l_cut0_skfuzzy": [float(sep_sk["l_lo"][0]), float(sep_sk["l_hi"][0])],
        "near_l_cut0_ours": [float(near_l[0][0, 0]), float(near_l[1][0, 0])],
        "near_l_cut0_vertex": [float(near_v["l_lo"][0, 0]), float(near_v["l_hi"][0, 0])],
        "exactness": exact,
    }
