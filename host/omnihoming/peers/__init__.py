"""Other ways to compute the same fuzzy pair (paper eq. 3.2), run beside ours by ``homing bench``.

* :mod:`.vertex` — Dong & Shah's vertex method: f at the 16 corners of each level's box.
* :mod:`.skfuzzy_chain` — scikit-fuzzy 0.5.0's extension-principle operations chained over
  discretised universes, defuzzified by ``skfuzzy.defuzz(…, 'centroid')``.

Each exposes ``cuts(r_t, r_c, theta_t, theta_c, levels)`` returning a dict of (P, K) arrays
``l_lo, l_hi, alpha_lo, alpha_hi`` and ``solve_pair(...)`` returning the defuzzified (l, α);
:func:`solve_with` runs the whole solve with one of them as its pair arithmetic.
"""

import numpy as np

from omnihoming.method import solve as solve_mod
from omnihoming.method.config import DEFAULT


def solve_with(engine, target, current, mode="fuzzy", cfg=DEFAULT, pairs=None, rotation=None):
    """``solve`` with a peer's pair arithmetic in place of our exact cuts + centre of area: the same
    matching, fuzzification and fusion, each pair's (l, α) from ``engine(r_t, r_c, theta_t,
    theta_c, levels)`` (inputs (P, 3) arrays of (m, a, b)). ``measured`` mode has no fuzzy
    arithmetic and is solved as usual. No per-pair details (the bench times this path)."""
    prep = solve_mod.pair_inputs(target, current, mode, cfg, pairs, rotation)
    if isinstance(prep, solve_mod.Solution):
        return prep
    if mode == "measured":
        return solve_mod.fuse(prep, *solve_mod.pair_answers(prep), details=False)
    l_pair, a_pair = (np.asarray(x, float) for x in engine(
        *(np.stack(x, axis=1) for x in prep.numbers), solve_mod.levels_for(cfg)))
    return solve_mod.fuse(prep, l_pair, a_pair % 360.0, None, None, None, details=False)
