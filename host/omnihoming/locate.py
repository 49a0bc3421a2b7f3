"""Which recorded place am I near? A cheap rotation-invariant ranking, then verification by solve.

``locate(lib, scan)`` answers with the place the robot can home to from here, at any heading:

1. **Bag of edges** (every place, from the library's ``signatures.cells``): a feature's appearance
   — the sign of its gradient, the normalised intensities either side, its range — does not depend
   on the heading. A query feature *finds* a place when one of the place's features lies in a
   neighbouring cell of ``signature.cells``; the score is the smaller of two shares: the query
   features that find the place, each weighted by log(1 + N / places that feature finds) (rare
   appearances weigh more), over n_query; and the place's features found, each weighted by the
   rarest query feature finding it, over n_place. One pass of integer numpy over all the
   library's features (docs/LOCATE.md: why, and figures).
2. **Rotation histogram** (the bag's best ``POOL``): the most pairs alike in appearance that share
   one rotation within ±``TURN_WINDOW_DEG`` (``rotation_histograms``), over √(the place's
   features), orders the pool.
3. **Rotation vote** (the best ``SHORTLIST``): pairs alike in appearance vote, over rotations φ in
   ``HOUGH_STEP_DEG`` steps, for the vector C − T they imply (eq. 2.1); the peak gives φ and the
   ``votes`` that agree, and a robust least-squares fit on those pairs refines φ.
4. **Verification** (the best ``top`` by votes): the full solve (``HOMING_MODE``) of the query,
   turned by φ, against the place (``verify``). A place is held when both counts of consistent pairs
   — the vote's and the solve's ``pairs_used`` — reach ``NEAR_MIN_PAIRS``; of the held places
   inside the method's working range (``NEAR_MAX_MM``) with at least ``NEAR_FIRM_FRACTION`` of the
   best one's support, ``near`` is the nearest; else null with the reason.

When no place of the bag's first ``POOL`` is held, stages 2–4 run again over the next
``SECOND_POOL`` places by the bag (a place 0.6–0.8 m away can have most of its features' appearance
changed beyond the bag's cells; the rotation histogram's tolerance is wider), so the price of the
second look is paid only by a query that has found nothing yet.

Angles: ``rotation_deg`` is φ (a bearing θ here is θ + φ in the place's frame); ``alpha_deg`` the
bearing from the place to here in the place's frame; ``home_heading_deg`` = α + 180° − φ the
heading to drive towards the place, counter-clockwise from the robot's own index mark.
"""

import math
import time

import numpy as np

from omnihoming.errors import EXIT_NOT_ARRIVED, HomingError
from omnihoming.method import rotation
from omnihoming.method import signature as sg
from omnihoming.method.config import DEFAULT
from omnihoming.method.match import admissible
from omnihoming.method.solve import solve

#: Places taken from the bag ranking to the rotation histogram, and from that to the rotation vote.
POOL = 400
SHORTLIST = 48
#: When no place of the pool is held: the next this many places by the bag get stages 2–4 too,
#: and one of them is held with one consistent pair more (more places looked at, more chance).
SECOND_POOL = 800
SECOND_MIN_PAIRS_EXTRA = 1
#: Half-width (degrees) of the rotation histogram's window: parallax of 0.1–0.8 m moves a
#: landmark's bearing difference by up to about this much.
TURN_WINDOW_DEG = 15
#: Places verified with the full solve by default (``--top``).
DEFAULT_TOP = 5
#: The solver mode of verification (robust: a mismatched pair gets weight 0 instead of pulling).
HOMING_MODE = "robust"
#: σ (degrees) of the vote's φ, given to verification's solve: the fit is good to a few tenths of
#: a degree, and every bearing of the turned scan carries that error.
VERIFY_PHI_SIGMA_DEG = 0.5
#: A place is near with at least this many consistent pairs ...
NEAR_MIN_PAIRS = 7
#: ... at most this far (the method's working range, baselines up to 1.5 m); of the held places
#: with at least this fraction of the best one's support, the nearest is ``near``.
NEAR_MAX_MM = 1500.0
NEAR_FIRM_FRACTION = 0.6


def bag_scores(q_codes, lib_cells, starts, ends):
    """Bag-of-edges score of every place (see the module docstring): float array (N,).

    ``lib_cells``: every library feature's cell (``signature.cells``), place after place, place i
    at [starts[i], ends[i]). Each query feature owns one bit; every cell near it carries its bit (a
    lookup table over all cells), every library feature picks up the bits of its cell, each place
    ORs its features' bits, and the bits set say which query features find the place. Queries
    beyond 64 features take several words.

    Both sides count: the query features that find the place, each weighted by
    idf = log(1 + N / places it finds), over the query's features; and the place's features found,
    each weighted by the largest idf of the query features that find it, over the place's
    features. The score is the smaller share: a place that explains the query only with a few of
    its own many features (or the query with a few of its features) ranks low.
    """
    n_places = len(starts)
    nq = len(q_codes)
    if nq == 0 or len(lib_cells) == 0:
        return np.zeros(n_places)
    nb = sg.neighbour_cells(q_codes)  # (nq, 27)
    nonempty = ends > starts
    seg = np.minimum(starts, len(lib_cells) - 1)
    found = np.zeros(n_places)
    lib_w = np.zeros(len(lib_cells))  # per library feature: the largest idf that finds it
    table = np.zeros(sg.N_CELLS + 1, np.uint64)  # the last entry: cell −1 (no cell) finds nothing
    for w0 in range(0, nq, 64):
        part = nb[w0:w0 + 64]
        _fill(table, part, range(len(part)))
        got = table[lib_cells]
        per_place = np.where(nonempty, np.bitwise_or.reduceat(got, seg), np.uint64(0))
        # which query features find each place: (N, 64) bits; a feature that finds many places
        # says little (weight log(1 + N / places found), as inverse document frequency)
        hits = np.unpackbits(per_place.view(np.uint8).reshape(-1, 8), axis=1, bitorder="little")
        df = hits.sum(axis=0, dtype=np.float64)[:len(part)]
        idf = np.log1p(n_places / np.maximum(df, 1.0))
        found += hits[:, :len(part)] @ idf
        # the place side: the bits again in order of falling idf, so that a library feature's
        # lowest bit set is the rarest query feature that finds it
        order = np.argsort(-idf, kind="stable")
        _fill(table, part[order], range(len(part)))
        got = table[lib_cells]
        low = got & (~got + np.uint64(1))
        k = np.log2(np.maximum(low, np.uint64(1)).astype(np.float64)).astype(np.int64)
        lib_w = np.maximum(lib_w, np.where(got != 0, idf[order][k], 0.0))
    n_p = np.maximum((ends - starts).astype(float), 1.0)
    found_p = np.where(nonempty, np.add.reduceat(lib_w, seg), 0.0)
    return np.minimum(found / nq, found_p / n_p)


def _fill(table, rows, bits):
    """``table`` (a word per cell) cleared, then bit k set on every cell of ``rows[k]``."""
    table[:] = 0
    for j, row in zip(bits, rows):
        table[row[row >= 0]] |= np.uint64(1) << np.uint64(j)
    table[-1] = 0


#: Rotation-and-vector vote: φ step (degrees), vector cell (mm), reach (mm), and the appearance
#: tolerance of the pairs that vote (match's step 3 ε, tighter than matching's own).
HOUGH_STEP_DEG = 2.0
HOUGH_CELL_MM = 100.0
HOUGH_REACH_MM = 2000.0
HOUGH_EPS = 1.2


def appearance_pairs(cur, tgt, cfg=DEFAULT, eps=HOUGH_EPS):
    """(current, target) index arrays of the pairs alike in appearance: matching's admissibility
    (``match.admissible``: steps 2–3 and the range limits of steps 1 and 5) with ε = ``eps`` and
    bearings ignored (any heading)."""
    ok, _dtheta = admissible(cur, tgt, cfg.replace(match_epsilon=eps), bearings=False)
    return np.nonzero(ok)


def rotation_histograms(cur, places, cfg=DEFAULT):
    """For each place (a list of feature-array dicts): (count, centres, pairs).

    ``pairs`` are the (current, place) index arrays of the pairs alike in appearance
    (``appearance_pairs``); the best window is the circular one of ±``TURN_WINDOW_DEG`` where the
    most of their bearing differences θ_t − θ_c fall — a rotation most of them share, whatever the
    parallax; ``count`` the features those pairs join, the fewer of the query's and the place's
    (one feature alike in appearance to several counts once); ``centres`` the centres (degrees) of
    the best window and of the best one clear of it.
    A cheaper, coarser form of ``rotation_vote``: it orders the bag's pool, and its centres are where
    the vote looks. All places in one numpy pass (their features stacked).
    """
    n = len(places)
    sizes = np.array([len(p["theta_deg"]) for p in places], np.int64)
    ends = np.cumsum(sizes)
    starts = ends - sizes
    stacked = {k: np.concatenate([p[k] for p in places]) if n else np.zeros(0) for k in
               ("theta_deg", "r_mm", "g", "i_l", "i_r")}
    ci, fj = appearance_pairs(cur, stacked, cfg)
    feature_owner = np.repeat(np.arange(n), sizes)
    owner = feature_owner[fj]
    d = np.floor((stacked["theta_deg"][fj] - cur["theta_deg"][ci]) % 360.0).astype(np.int64) % 360
    h = np.bincount(owner * 360 + d, minlength=n * 360).reshape(n, 360)
    w = TURN_WINDOW_DEG
    c = np.concatenate([np.zeros((n, 1), np.int64),
                        np.cumsum(np.concatenate([h[:, -w:], h, h[:, :w]], axis=1), axis=1)], axis=1)
    win = c[:, 2 * w + 1:] - c[:, :-2 * w - 1]  # win[:, k]: pairs within ±w of k + 0.5°
    k1 = np.argmax(win, axis=1)
    far = np.abs((np.arange(360)[None, :] - k1[:, None] + 180) % 360 - 180) > 2 * w
    k2 = np.argmax(np.where(far, win, -1), axis=1)
    # the distinct features of each side among the pairs in the best window
    inside = np.abs((d - k1[owner] + 180) % 360 - 180) <= w
    nq = max(len(cur["theta_deg"]), 1)
    joined_q = np.bincount(np.unique(owner[inside] * nq + ci[inside]) // nq, minlength=n)
    joined_p = np.bincount(feature_owner[np.unique(fj[inside])], minlength=n)
    counts = np.minimum(joined_q, joined_p)
    order = np.argsort(owner, kind="stable")
    bounds = np.searchsorted(owner[order], np.arange(n + 1))
    out = []
    for i in range(n):
        sel = order[bounds[i]:bounds[i + 1]]
        count = int(counts[i]) if win[i, k1[i]] else 0
        centres = ([k1[i] + 0.5] + ([k2[i] + 0.5] if win[i, k2[i]] > 0 else [])) if count else []
        out.append((count, centres, (ci[sel], fj[sel] - starts[i])))
    return out


def _hough_phis(centres):
    """The vote's rotations: ``HOUGH_STEP_DEG`` steps within ±(``TURN_WINDOW_DEG`` + a step) of
    each centre (degrees, [0, 360), no repeats)."""
    reach = TURN_WINDOW_DEG + HOUGH_STEP_DEG
    grid = np.arange(0.0, 360.0, HOUGH_STEP_DEG)
    near = np.zeros(len(grid), bool)
    for c in centres:
        near |= np.abs((grid - c + 180.0) % 360.0 - 180.0) <= reach
    return grid[near]


def rotation_vote(cur, tgt, pairs, centres):
    """(votes, φ) of the rotation and vector C − T that the most pairs alike in appearance agree on.

    Each pair (j, m) of ``pairs`` says, for a rotation φ, C − T = r_t·u(θ_t,m) − r_c·u(θ_c,j + φ)
    (eq. 2.1 in the place's frame); over φ in ``HOUGH_STEP_DEG`` steps near the rotation
    histogram's ``centres`` the pairs vote on a ``HOUGH_CELL_MM`` grid (each for its cell's 3×3
    neighbourhood, as ``match.vote_vector_mm``). Parallax does not move the peak; ``votes`` is the
    pairs at the peak, and a robust fit on them refines φ below the step. (0, 0.0) when no pair
    votes.
    """
    ci, tj = pairs
    phis = _hough_phis(centres)
    if len(ci) == 0 or len(phis) == 0:
        return 0, 0.0
    half = int(np.ceil(HOUGH_REACH_MM / HOUGH_CELL_MM)) + 1
    side = 2 * half + 1
    cp, sp = np.cos(np.radians(phis))[:, None], np.sin(np.radians(phis))[:, None]
    tt = np.radians(tgt["theta_deg"][tj])
    tc = np.radians(cur["theta_deg"][ci])
    px, py = tgt["r_mm"][tj] * np.cos(tt), tgt["r_mm"][tj] * np.sin(tt)
    qx, qy = cur["r_mm"][ci] * np.cos(tc), cur["r_mm"][ci] * np.sin(tc)
    ix = np.floor((px - (qx * cp - qy * sp)) * (1.0 / HOUGH_CELL_MM)).astype(np.int64) + half
    iy = np.floor((py - (qx * sp + qy * cp)) * (1.0 / HOUGH_CELL_MM)).astype(np.int64) + half
    inside = (ix >= 1) & (ix < side - 1) & (iy >= 1) & (iy < side - 1)
    flat = ((np.arange(len(phis))[:, None] * side + ix) * side + iy)[inside]
    if flat.size == 0:
        return 0, 0.0
    offs = (np.array([-1, 0, 1])[:, None] * side + np.array([-1, 0, 1])[None, :]).reshape(9, 1)
    box = np.bincount((flat[None, :] + offs).ravel(), minlength=len(phis) * side * side)
    best = int(np.argmax(box))
    k, cell = divmod(best, side * side)
    # the pairs that voted for the peak: at its φ, in its cell's 3×3 neighbourhood
    bx, by = divmod(cell, side)
    voters = inside[k] & (np.abs(ix[k] - bx) <= 1) & (np.abs(iy[k] - by) <= 1)
    phi = _fit_rotation(px[voters], py[voters], qx[voters], qy[voters], float(phis[k]))
    return int(box[best]), phi


#: Tukey cut-off (mm) of the rotation fit's residuals.
_FIT_C_MM = 250.0


def _fit_rotation(px, py, qx, qy, phi_deg, iters=4):
    """φ refined by robust least squares over pairs (P, Q): P − R(φ)·Q = C − T for all pairs.

    Linearised about the current φ: P − R(φ)Q ≈ d + δ·J·R(φ)Q (J: a quarter turn), i.e.
    y_x = d_x − δ·q_y, y_y = d_y + δ·q_x with y = P − R(φ)Q, q = R(φ)Q; weighted least squares in
    closed form (eliminating d: δ = (C + (S_y·Y_x − S_x·Y_y)/W) / (Q − (S_x² + S_y²)/W), sums over
    the weights W, S = Σw·q, Y = Σw·y, Q = Σw·|q|², C = Σw·(q × y)), Tukey weights, a few rounds."""
    if len(px) < 3:
        return phi_deg
    phi = math.radians(phi_deg)
    w = np.ones(len(px))
    for _ in range(iters):
        c, s = math.cos(phi), math.sin(phi)
        qxr, qyr = qx * c - qy * s, qx * s + qy * c
        yx, yy = px - qxr, py - qyr
        W, Sx, Sy = w.sum(), w @ qxr, w @ qyr
        Yx, Yy = w @ yx, w @ yy
        Q = w @ (qxr * qxr + qyr * qyr)
        C = w @ (qxr * yy - qyr * yx)
        den = Q - (Sx * Sx + Sy * Sy) / W
        if den <= 1e-9:
            break
        delta = (C + (Sy * Yx - Sx * Yy) / W) / den
        dx, dy = (Yx + delta * Sy) / W, (Yy - delta * Sx) / W
        phi += delta
        u = np.hypot(yx - dx + delta * qyr, yy - dy - delta * qxr) / _FIT_C_MM
        w = np.where(u < 1.0, (1.0 - u * u) ** 2, 0.0)
        if w.sum() < 3:
            break
    return math.degrees(phi) % 360.0


def verify(place_arrays, query_arrays, phi_deg, cfg=DEFAULT):
    """The full solve of the query against one place at the vote's rotation φ (σ
    ``VERIFY_PHI_SIGMA_DEG``, which solve adds to the turned bearings' spreads):
    (solution, matched pairs)."""
    sol = solve(place_arrays, query_arrays, HOMING_MODE, cfg=cfg, details=False,
                rotation=rotation.given(phi_deg, VERIFY_PHI_SIGMA_DEG))
    return sol, _matched(sol)


def _matched(sol):
    """The pair count of a solution (0 without an answer)."""
    return int(sol.uncertainty.get("pairs_matched") or 0)


def _verify_pool(lib, names, scores, pool, q_arrays, top, cfg, needed=None):
    """Stages 2–4 over ``pool`` (library indices, best bag score first): (the candidate dicts of
    the ``top`` verified, each with the ``needed`` support to be held (``NEAR_MIN_PAIRS``); the
    indices that went to the vote)."""
    needed = NEAR_MIN_PAIRS if needed is None else needed
    if len(pool) == 0:
        return [], set()
    tables = lib.feature_tables([names[i] for i in pool])
    arrays = {i: sg.arrays_from_table(tables[names[i]]) for i in pool}
    turn = dict(zip(pool, rotation_histograms(q_arrays, [arrays[i] for i in pool], cfg)))
    # the count over √(place's features): a place with many features gathers more chance pairs
    rank = {i: turn[i][0] / math.sqrt(max(len(arrays[i]["theta_deg"]), 1)) for i in pool}
    short = sorted(pool, key=lambda i: -rank[i])[:max(SHORTLIST, top)]
    ranked = []
    for i in short:
        count, centres, pairs = turn[i]
        support, phi = rotation_vote(q_arrays, arrays[i], pairs, centres)
        ranked.append((support, float(scores[i]), names[i], phi, arrays[i]))
    ranked.sort(key=lambda r: (-r[0], -r[1]))
    cands = []
    for votes, score, name, phi, p_arrays in ranked[:top]:
        sol, matched = verify(p_arrays, q_arrays, phi, cfg)
        used = int(sol.uncertainty["pairs_used"]) if sol.answerable else 0
        cands.append({
            "name": name, "score": round(score, 4), "votes": int(votes), "matched": matched,
            "pairs": used,
            # consistent pairs by both counts: the rotation vote's and the solve's
            "support": min(int(votes), used), "needed": needed,
            "l_mm": _r(sol.l_mm), "alpha_deg": _r(sol.alpha_deg), "rotation_deg": _deg(phi),
            # a "here" answer has a distance but no bearing, so no heading home either
            "home_heading_deg": _deg(sol.home_heading_deg)})
    return cands, set(short)


def locate(lib, scan, top=DEFAULT_TOP, cfg=DEFAULT):
    """Rank ``lib``'s places against ``scan`` (a ``scanfile.Scan``) and verify the best ``top``.

    Returns the answer dict of ``homing locate --json`` (see the module docstring); ``reason`` says
    why ``near`` is null.
    """
    t0 = time.perf_counter()
    q_table = sg.feature_table(scan)
    q_arrays = sg.arrays_from_table(q_table)
    names, cell_blobs = lib.first_stage()
    out = {"near": None, "candidates": [], "searched": len(names), "reason": None}
    if not names:
        out["reason"] = "the library is empty"
        out["locate_ms"] = round(1e3 * (time.perf_counter() - t0), 2)
        return out
    if len(q_arrays["theta_deg"]) == 0:
        out["reason"] = "the scan has no features to compare"
        out["locate_ms"] = round(1e3 * (time.perf_counter() - t0), 2)
        return out
    lib_cells, starts, ends = sg.cells_concat(cell_blobs)
    scores = bag_scores(sg.feature_codes(q_table), lib_cells, starts, ends)
    ranked = np.argsort(-scores, kind="stable")
    first = max(POOL, top)
    cands, voted = _verify_pool(lib, names, scores, ranked[:first], q_arrays, top, cfg)
    if not any(c["support"] >= c["needed"] for c in cands):
        # nothing held: the place may be one whose features' appearance changed more than the
        # bag's cells allow (0.6–0.8 m away), or one the histogram ranked below the shortlist;
        # the pool and the next places by the bag, less those voted on, get the same stages
        again = np.array([i for i in ranked[:first + SECOND_POOL] if i not in voted], np.int64)
        cands += _verify_pool(lib, names, scores, again, q_arrays, top, cfg,
                              NEAR_MIN_PAIRS + SECOND_MIN_PAIRS_EXTRA)[0]
    cands.sort(key=lambda c: (-c["support"], -c["score"]))
    out["candidates"] = cands
    held = [c for c in cands if c["support"] >= c["needed"]]
    ok = [c for c in held if c["l_mm"] is not None and c["l_mm"] <= NEAR_MAX_MM]
    if ok:
        # of the places held about as firmly as the best (two in one room), the nearest
        firm = [c for c in ok if c["support"] >= NEAR_FIRM_FRACTION * ok[0]["support"]]
        out["near"] = min(firm, key=lambda c: c["l_mm"])["name"]
    elif held:
        out["reason"] = ("the best match, %r, is %.2f m away: beyond the method's working range "
                         "(%.1f m)" % (held[0]["name"], (held[0]["l_mm"] or 0.0) / 1000.0,
                                       NEAR_MAX_MM / 1000.0))
    else:
        best = cands[0] if cands else None
        out["reason"] = ("the best candidate%s has %d consistent pairs (%d needed)"
                         % (" (%r)" % best["name"] if best else "",
                            best["support"] if best else 0,
                            best["needed"] if best else NEAR_MIN_PAIRS))
    out["locate_ms"] = round(1e3 * (time.perf_counter() - t0), 2)
    return out


def _deg(v):
    """An angle rounded to 0.01° in [0, 360) (None stays None: an answer without a direction)."""
    return None if v is None else round(float(v) % 360.0, 2) % 360.0


class NotNear(HomingError):
    """``go`` / ``route`` refused: the place asked for is not near here."""

    status = EXIT_NOT_ARRIVED


def require_near(lib, scan, name, top=DEFAULT_TOP):
    """The locate answer for ``scan``, unless another place is near and ``name`` is not within
    reach (among the verified candidates): then ``NotNear`` naming the place that is.

    When no recorded place is recognised as near (``near`` null: e.g. farther than the working
    range, or a weak match), the answer is returned as it is and the homing loop decides: it says
    "lost" on a scan whose match does not support an answer, so nothing is claimed either way.
    """
    lib.get(name)  # an unknown place is bad input, named with the known ones
    answer = locate(lib, scan, top=top)
    if answer["near"] is None or answer["near"] == name:
        return answer
    # another place is nearer, but the one asked for is in reach too: the robot can home to it
    if any(c["name"] == name and c["support"] >= c["needed"] and c["l_mm"] is not None
           and c["l_mm"] <= NEAR_MAX_MM for c in answer["candidates"]):
        return answer
    near = next(c for c in answer["candidates"] if c["name"] == answer["near"])
    raise NotNear("%r is not near here: the robot is near %r (%.2f m); go there first, or "
                  "move within %.1f m of %r" % (name, answer["near"], near["l_mm"] / 1000.0,
                                               NEAR_MAX_MM / 1000.0, name))


def _r(v, nd=2):
    if v is None:
        return None
    v = float(v)
    return round(v, nd) if math.isfinite(v) else None
