"""Other ways to compute the same fuzzy pair (paper eq. 3.2), run beside ours by ``homing bench``.

* :mod:`.vertex` — Dong & Shah's vertex method: f at the 16 corners of each level's box.
* :mod:`.skfuzzy_chain` — scikit-fuzzy 0.5.0's extension-principle operations chained over
  discretised universes, defuzzified by ``skfuzzy.defuzz(…, 'centroid')``.

Each exposes ``cuts(r_t, r_c, theta_t, theta_c, levels)`` returning a dict of (P, K) arrays
``l_lo, l_hi, alpha_lo, alpha_hi`` and ``solve_pair(...)`` returning the defuzzified (l, α).
"""
