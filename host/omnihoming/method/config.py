"""The one place for the homing method's constants (matching, fuzzification, cuts, fusion).

Every constant carries its provenance: the paper (Kim et al., "A sensor fusion method on local
homing robot navigation...", §2.4, §3.1, §3.4) or a calibration on simulated scenes whose truth is
known (docs/CALIBRATION.md, with the command that reproduces it). Nothing else in the core defines
a tuning constant; functions take a ``MethodConfig`` (default ``DEFAULT``).
"""

import dataclasses
from dataclasses import dataclass


@dataclass(frozen=True)
class MethodConfig:
    """Constants of matching (§2.4), fuzzification (§3.1), α-cuts (§3.2) and fusion (§3.4)."""

    # --- matching, §2.4 -------------------------------------------------------------------------
    #: Step 1: |θ_c − θ_t| ≤ 30° (paper §2.4 step 1; the robot's heading is fixed between scans).
    match_dtheta_max_deg: float = 30.0
    #: Steps 1 and 5: r̂ < 10 m, the sonar's maximum (paper §2.4); 0 (no echo) never matches.
    match_r_max_mm: float = 10000.0
    #: Step 2: |g_c − g_t| < δ, in σ/deg of the normalised profile. The paper says "chosen
    #: properly"; calibrated (docs/CALIBRATION.md). Edge sign must agree as well (a dark→bright edge
    #: never matches a bright→dark one): implied by δ < |g| for real edges, enforced explicitly.
    match_delta_g: float = 1.5
    #: Step 3: |Δr|/match_r_scale_mm + |ΔI_l| + |ΔI_r| < ε. The paper adds a range and an intensity
    #: (units unstated); we express Δr in units of match_r_scale_mm so ε is dimensionless. Both
    #: sides' mean intensities are compared (paper names I_r only; I_l is the same kind of evidence).
    #: Calibrated (docs/CALIBRATION.md).
    match_epsilon: float = 2.4
    #: Range scale of step 3: a baseline up to 1.5 m changes a range by up to that much.
    match_r_scale_mm: float = 2000.0
    #: Beyond the paper: consensus matching (match.py): a pair is kept when its vector (eq. 3.1)
    #: lies within this distance of the geometric median of the guided pairs (a mismatch like the
    #: paper's (9, 8) is 790 mm off), mm. Calibrated (docs/CALIBRATION.md). 0 = the paper's five
    #: steps alone (no vote, no guided re-match, no check).
    match_consensus_tol_mm: float = 300.0
    #: With fewer guided pairs than this, the voted vector is the consensus (no median of pairs).
    match_consensus_min_pairs: int = 3
    #: Vote grid for the consensus vector (match.vote_vector_mm), mm: about the spread of correct
    #: pairs' vectors (range noise and nearest-echo bias, ~50–100 mm; docs/CALIBRATION.md).
    match_vote_cell_mm: float = 100.0
    #: ... over vectors up to this long (local homing: baselines up to ~1.5 m, docs/METHOD.md; a vector
    #: beyond it cannot be the consensus), mm.
    match_vote_reach_mm: float = 3000.0
    #: Guided re-match window: a current feature must lie within this of where the consensus
    #: vector predicts the target landmark, degrees (bearing noise plus the vector's own error).
    match_guided_dtheta_deg: float = 5.0

    # --- fuzzification, §3.1 (our reading: docs/METHOD.md) --------------------------------
    #: Range: a wide-beam sonar reports the nearest echo in its cone, so the reading at θ̂ is the
    #: true range about half a cone towards the nearer side: short by about cone × slope, where the
    #: slope dR/dθ shows in the feature's constant-range region (edges groups sonar samples within
    #: tol(r̂) = max(RCD_TOL_MM, RCD_TOL_PERMILLE·r̂) of r̂, so the slope is ≈ 2·tol / w_c):
    #:     bias(r̂, w_c) = fz_r_slope_gain · fz_r_cone_deg · tol(r̂) / max(w_c, fz_r_min_wc_deg)
    #: Full cone of the sonar, degrees (HC-SR04 class ~15°, as the virtual sonar's SONAR_CONE_DEG).
    fz_r_cone_deg: float = 15.0
    #: Fitted on calibration scenes (true range by ray casting; docs/CALIBRATION.md): 1.1, and
    #: w_c below 4° does not make the bias larger (the region is then a few sonar samples).
    fz_r_slope_gain: float = 1.1
    fz_r_min_wc_deg: float = 4.0
    #: The long (right) spread carries the bias: b = noise + fz_r_bias_gain · bias. A triangle's
    #: centroid is m + (b − a)/3, so 3 would put r̃'s centre of area at r̂ + bias; the calibrated 1.5
    #: corrects half of it (the shortfalls of one landmark seen from two places partly cancel, and
    #: a wider long side also widens l̃ and α̃, which lowers the pair's fusion weight).
    fz_r_bias_gain: float = 1.5
    #: Both spreads: the sonar's noise (floor + proportional; the virtual sonar's is 3 mm + 0.5 %
    #: rms) widened for what the bias model misses, plus a term growing towards the region's border
    #: (|w_m| / (w_c/2) → 1: the reading there may belong to the neighbouring surface).
    fz_r_base_mm: float = 3.0
    fz_r_rel: float = 0.0
    fz_r_border_mm: float = 160.0
    fz_r_border_pow: float = 2.0
    #: Bearing spread: fz_t_base_deg / (1 + |g| / fz_t_g0), symmetric (a sharp edge locates well).
    fz_t_base_deg: float = 0.3
    fz_t_g0: float = 0.5
    #: Bearing spread floor: the intensity sampling step (0.1°) halved, degrees.
    fz_t_min_deg: float = 0.05
    #: Bounded by the gaps to the neighbouring edges: spread ≤ fz_t_gap_frac · min(w_sl, w_sr).
    fz_t_gap_frac: float = 0.5

    # --- α-cuts and defuzzification, §3.2–3.3 ---------------------------------------------------
    #: Number of α-levels 0, 1/20, …, 1 (project choice: 21 levels).
    levels: int = 21

    # --- fusion, §3.4 ---------------------------------------------------------------------------
    #: K_r' (eq. 3.7) = 300 cm (paper §IV).
    k_r_mm: float = 3000.0
    #: K_θ' (eq. 3.8) = 20° (paper §IV).
    k_theta1_deg: float = 20.0
    #: K_θ'' (eq. 3.8) = 40° (paper §IV).
    k_theta2_deg: float = 40.0

    #: Beyond the paper: in ``fuzzy`` mode, scale each pair's K_r·K_θ by 1/σ² of its own fuzzy
    #: output (σ from the support of l̃, resp. α̃): a pair whose bearing cut is wide (short l against
    #: its range spreads) says little about α. False gives eq. 3.6 exactly. (docs/CALIBRATION.md)
    fuse_spread_weights: bool = True

    # --- robust mode (beyond the paper) ----------------------------------------------------------
    #: Each pair's vector C − T gets a covariance from its fuzzy spreads (a triangle (m, a, b) is
    #: treated as σ = (a + b) / (2·√6), the standard deviation of a symmetric triangle of half-width
    #: (a+b)/2); the fused vector is the generalised-least-squares estimate, iteratively
    #: reweighted with Tukey's biweight on the Mahalanobis residual, cut-off robust_c (4.685 is
    #: Tukey's 95%-efficiency constant).
    robust_c: float = 4.685
    robust_iters: int = 10
    #: Floor on each pair's vector σ (mm), so that no single pair dominates through tiny spreads.
    robust_sigma_floor_mm: float = 3.0
    #: Correlation of the two range readings' errors of one landmark (its reading from T and from
    #: C): the same surface under the same wide beam, so the nearest-echo shortfall the bias model
    #: leaves is much alike from two places 0.3–1.5 m apart. Measured on the calibration scenes
    #: (true ranges by ray casting, pairs matched with the turn known, both readings within 400 mm
    #: of the truth, each error over its σ): 0.585, taken to 0.05 (docs/CALIBRATION.md, step 1b). It
    #: enters each pair's covariance, so a landmark seen from nearly the same direction from both
    #: places (its two shortfalls cancel in r_t·u(θ_t) − r_c·u(θ_c)) weighs more along that
    #: direction than one seen from two sides.
    robust_range_corr: float = 0.6
    #: Robust fusion (and the rotation's joint fit, which weighs pairs as it does) reads r̃ with
    #: this gain on the long side's bias in place of fz_r_bias_gain: its pair vectors start from r̃'s
    #: centroid, r̂ + gain/3 × bias, so 2 corrects two thirds of the expected shortfall, where the
    #: fuzzy path's 1.5 corrects half (its α-cuts and weights use the whole triangle). Searched on
    #: the calibration scenes with the rotation estimated, robust's objective (docs/CALIBRATION.md,
    #: step 1b): 2.0.
    robust_bias_gain: float = 2.0
    #: The fused vector's covariance (GLS, scaled by the residuals' χ²) still misses some of what
    #: the pairs share, so it is scaled by this factor, calibrated so that 95 % of calibration
    #: answers lie within 2σ in l: without it the 95th percentile of |l − l_true| / σ_l was 2.34
    #: (4.6 before the two readings' correlation entered the pairs' covariances; docs/CALIBRATION.md).
    robust_sigma_scale: float = 1.2
    #: A robust answer's position σ (σ_v = √(σ_l² + (l·σ_α)²)) is at least this share of its
    #: distance (``solve._distance_floor``: σ_l and σ_α scaled alike up to it). Its error grows
    #: with the distance (φ's error across, the ranges' along, what each scan sees that the other
    #: does not) as the fits' own covariances do not: of the answers within 100 mm, the error's
    #: median share of l is 0.66 % at 0.3–1.0 m, 0.63 % at 1.0–1.5 m and 0.73 % at 1.5–2.0 m, σ_v's
    #: 1.00 %, 0.68 % and 0.62 %, so within 2σ_v fell to 94.7 % at 1.0–1.5 m and 88.2 % at
    #: 1.5–2.0 m. Chosen on the used rooms 1070000–1089999 and 1140000–1179999 (7,200 scans, main
    #: ceaf3a3's answers) and the far band of rooms 1315000 onwards (baselines 1.5–2.0 m): the round
    #: share that brings both bands to 95 % or more (0.6 %: 96.3 % and 94.7 %; 0.8 %: 97.9 % and
    #: 97.9 %; 0.3–1.0 m 98.5 → 98.9 %; the bands by the answer's own distance). σ only widens:
    #: no answer moves, none is refused. docs/ROTATION.md, "An answer's σ at its distance". 0: none.
    robust_sigma_per_distance: float = 0.008

    # --- rotation between the scans (beyond the paper; rotation.py, docs/ROTATION.md) -------------
    #: Basins: the (φ, C − T) vote's φ grid, degrees (a landmark 3 m away moves 52 mm for half a
    #: step: within the vote's 3×3 cells of 100 mm)
    rot_hough_step_deg: float = 2.0
    #: ... and its translation cells, mm: a φ's score is its best window of 2×2 cells (300 mm,
    #: about the spread of a landmark's pairs' vectors: matching's 3×3 cells of 100 mm)
    rot_vote_cell_mm: float = 150.0
    #: Peaks of the vote closer than this are one basin, degrees.
    rot_peak_sep_deg: float = 4.0
    #: Two fitted φ closer than this are one answer, degrees.
    rot_merge_deg: float = 1.5
    #: Vote peaks fitted at most (strongest first; 6 gave the same answers on the development
    #: scenes, docs/ROTATION.md).
    rot_max_basins: int = 4
    #: Only basins whose vote reaches this share of the best basin's are fitted.
    rot_basin_min_score: float = 0.5
    #: Fit rounds per hypothesis: the first from the vote's pairs, each further one matches again
    #: at the fitted pose.
    rot_rounds: int = 2
    #: ... and the fits matched again in each further round: the best this many by support (4 gave
    #: the same answers on the development scenes).
    rot_refine: int = 2
    #: The joint fit's biweight cut-off starts these many times wider than its final value (a
    #: basin's centre is up to a degree off: centimetres per landmark), then stays at the final.
    rot_anneal: tuple = (8.0, 4.0, 2.0)
    #: A screening fit (every hypothesis but the chosen and its alternative) stops when φ moves
    #: less than this, radians (0.006°: far below the hypotheses' spacing); the chosen ones
    #: settle to rot_settle_tol_rad.
    rot_screen_tol_rad: float = 1e-4
    #: The chosen pose's settling fit (its covariances following φ) stops when a step moves φ by
    #: less than this, radians (6·10⁻⁴ °; C − T by less than 10⁴ × this in mm), or after
    #: robust_iters steps. Its steps shrink about 0.4× each, so what is left is below 10⁻⁵ rad:
    #: 1e-7 took 10 steps on the bench's timing pair (the cap), this 7. Not tuned: on the 341
    #: pairs of tools/rotation_equivalence.py it moves no φ by more than 0.0008° and no answer by
    #: more than 0.016 mm, and the changed-world tables (the project's sets, rooms 190000 and
    #: 280000) and the bench's turned figures are the same to the figure they are quoted to.
    rot_settle_tol_rad: float = 1e-5
    #: The settling steps are Newton's on the biweighted objective (the weights' change with the
    #: pose taken into the step, rotation._gauss_newton_many), where its matrix is positive
    #: definite; else, and with this false, reweighting's (Gauss–Newton at fixed weights). The same
    #: fixed point, in 4 steps instead of 10 on the bench's timing pair. Measured, not chosen on
    #: answers (docs/ROTATION.md, "What it costs", Newton's steps to settle): of the 341 pairs of
    #: tools/rotation_equivalence.py 281 answers move, φ by at most 0.038° and none by more than
    #: 0.14 mm; per-pair robust answers on the project's 220 and rooms 550000, 555000, 325000,
    #: 345000 and 400000 onwards (changed pairs and twins) keep their unanswered, confident wrong
    #: and within-2σ counts.
    rot_settle_newton: bool = True
    #: ... and a Newton step of less than this (radians; C − T less than 10⁴ × this in mm) ends
    #: the settling fit: what it leaves is about its square (on the bench's timing pair steps of
    #: 3.0·10⁻³, 3.9·10⁻⁴, 1.6·10⁻⁵, then 6·10⁻⁷ rad), far below rot_settle_tol_rad. Measured,
    #: not chosen on answers (docs/ROTATION.md, "What it costs", a Newton step ends sooner): of
    #: the 341 pairs 76 answers move, φ by at most 0.0005° and none by more than 0.003 mm; the
    #: same six sets' per-pair robust answers keep their counts and medians.
    rot_settle_newton_tol_rad: float = 1e-4
    #: The pairs' covariances (from their fuzzy spreads) understate the scatter of their vectors
    #: by about robust_sigma_scale; the joint fit's biweight cut-off is robust_c × this, so a pair
    #: counts as consistent out to robust_c of its real scatter.
    rot_cov_scale: float = 2.3
    #: φ is fixed only with at least this many consistent pairs (sum of biweights, each ≤ 1): three
    #: unknowns (φ, C − T), two equations per pair, so one pair never fixes it; two pairs do (their
    #: weights sum to 1.8–2.0) when the rest of the evidence (the pose check) holds: chosen with the
    #: choice's constants below (tools/rotation_choice.py, 1.5 against 2.0).
    rot_min_pairs: float = 1.5
    #: A φ fixed on fewer consistent pairs than this leaves the fit's residuals 2·support − 3 < 3
    #: degrees of freedom: too few to say how far off φ is (two pairs of a box that moved agree
    #: with each other exactly). There the range profiles' registration runs over every φ as where
    #: the features fix none, and the distance of its φ nearby from the fit's joins σ_φ.
    rot_few_pairs: float = 3.0
    #: A features' pose (no echoes' pose) of fewer than rot_decisive_pairs whose σ_φ is this
    #: many degrees or more is refused (``rotation._loose_turn``); 0: off. Found on the verdict
    #: rooms 350000 onwards (351013/0, furniture: a quarter turn on 3.5 pairs, σ_φ 4.4°, 1262 mm
    #: off with σ_v 109 mm). On the features' answers of ten ranges (325000, 335000, 340000–355000,
    #: 370000–385000; changed pairs and twins, 6,000 scans) the four with σ_φ of 3.5° or more
    #: were all wrong (82–1262 mm off); the right ones (≤ 40 mm) had 3.1° at most. Not asked of
    #: a fit a prior turn joined (its σ₀ holds φ; with a 5° prior the bar refused 7 of 440, two
    #: of them right).
    rot_max_sigma_few_deg: float = 3.5
    #: Two fitted φ farther apart than this are distinct explanations, degrees.
    rot_distinct_deg: float = 5.0
    #: The pose check (range profiles moved into each other's pose, parallax included): two echoes
    #: agree within this log-range difference; the vote's peaks beyond the strongest few whose
    #: pose the profiles confirm best are fitted too, this many.
    rot_pose_tol: float = 0.1
    rot_pose_basins: int = 2
    #: ... chosen among the vote's strongest rot_max_basins × this peaks.
    rot_pose_pool: int = 6
    #: A scene whose strongest vote peaks already tell (rotation._decisive) is answered from
    #: their fits alone: the chosen one holds this many consistent pairs or more, ... (Chosen on
    #: the development rooms 170000+, 180000+, 245000+ and 255000+, 60 pairs a set, 1,920
    #: pair-scans, against the whole estimate: at 10, 792 took the shortcut and two of them, of
    #: 11.6 and 12.0 pairs, ended at another fixed point 0.9–1.2° away, 77 and 104 mm off where
    #: the whole estimate's range-profile check found the right one; at 14, 464 take it, none
    #: moves φ by more than 0.36° or an answer by more than 3.4 mm; on rooms 250000+, looked at
    #: after the choice, every figure of the changed-world table came out the same both ways.)
    rot_decisive_pairs: float = 14.0
    #: ... a pose check (the edge check without range profiles) of this or more, ...
    rot_decisive_pose: float = 0.5
    #: ... leads every distinct one of them by this much evidence, ...
    rot_decisive_margin: float = 10.0
    #: ... and every other peak of the vote has less than this share of its votes (0 pairs: off).
    #: These three were set, not searched, each well past the bar the whole estimate applies, so
    #: that only the pairs bar above decides how many scenes take the shortcut (it was chosen with
    #: these held): a pose check of 0.5 is over three times the most any wrong pose reached on the
    #: development scenes (0.15, rot_min_pose), a lead of 10 five times rot_margin, and a rival peak
    #: of half the votes is one the vote cannot rank alone.
    rot_decisive_score: float = 0.5
    #: The shortcut is first tried on a coarse vote (rotation._Votes.coarse): every
    #: rot_vote_coarse_stride-th φ row of the vote counted, then the rows around those whose
    #: count comes within this share of the best of them (rot_vote_coarse_share), each with its
    #: exact score; the strong peaks' screening fits stop at rot_decisive_screen_tol_rad. Where
    #: that does not answer, the whole vote is counted (the rows not counted yet) and the shortcut
    #: tried as before, so that no other scene's estimate changes. Measured, not chosen on
    #: answers (docs/ROTATION.md, "What it costs", the shortcut on a coarse vote): the bench's
    #: timing pair counts 68 of the 180 rows; of the 341 pairs of tools/rotation_equivalence.py 67
    #: answers move, φ by at most 0.0006° and none by more than 0.03 mm; per-pair robust answers
    #: on the project's 220 and rooms 470000, 475000, 325000, 345000 and 400000 onwards (changed
    #: pairs and twins) keep their unanswered, confident wrong and within-2σ counts.
    rot_vote_coarse_stride: int = 3
    rot_vote_coarse_share: float = 0.35
    rot_decisive_screen_tol_rad: float = 1e-3
    #: A fit's evidence is its support (consistent pairs) + this × its pose check (the share of
    #: echoes in [0, 1] that agree): on the development scenes a wrong pose collects 3–5 pairs by
    #: chance with 0.03–0.15 of the echoes, the true one 0.2–0.7 (docs/ROTATION.md) ...
    rot_pose_weight: float = 15.0
    #: ... + this × its edge check (the share of edges an edge of the other scan of the same sign,
    #: moved into the pose, predicts within rot_edge_tol_deg: positions, not intensities) — only
    #: where the scans carry no range profiles (a file of features alone), and in ranking the
    #: vote's weaker peaks (``_hypotheses``). Where they carry them, the pose check reads the same
    #: positions better: with the range profiles' poses among the hypotheses and sparse rooms among
    #: the development scenes, every combination of the grid with a weight on the edge check beside
    #: the pose check fixed more φ wrong or refused more (tools/rotation_choice.py).
    rot_edge_weight: float = 15.0
    rot_edge_tol_deg: float = 1.0
    #: φ is fixed only when the chosen fit's evidence exceeds every distinct alternative's by this
    #: much, and only when it reaches rot_min_evidence at all; otherwise the scans cannot tell.
    #: The six (these, the two weights, rot_min_pose and rot_min_pairs) chosen on development
    #: scenes apart from the evaluation's (tools/rotation_choice.py, 470 pairs, a third of them
    #: in sparse rooms; docs/CALIBRATION.md "The rotation's choice"): of the grid, the fewest pairs
    #: refused (51) with 3 φ fixed more than 3° off (all three within 5°), where the constants
    #: before had 5 and 61.
    rot_margin: float = 2.0
    rot_min_evidence: float = 7.0
    #: ... and, where the scans carry range profiles, only when the chosen pose's pose check reaches
    #: this: every φ fixed right on the development scenes had 0.16 or more, wrong poses 0.03–0.15
    #: (docs/CALIBRATION.md: added after a wrong pose with 0.10 was seen on an evaluation set).
    rot_min_pose: float = 0.12
    #: σ_φ = this × the joint fit's σ (χ²-scaled): calibrated so that 95 % of the calibration
    #: scenes' rotation errors lie within 2σ_φ (at 1.0 the 95th percentile of |error| / σ was 2.17
    #: aligned, 1.97 turned; 3.4 before the readings' correlation entered the fit; docs/ROTATION.md).
    rot_sigma_scale: float = 1.1

    #: The range profiles' registration (ranges.py), consulted where the features alone cannot fix
    #: the rotation: every φ this far apart, degrees (a landmark 4 m away moves 70 mm for half a
    #: step: within the blur) ...
    rot_range_step_deg: float = 2.0
    #: ... every translation on a grid of these cells, mm (about a nearest echo's scatter from two
    #: places), a grid this many cells a side (12.8 m: a room of 8 m seen from inside, its echoes
    #: within 9 m, and no translation beyond match_vote_reach_mm) ...
    rot_range_cell_mm: float = 100.0
    rot_range_grid: int = 128
    #: ... the target's echoes blurred by a Gaussian of this σ in cells (150 mm: the echoes' scatter
    #: and a half step of φ at 4 m) ...
    rot_range_blur_cells: float = 1.5
    #: ... and the strongest this many distinct φ are fitted as hypotheses (on the development
    #: scenes the true pose was the strongest in 42 of 50 sparse pairs, among the first three in 45).
    rot_range_poses: int = 6

    #: The echoes registered point by point (echofit.py), where the features fix no rotation or fix
    #: it on fewer than rot_few_pairs pairs. Placing each echo on its surface: a neighbouring
    #: reading is farther when it exceeds r by this many of the sonar's noise (the virtual sonar's:
    #: 3 mm + 0.5 % of the range rms, boards/virtual/sensors.py) ...
    echo_plateau_sigmas: float = 2.5
    echo_noise_mm: float = 3.0
    echo_noise_rel: float = 0.005
    #: ... each point's normal from the points within this, mm (a box's side is 300 mm or more) ...
    echo_normal_mm: float = 150.0
    #: ... a fit needs this many points paired (and a cloud this many echoes) ...
    echo_min_points: int = 5
    #: ... and runs this many Gauss–Newton steps at most, this many at each stage of the annealing:
    #: a point is paired within reach_mm of its nearest, weighted by the biweight of its residual
    #: along the normal with cut-off cut_mm (from a start 300 mm off down to the echoes' scatter
    #: after placing, ~20–40 mm). Tried on development pairs (rooms 84000 onwards) from starts
    #: 180 mm off the truth: the stages of one fixed reach and cut-off of 100 / 60 mm left 9 of 25
    #: unconverged, these none.
    echo_iterations: int = 30
    echo_stage_iterations: int = 5
    echo_reach_mm: tuple = (600.0, 400.0, 250.0, 150.0)
    echo_cut_mm: tuple = (400.0, 250.0, 150.0, 80.0)
    #: ... stopping early, in the last stage, once a step moves φ less than this (radians: 0.0006°,
    #: 0.04 mm at 4 m) and C − T less than this (mm): far below the echoes' scatter after placing
    #: (20–40 mm), so a fit that ran on would move its answer by nothing its σ could show. The
    #: normal equations get this ridge only so that a fit of points all on one line — a single
    #: wall, singular along it — still solves (against a diagonal of at least the paired points'
    #: weights in C − T and their Σ r² in φ: five or more points, metres away); the slide check
    #: (echo_slide_mm) then refuses such a fit. Set with the fit, not searched.
    echo_converged_rad: float = 1e-5
    echo_converged_mm: float = 0.05
    echo_ridge: float = 1e-9
    #: Two fitted poses within rot_distinct_deg whose C − T differ by more than this are distinct
    #: explanations too (a corridor's: the same walls, slid along), mm.
    echo_distinct_mm: float = 300.0
    #: The best fit fixes the pose when it lays at least this share of the current echoes onto the
    #: target's and leads every distinct fit by this much; σ = this × the fit's own (its residuals
    #: are correlated along a wall, which the normal equations do not know). Chosen on development
    #: pairs apart from the evaluation's (tools/rotation_choice.py --echoes, the 78 sparse pairs
    #: the features fix no φ or few pairs; docs/CALIBRATION.md, "The echoes' registration"): the
    #: middle of the grid's region with no answer off by more than max(100 mm, 3σ) (0.5–0.55 ×
    #: 0.1–0.15; 0.45 × 0.1 had 3, 0.5 × 0.05 one), 27 refused; the σ scale the smallest of the
    #: grid with 95 % of the answers within 2σ (3.0: 94.1 %, 3.5: 96.1 %). Tried again with the
    #: checks added since (echo_confirm_pairs, echo_alone_margin, echo_prefer_best) on the
    #: development rooms named at echo_confirm_pairs: 0.45 (and 0.35 for two readings that agree)
    #: answered 12 more of their pairs (7 changed, 5 twins), none wrong, but gave a confident wrong
    #: answer on the confirmation rooms 250000 onwards (251 mm off, σ_v 14 mm, the echoes laying
    #: 44 %): kept at 0.5.
    echo_min_inliers: float = 0.5
    echo_margin: float = 0.1
    echo_sigma_scale: float = 3.5
    #: Besides the registration's poses, the features' this many best-supported fits (with
    #: rot_min_pairs or more) start a fit of the echoes too (a rectangular room's half turn).
    echo_feature_starts: int = 3
    #: Where the fits from those starts leave the pose undecided (the best short of
    #: echo_min_inliers or within echo_margin of a distinct one), each registration pose's φ is
    #: fitted from its this many best translations (``rotation._more_translations``; 1: only the
    #: best). People and a moved box lay echoes onto a wall, and the best translation of the true
    #: φ can be an alias of it along the wall: of the 30 unanswered scans of rooms 405000 onwards,
    #: 16 had the truth's pose reached by the echoes' fit from a second to fourth local maximum of
    #: the score at the true φ or at a registration pose's φ, not from the best.
    #: Chosen (with echo_far_inliers) on the development rooms 430000, 435000 and 440000 onwards
    #: (60 pairs a set, changed pairs and twins: 1,800 scans) with twenty used ranges 160000–405000
    #: (12,000 scans); confirmed on 445000 onwards. Both rules together: 430000 12 → 12 changed
    #: pairs unanswered, twins 5 → 5; 435000 30 → 28, 14 → 12; 440000 25 → 22, 11 → 11; 445000
    #: (the confirmation) 13 → 13, 5 → 5, nothing changed; the used ranges 39 changed pairs and
    #: 5 twins more answered, 3 and 1 fewer (half turns laying more found among the new starts:
    #: an honest refusal). Every answer added 1–34 mm off (median 8.6), none confidently wrong.
    #: Cost: about 12 more fits of the echoes and 6 score images, only on the undecided estimates.
    echo_more_translations: int = 3
    #: A pose the features fix on fewer consistent pairs than this (but rot_few_pairs or more) is
    #: laid by the echoes from there, and their fit, when it lays echo_min_inliers and stays that
    #: explanation, gives the answer (docs/ROTATION.md). 6: in the sparse development rooms
    #: (84000 onwards) the fixed poses keep 3–6 consistent pairs, 25–190 mm off where the echoes
    #: are 3–10 mm off; in the evaluation's kind of room (83000 onwards) 5–11. Taken as set, not
    #: searched: with it the sparse twins' p90 went from 49–80 mm to 18–36 mm, none wrong.
    echo_refine_pairs: float = 6.0
    #: ... and a pose fixed on more pairs is laid by the echoes from there too, and their fit,
    #: when it lays echo_min_inliers, stays that explanation and does not slide, gives the answer
    #: in the same way (so many pairs are not refuted by the echoes: the refusals below apply under
    #: echo_refine_pairs only). The features' position errs where a pair or two are of things that
    #: moved and where parallax is large; the echoes laid from their pose end within millimetres.
    #: There φ stays the features' (their bearings fix it better than the echoes' surfaces: on
    #: the default world the echoes' φ is 0.3–0.5° off where the features' is within 0.2°), C − T
    #: is the echoes'. On the four development bases named at echo_confirm_pairs (a replay on
    #: their 1,838 features-carried answers): errors over 40 mm 27 → 6, none new; with the checks
    #: below, changed median / p90 from 6.6–7.2 / 31–38 mm to 5.5–6.2 / 25–28 mm on each base
    #: (docs/ROTATION.md, "Chosen on several rooms at once"). Costs one echoes' fit per estimate.
    #: Not above rot_decisive_pairs: with 14 pairs or more the features' position had no error
    #: over 40 mm on any of the five bases, with or without the echoes (median 0.6 mm better).
    echo_refine_all: bool = True
    #: ... and where the echoes fitted from such a pose lay fewer than this share, the range
    #: profiles refute it: no answer (the features of three to six pairs matched on things that
    #: moved). Below every right pose's on the development pairs (0.36 and more; the three right
    #: answers of this kind there laid 0.37–0.45); a room of the fresh rooms 97000 onwards (seen
    #: after the choice of the others, docs/CALIBRATION.md) had a pose 0.78 m off with 0.24.
    echo_confirm_inliers: float = 0.3
    #: The features' fit at the echoes' pose is a second reading of C − T: where the two differ by
    #: more than this many of their combined σ, the difference joins the echoes' σ (a slide along
    #: a wall that people or a moved box pulled the echoes into; the features' own fit of two or
    #: three pairs is often 100–300 mm off where the echoes are right, and says so in its σ).
    echo_conflict_sigmas: float = 3.0
    #: A fit that, slid by each of these (mm) one way along its least-fixed direction, still lays
    #: this share of the points it lays fixes no position along it (echofit.slides): no answer
    #: from the echoes. On the development pairs the echoes' 141 answers kept at most 0.70 of
    #: their points 200–400 mm away, a pose slid 362 mm along a wall 0.86–0.96 (docs/CALIBRATION.md).
    echo_slide_mm: tuple = (200.0, 300.0, 400.0)
    echo_slide_share: float = 0.85
    #: The echoes' pose (where the features fix no φ or few pairs) that the features do not
    #: confirm — fewer than rot_min_pairs consistent pairs at it, and an edge check
    #: (rot_edge_tol_deg) below this many times what a pose unrelated to the scans gets by chance
    #: (rotation._edge_chance) — must pass the choice's own bar (rot_min_evidence, and a lead of
    #: rot_margin over every distinct fit): the echoes and the pose check read the same range
    #: profiles, and a room's outline turned by a quarter turn can fit its echoes better than the
    #: truth. On development rooms 130000 onwards (five sets of 60 pairs, changed and unchanged)
    #: and 84000–88000 (the echoes' own, 190 pairs), with no feature pair at the echoes' pose:
    #: right poses had 2.6–64 × chance, a few 0 × (plain boxes whose edges another side shows);
    #: the wrong one (65° off, 1566 mm, σ_v 15 mm) 0 ×, as two pairs a held-out check on rooms
    #: 120000 onwards found (rooms 122000 and 124000: a quarter turn each, 0 × and 1.6 ×; those
    #: rooms are therefore no longer held out for this constant). Twice chance: the round figure
    #: between 1.6 and 2.6.
    #: Checked on rooms 140000 onwards (the same five sets; not used to choose this): its four
    #: confident wrong answers (quarter turns, 0.7–1.1 m off) refused, one right answer refused.
    echo_edge_chance: float = 2.0
    #: The features' best explanation contradicts an echoes' pose (rotation._echo_pose) that it is
    #: distinct from and that keeps fewer than rot_min_pairs pairs, when it is refused only for its
    #: evidence (rot_min_pairs or more pairs, pose check rot_min_pose or more, a lead of rot_margin
    #: over every distinct fit) and its features-only evidence (support + rot_edge_weight × edge
    #: check; the pose check reads the echoes' own range profiles) leads the echoes' pose's by
    #: rot_margin: no answer. No constant of its own. Found on a held-out check (rooms 210000+:
    #: light room 212009 pair 2, the echoes' pose 92° off, 1430 mm, σ_v 11 mm; features' lead
    #: 7.3 against 1.3); on development rooms 150000 onwards it refuses no answer.
    echo_features_contradict: bool = True
    #: A pose the features fix on fewer than echo_refine_pairs pairs, from which the echoes' fit
    #: moves to another rotation (rotation._echoes_leave: φ beyond rot_distinct_deg; C − T alone
    #: may slide along a wall — counted too, it refused a right twin of the development rooms,
    #: 3.8 mm off), is not confirmed by the range profiles: no answer (instead of the features'
    #: pose). Found on a held-out check, rooms 210000 onwards (three confident wrong answers, the
    #: features 6–166° off on 3.5–5.2 pairs, the echoes moving 5.5–11.6° away); on development
    #: rooms 150000 onwards it refuses the two confident wrong answers there (106° and 174° off,
    #: the echoes moving 8.4° and 24.5°) and no right answer; rooms 155000 onwards unchanged.
    echo_refine_refutes: bool = True
    #: A features' pose of rot_few_pairs or more that a later check refuses (the echoes laid from
    #: it refute it, its turn is loose, it lays fewer echoes than its distance predicts) leaves
    #: the features fixing no φ: the echoes' own search then runs as where the features fix none
    #: (``rotation._echoes_after_refusal``: the registration over every φ, ``_echo_pose`` with
    #: every check of theirs, the near checks again); False: such a pose is no answer, as before
    #: (the search ran only where the features fixed none or fewer than rot_few_pairs). Found on
    #: rooms 730000 onwards (734000 pair 0, sparse: the features' 3.5 pairs fix φ only to ±25°,
    #: the echoes lay 80 % at the truth). On the unanswered scans of rooms 730000 and 735000
    #: onwards (46): 1 changed pair and 1 twin answered (2.4 and 12.5 mm off, within 2σ_v), none
    #: wrong; on 740000 and 745000 onwards (51, nothing chosen on them): 2 changed pairs (3.1 and
    #: 28.6 mm off, within 2σ_v), none wrong; on the project's sets (60 a set, 14): 1 (64272 pair
    #: 1, 39.3 mm off with σ_v 12.4 mm: not within 2σ_v, not confidently wrong). With
    #: echo_next_poses: docs/ROTATION.md "More of the echoes' search".
    echo_after_refusal: bool = True
    #: Where the echoes laid from the registration's rot_range_poses strongest poses lay under
    #: echo_min_inliers at best, its next this many distinct φ are laid too
    #: (``rotation._next_poses``); 0: off. People and a moved box take the truth's echoes, so its
    #: φ can rank below the room's outline turned (room 733004 pair 2: the truth's φ the
    #: registration's eighth, the six strongest 56–162° from it). Ten poses everywhere instead
    #: (rot_range_poses 10) answered 4 more changed pairs of rooms 730000 and 735000 onwards, but
    #: on 740000, 745000 and the project's sets refused three right answers the six had given (a
    #: new runner-up laid nearly as well); only where the six lay too few, those stay answered.
    #: Chosen after those rooms were seen; checked on rooms 650000 and 655000 onwards (with
    #: echo_after_refusal, 1,200 scans: changed pairs unanswered 54 → 52, twins 23 → 22, 5–15 mm
    #: off, each within 2σ_v; no confident wrong answer added, no answer moved). Four: the ten
    #: tried. Measured on all seven ranges: docs/ROTATION.md "More of the echoes' search".
    echo_next_poses: int = 4
    #: The line sensors' word on an echoes' pose the echoes would refuse (two poses laid alike,
    #: no feature to confirm it, the features' best elsewhere, or alone without a lead):
    #: ``rotation.light_at`` — the log intensities the two scans read where the pose says they
    #: see one surface, correlated — of echo_light_best or more at the pose and under
    #: echo_light_other at every pose of another turn laid within echo_alone_margin of it takes it
    #: (``rotation._light_agrees``; every later check applies); 0: off. A room's outline turned
    #: lays the echoes, but puts walls of other albedos where the truth's were; a light that
    #: changed on one side moves part of the correlation, over the whole room hardly any. Found on
    #: rooms 730000 onwards (734002 pair 3: 0.93 at the truth, −0.45 at the half turn laid 58 %
    #: against 67 %); at the truth of ten refused pairs probed 0.60–0.96, at their half turns
    #: mostly below 0, but some quarter turns 0.45–0.87 (so the best's bar and the rivals' both).
    #: The bars are round figures, not tuned. On every unanswered scan of rooms 730000, 735000
    #: (chosen on), 740000, 745000, 650000, 655000 and the project's sets at 60 a set (checked;
    #: 178 scans, main at d83cbad): 2 changed pairs answered (3.7 and 13.3 mm off, within 2σ_v)
    #: and one twin (735002/3's: φ 0.6° off, 355 mm off along a wall with σ_v 943 mm), no
    #: confident wrong answer. Fewer than echo_light_min_points seen each way: no reading.
    echo_light_best: float = 0.5
    echo_light_other: float = 0.0
    echo_light_min_points: int = 8
    #: The light among poses laid alike under the echoes' bar (``rotation._light_under_bar``;
    #: docs/ROTATION.md "The light among poses laid alike"): where the echoes' best lays under
    #: echo_min_inliers and no other rule takes it, of the poses laid within echo_margin of it
    #: the one the line sensors read most alike (``light_at``) is taken when it lays
    #: echo_light_under_inliers or more, reads echo_light_under_best or more and every one of
    #: them of another turn reads echo_light_under_gap less (every later check applies); 0: off.
    #: People and a moved box take the truth's echoes, so it lays about as many as the room's
    #: outline turned; the light tells them apart where walls of other albedos stand at the
    #: outline. Chosen on rooms 790000, 795000 and 800000 onwards (60 pairs a set, 1,800 scans):
    #: of 48 scans refused there for "lay at best", the pose the light picks was the truth in 17,
    #: and in 8 of them (laying 0.40 or more) it read 0.80–0.98 with every other turn laid within
    #: echo_margin 0.57 or more lower; no wrong pose laying 0.40 or more read 0.75. The round
    #: figures between: 0.75 and a gap of 0.4 (two wrong quarter turns met since, 814004/0 and
    #: 834012/1's twin, read 0.88 and 0.91 with a pose near the truth 0.25 and 0.26 lower: refused
    #: by the gap). Looser (0.6, a gap of 0.2, laying 0.3) gave 814004/0 542 mm off with σ_v 12 mm.
    echo_light_under_best: float = 0.75
    echo_light_under_inliers: float = 0.4
    echo_light_under_gap: float = 0.4
    #: The same light where the echoes' best lays echo_min_inliers or more but a pose of another
    #: turn lays within echo_margin of it and nothing else tells them apart ("two poses about
    #: equally well"): the pose the light picks by those bars is taken, and the share it reads
    #: through the target's surfaces does not refuse it (``rotation._net_behind``: in a changed
    #: room the current scan sees past where a moved box stood, so the truth reads through and its
    #: half turn need not); every other later check applies (``rotation._echo_pose``; False: off).
    #: Found on the first scans of go's trials in sparse changed rooms (seeds 1201–1231, world
    #: seeds 297080–297119, 240 scans: 33 unanswered, the truth among the fitted poses in 12):
    #: 1201's trial 50, the truth laying 70.2 % and reading 0.99, its half turn 70.5 % reading
    #: 0.48 and 12 % less through — now 7 mm off with σ_v 8 mm. No new bar: the light's of
    #: echo_light_under_best and echo_light_under_gap. The net share's own case (533009/2, both
    #: sides) stays refused. Measured: docs/ROTATION.md "The light between two poses laid alike".
    echo_light_two_poses: bool = True
    #: An echoes' pose of few pairs whose edges line up under echo_edge_chance times chance
    #: (``rotation._few_pairs_edges``) is kept where the line sensors name it
    #: (``rotation._light_names``: it reads echo_light_under_best or more and every pose of
    #: another turn the registration proposed laid within echo_alone_margin of it reads
    #: echo_light_under_gap less); the later checks apply (False: off). In a sparse room the
    #: echoes' φ can be a degree or two off the truth's and the edges, read within
    #: rot_edge_tol_deg, then miss: go's seed 1221, trial 52's first scan lays 75 % of the echoes
    #: with no other turn within 29 %, its edges 2.0 times chance at the echoes' φ (1.4° off)
    #: and 12 times at the truth's; the light reads 0.78. Now 13 mm off with σ_v 102 mm. The
    #: rule's own case (682004/3's twin, a quarter turn on 2.5 pairs) reads −0.34: still refused.
    echo_few_pairs_light: bool = True
    #: Where neither reading fixes the pose alone — the features' best explanation is refused for
    #: its margin or its evidence (held on rot_min_pairs or more and no fewer than its runner-up's,
    #: its pose check rot_min_pose or more), the echoes' best lays echo_min_inliers or more but leads its runner-up by less than
    #: echo_margin — and the two are the same explanation (rotation._corroborated), that pose is
    #: the answer. Chosen on development rooms apart from every set the project uses (140000
    #: onwards, 300 changed pairs and their twins; docs/ROTATION.md, "Two readings that agree"):
    #: of the 23 pairs refused there, 5 had the two agree with different runners-up, all within
    #: 3° of the true φ (answered 6.5–11.2 mm off); no pair whose features or echoes were wrong
    #: had them agree. Where the two runners-up are one pose (a half turn both doubt: the
    #: symmetric corridor's, development room 84005 pair 2's) they do not corroborate. Rooms
    #: 145000 onwards, seen after: 20 → 19 refused, none wrong added. False: each reading must
    #: fix the pose alone.
    echo_corroborate: bool = True
    #: The feature pairs matched at an echoes' pose confirm it (``rotation._echo_pose``: otherwise
    #: its edges must, or it passes the choice's own bar) only from this many: matched guided by the
    #: pose's own C − T, two pairs agree with whatever pose the echoes name, and fewer than
    #: rot_few_pairs leave the fit no residual to say otherwise. Chosen, with the three below, on
    #: development rooms 160000, 170000, 180000 and 240000 onwards at once (the five changed sets'
    #: kinds, 60 pairs each from base, base + 1000, … + 4000, and their unchanged twins: 2,400
    #: scans; CHANGED-WORLDS.md "Used ranges"), then checked on rooms 250000 onwards. On the four
    #: bases, 10 confident wrong echo answers (changed and twins): 5 had 1.97–2.76 pairs at the pose
    #: and edges 0.9–1.7 × chance, all refused with this (2 on rooms 160000+, 1 on 180000+, 2 on
    #: 240000+, none on 170000+), no right answer refused on the four (2.1, 2.5 and 3.0 refuse the
    #: same); on the project's sets one right answer (14 mm). Before: rot_min_pairs
    #: (1.5).
    echo_confirm_pairs: float = 3.0
    #: An echoes' pose with fewer than rot_min_pairs feature pairs at it (and not corroborated) must
    #: lead every distinct fit by this share of the echoes, not echo_margin: from 1.2–1.4 m away a
    #: room's outline turned by a quarter turn lays its echoes nearly as well as the truth. Twice
    #: echo_margin, the round figure above the confident wrong ones' leads: on the four bases
    #: 4 confident wrong answers refused (170000+ 1, 180000+ 3; leads 0.11–0.16) and 3 right ones
    #: (174012/2, 244007/3 and 244011/0, leads 0.12–0.19); none either way on 160000+; 1 right one
    #: on 250000+. Where the runner-up is the same rotation slid (the slide check's), or the
    #: features' best explanation names the pose, it does not apply.
    echo_alone_margin: float = 0.2
    #: A pose the features fix on fewer than rot_few_pairs that the echoes, laid from it, lay fewer
    #: of than their own best, a distinct rotation, is not fixed (``rotation._echoes_prefer``): no
    #: residual of two pairs can say the features' pose is the better. On the four bases: 1
    #: confident wrong answer refused (180000+: 86° off, the echoes' best the truth), 1 answer 150 mm
    #: off with σ_v 244 mm refused (160000+), none on the others.
    echo_prefer_best: bool = True
    #: Where the features fix the pose and the echoes, laid from it, stay at its rotation (laying
    #: echo_confirm_inliers or more) but are not taken (fewer than echo_min_inliers, or C − T more
    #: than echo_distinct_mm away), their C − T is a second reading: beyond echo_conflict_sigmas
    #: of the two σ, the difference joins the robust answer's σ (``solve``; no constant of its own).
    #: On the four bases: 1 confident wrong answer (170000+: 335 mm off, σ_v 62 mm → 337 mm), and
    #: σ widened on 3 more answers; none on the others.
    echo_reading_sigma: bool = True
    #: The echoes' reading is kept also where, laid from the features' pose, they turn by more
    #: than rot_distinct_deg (up to echo_follow_deg) and lay more there than at the features' pose
    #: as it stands (``rotation._echo_reading``); False: off. Found on fresh development rooms
    #: (338005/1: the features' 6.5 pairs hold φ 4° off, 101 mm off with σ_v 34 mm; laid from
    #: there the echoes turn 6° and move 107 mm towards the truth, laying 0.15 more). Widens σ
    #: only; on five ranges (325000–355000, 380000; 91 features' answers of fewer than 14 pairs)
    #: every wrong one's echoes moved 57–407 mm and laid more, the rights' 21 mm at the median.
    echo_reading_turned: bool = True
    #: An answer's pose must lay as many of the echoes as its own distance l predicts: at least
    #: echo_near_share − echo_near_share_per_m × l (in metres) of the current scan's echoes onto
    #: the target's, as it stands (``echofit.laid``), or the rotation is not fixed
    #: (``rotation._near_check``; 0 switches it off). Two scans taken 100 mm apart see nearly the
    #: same room: a pose that puts the robot there yet lays under half the echoes is a room that
    #: repeats along a line, or features of something that moved (3–4 pairs), not the place.
    #: Chosen on the development bases 165000, 175000, 185000 and 260000 (60 pairs a set, changed
    #: pairs and twins; see docs/ROTATION.md "Chosen on several rooms at once"): the right answers
    #: there (errors under 60 mm) lay at least 0.63 at 0.3–0.45 m, 0.56 at 0.45–0.6 m, 0.40 at
    #: 1–1.2 m, 0.27 at 1.2–1.5 m (its 0.5th percentile; a right answer at 1.27 m laid 20 %,
    #: which a slope of 0.25 refused); the one confident wrong answer below 150 mm (83 mm said,
    #: 1309 mm true, 44 % laid; and its twin, the same) is refused, and nothing else on any
    #: base. On rooms 160000 onwards (used before) it refuses 161009 pair 0 (129 mm said,
    #: 1387 mm true, 45 % laid; and its twin).
    #: The features' fit at an echoes' pose (``rotation._echo_pose``) is a second reading of C − T
    #: whose disagreement beyond echo_conflict_sigmas joins the echoes' σ (``rotation._disagreement``)
    #: from this many consistent pairs on (it was rot_few_pairs, 3: a fit of fewer has few
    #: residuals, but its covariance still says how well its pairs place C − T; below
    #: rot_few_pairs only where it is the same explanation, C − T within echo_distinct_mm: a fit
    #: farther off is of chance matches, not a reading of this pose). Found on rooms
    #: 230000 onwards (a verdict's, since used): a sparse answer 100 mm off with σ_v 11.5 mm, the
    #: echoes pulled by a box turned in place, its two pairs 100 mm from them (3.2 σ) → σ_v ~105 mm.
    #: On the development bases 165000/175000/185000/260000 (changed and twins, 2,400 scans) it
    #: answers nothing differently and fixes no confident wrong answer there, but widens σ_v to
    #: 66–233 mm on 8 right echo answers (2–13 mm off) whose two pairs were the wrong reading (4 on
    #: the confirmation base 270000): the price of a σ that covers both readings when nothing
    #: says which one is right.
    echo_disagreement_pairs: float = 1.5
    #: Where the echoes fix the pose, the feature pairs' robust answer at that pose joins theirs
    #: (mean weighted by information, ``solve._joined``) when it holds this many pairs or more,
    #: the echoes' fit met no disagreement, and the two lie within echo_conflict_sigmas; 0: the
    #: echoes' answer alone. Two readings of one C − T from independent measurements (the line
    #: sensor's bearings, the sonar's ranges); two pairs are the fewest with a consensus. On fresh
    #: rooms 450000 and 455000 onwards (changed and twins, 1,200 scans) the changed median 5.3 →
    #: 4.9 and 5.5 → 5.1 mm, the twins' 4.9 → 4.2 and 4.7 → 4.5 mm, no answer added or lost, no
    #: confident wrong answer; confirmed on 480000 and 485000 onwards (docs/ROTATION.md, "One
    #: vector from both readings").
    echo_join_pairs: int = 2
    #: A pose the features fix on rot_decisive_pairs or more but fewer than echo_check_pairs is
    #: checked by the echoes (``rotation._decisive_laid``): laid at it as it stands, and where
    #: they lay fewer than echo_check_laid, fitted from it, their C − T a second reading whose
    #: disagreement joins σ; echo_check_pairs 0: off. Found by a hunt for confident wrong answers
    #: on fresh development rooms: 381002 pair 1's twin (15.3 pairs, φ 1.2° off, 113 mm off with
    #: σ_v 25 mm) and 496007 pair 3's twin (14.6 pairs, φ 0.9° off, 112 mm off, σ_v 24 mm); the
    #: echoes fitted from them move 102 and 127 mm, to within 14 and 1 mm of the truth. Of 1,677
    #: such answers (support 14 or more) on twelve development ranges (325000–355000, 370000–
    #: 385000 with 340000/350000, 415000, 490000, 495000), laid at the answer: the rights at
    #: 14–16 pairs 0.446 at least (5 under 0.5, their echoes moving 8–18 mm), at 16–20 pairs 0.556,
    #: at 20 or more 0.656; the two wrong 0.484 and 0.437. Then 0.5 → 0.75 (the fit made where
    #: they lay fewer than three quarters): a hunt on fresh rooms 570000 onwards found 570013
    #: pair 2's twin, 14.3 pairs, φ 1.4° off, 106 mm off with σ_v 23 mm, its echoes laying 0.667;
    #: fitted from it they move 106 mm, to 8 mm from the truth. Of 130 such answers (14–16 pairs,
    #: laying 0.5–0.75, claiming 0.8 m or more) on twenty used ranges and 560000/565000, all right,
    #: the fit moves 66 mm at most: a reading whose disagreement joins σ where it conflicts.
    echo_check_pairs: float = 16.0
    echo_check_laid: float = 0.75
    #: Where the echoes' pose corroborates the features' refused best explanation
    #: (``rotation._corroborated``), the features' own fit is a second reading of C − T: where the
    #: two disagree beyond their combined σ, the difference joins the answer's σ
    #: (``rotation._corroborating_reading``). Found on a fresh development base (550000, light room
    #: 552014 pair 0: features' φ 37.9°, echoes' 41.0°, the truth 38.7°; the echoes' C − T 118 mm
    #: off with σ_v 25 mm, the features' 112 mm from it: now σ_v 115 mm). Answers nothing more or
    #: less: σ only. Of the 15 other corroborated answers on eleven used ranges (160000, 175000,
    #: 205000, 250000, 265000, 300000, 385000, 395000, 420000, 445000, 480000 onwards), all within
    #: 2σ_v before and after (σ_v 6–207 mm before, 8–209 mm after).
    echo_corroborated_reading: bool = True
    #: A pose the features fix on fewer than rot_decisive_pairs whose echoes, laid from it, lay
    #: fewer than echo_elsewhere_laid: the range profiles' own registration over every φ is fitted
    #: too, and where its best pose distinct from the features' lays echo_elsewhere_margin more of
    #: the echoes than the features' pose does, each net of what it reads through the target's
    #: surfaces (``echofit.seen_through``), no rotation (``rotation._echoes_elsewhere``); margin 0:
    #: off. Found on the last held-out verdict's rooms: 425005 pair 0 (people), a features' pose
    #: of 7.9 pairs 108° off, 2,507 mm off with σ_v 51 mm, its echoes laying 0.351 (net 0.282)
    #: against the registration's best 0.547 (net 0.438): a lead of 0.156. Of 197 such answers
    #: (laying under 0.5) on eleven used ranges, all right, the lead reached 0.066 on five of
    #: them (300000, 385000, 395000, 445000, 480000 onwards), but 0.12–0.22 on five of the six
    #: others (160000, 175000, 205000, 250000, 265000, 420000 onwards: 161006/3, 175009/0 both
    #: sides, 176010/0, 268003/3) — each laying 0.43–0.49, where the wrong one lays 0.35. So the
    #: registration is consulted below 0.4 only (none of the 197 rights refused); on the last
    #: stop's go captures it refuses go's one confident wrong far answer too (seed 191 #30: laid
    #: 0.150) and nothing else. Chosen after seeing both halves: thin, one wrong answer each.
    echo_elsewhere_laid: float = 0.4
    echo_elsewhere_margin: float = 0.1
    #: An echoes' pose chosen by the share it lays is refused where another fitted pose, distinct
    #: from it, leads it by this share or more net of what each reads through the target's
    #: surfaces (``rotation._net_behind``): the chosen's extra echoes are the room's outline
    #: turned, read through walls the target saw. Found on fresh rooms 530000 onwards: 533009
    #: pair 2, changed and its twin alike (an echoes' quarter turn on 1.9 pairs claiming 0.5 m,
    #: 1,888 mm off with σ_v 7 mm): it lays 0.629 / 0.627 of the echoes but reads 0.140 / 0.120
    #: through, the truth's turn (fitted from the features' best explanation) 0.517 / 0.516 and
    #: none. Of 493 echoes' answers on eleven used ranges, all right, it refuses one (304006
    #: pair 1's twin, 398 mm off with σ_v 453 mm: a lead of 0.019); every other lies 0.097 or
    #: more behind, or has no pose that could lead it.
    echo_net_behind: bool = True
    echo_net_behind_margin: float = 0.0
    #: A pose the features fix on fewer than echo_refine_pairs pairs from which the echoes, laid
    #: from it, move to another rotation (beyond rot_distinct_deg) no farther than this (degrees)
    #: and lay echo_min_inliers or more there, not slid, leading the echoes' own distinct runner-up
    #: (where ``_echo_pose`` fitted one) by echo_margin, gives the echoes' pose
    #: (``rotation._echoes_follow``; before, ``_echoes_leave`` refused it); 0: refused. The features
    #: name the rotation roughly — a pair or two of things that moved pull a fit of so few —, the
    #: echoes place it. Chosen on the development bases 205000, 265000, 275000 and 285000 with
    #: rooms 300000 (a verdict's, studied after it was used) — 60 pairs a set, changed and twins,
    #: 3,000 scans: every such refusal there whose echoes laid 0.5 or more went to the truth
    #: (0.1–0.2° off; moved 6.2–10.5°): 3 answers (2.3–6.0 mm; a fourth, 209006/2, is taken by
    #: echo_alone_edges first), and 2 on the used rooms 210000 (9–12 mm, moved 5.5–6.4°, laying
    #: 0.53–0.66); none on 150000 and the ten used ranges 160000–185000, 240000–270000; never a
    #: wrong one. The three refusals under 0.5 stay (one a quarter turn at 0.44).
    echo_follow_deg: float = 15.0
    #: An echoes' pose alone — no feature pair at it (fewer than rot_min_pairs), the features' best
    #: not naming it, its runner-up another rotation — counts its edges as the features' word only
    #: from this many times chance (``rotation._edge_chance``), not echo_edge_chance; below, its
    #: evidence must lead as the choice asks. And leading the runner-up by echo_margin or more but
    #: less than echo_alone_margin, it is taken when its edges reach this many times chance and the
    #: runner-up's stay under echo_edge_chance times (``rotation._edges_alone``): the room's
    #: outline turned lays the echoes nearly as well but moves no edge into place. On the 15 ranges
    #: above (9,000 scans) every right answer of such a pose had edges 3.6× chance or more (or an
    #: evidence that led); the one confident wrong answer of them (room 285007 pair 0, people: a
    #: quarter turn 1647 mm off, σ_v 7 mm) 2.6×: refused, and one right answer with it (189009/1,
    #: 2.9×; on ranges looked at after, 324003/3 at 2.4× and 234002/1 at 2.3×: one in four of the
    #: band was confidently wrong). This exception for a smaller lead answered 15 pairs of the 17 ranges with 150000 and 210000
    #: (0.7–21 mm, each within 2σ; leads 0.13–0.20, edges 4.4–23× chance, the runner-ups' 0–1.8×),
    #: none wrong; it kept 2 right ones refused (runner-ups' edges 2.7× and 3.5× chance).
    #: 0: off (echo_edge_chance for every pose, echo_alone_margin for every lead).
    echo_alone_edges: float = 3.0
    #: An echoes' pose with fewer than rot_few_pairs consistent pairs at it whose features'
    #: evidence is below a distinct fit of the features' (``echo_evidence`` < ``echo_best_other_
    #: evidence``) counts its edges as the features' word only from echo_alone_edges times chance
    #: too, not echo_edge_chance (``rotation._echo_pose``); False: echo_edge_chance. Found on the
    #: verdict rooms 315000 onwards (used since): a people pair, 315014/1, whose echoes laid a
    #: half turn of the room 61 % against 39 %, 2.0 pairs at it and edges 2.6 × chance, the
    #: features' tied best 12° from the truth: 1611 mm off with σ_v 10 mm. On 15 development ranges
    #: (160000–185000, 205000, 240000–285000, 300000: 9,000 scans) 9 echoes' answers were of this
    #: kind, all right; the three with 1.5–3 pairs had edges 4.3–18 × chance; the others, under
    #: 2 × chance, pass the bar by their evidence as before — so nothing there moves.
    echo_outvoted_edges: bool = True
    #: An echoes' pose alone (as above) is refused where its runner-up's edges predict the other
    #: scan's more often than its own by this many times chance or more (``rotation._echo_pose``):
    #: the runner-up is the place, the best the room's outline turned; 0: off. On the 18 ranges
    #: (the 15 above, 150000, 210000 and the confirmation 320000) it refuses one confident wrong
    #: answer, twin 169006/0 (a quarter turn; the runner-up the truth, 39 % of the edges against
    #: 9 %, chance 2.3 %: 13× chance more) and nothing else. Set above the one right answer such a
    #: rule met, on the project's own sparse set (room 64260: the echoes' best the truth, edges
    #: 2.8 % against the runner-up's 12.7 %, chance 3.5 %: 2.8× chance more), between the two at a
    #: round 5: one case either side, so it stops only a runner-up far ahead on the edges. A
    #: runner-up with as many edges (a tie of few: 13 of 84 alike) is no such evidence.
    echo_alone_alt_edges: float = 5.0
    #: Two echoes' poses about alike (within echo_margin) told apart by the features: the best
    #: has rot_min_pairs or more consistent pairs and its edges predict the other scan's this many
    #: times as often as chance, the runner-up's fewer than echo_edge_chance times
    #: (``rotation._edges_break_tie``; 0 switches it off). Found by measuring, on the unanswered
    #: pairs of the development bases 165000/175000/185000/260000, what tells the echoes' right
    #: best pose from a wrong one: edges at the pose (median 0.18 right, 0.04 wrong), with the
    #: pairs at it keeping the quarter turns out (two wrong poses of the used bases 170000 and
    #: 180000, on no pair, had edges 3.1–7 × chance). On the four bases: 3 changed pairs and 1 twin
    #: answered (6–32 mm off), none wrong; on the used bases 160000–250000 (1,500 changed pairs
    #: and their twins) none more answered, but 8 answers the features' few pairs had put
    #: 22–305 mm off are now the echoes' (2–10 mm), none worse, no confident wrong answer.
    echo_tiebreak_edges: float = 3.0
    #: An echoes' best pose laying fewer than echo_min_inliers of the echoes but this share or
    #: more is taken where the features at it confirm it as they would any echoes' pose:
    #: echo_confirm_pairs consistent pairs or more, edges echo_alone_edges times chance or more
    #: (``rotation._pooled``; the checks after the echoes' margin still apply); 0: off. People and
    #: a moved box take a share of the echoes a sparse room's pose lays (diag: 0.75 → 0.49 at the
    #: median from the truth). Chosen on the fresh development rooms 325000, 335000, 345000 and
    #: 355000 onwards at once (60 pairs a set, changed and twins: 2,400 scans) with the 15 used
    #: ranges 160000–185000, 205000, 240000–285000, 300000 (9,000 scans): of the pairs refused for
    #: "lay at best", every one whose best pose laid 0.40 or more with 3 pairs and 3 × chance at it
    #: was right (27, none wrong; 0.35 takes 4 more there, all right, kept out for the margin);
    #: without the pairs, 13 of 71 so taken were wrong (quarter turns of the room's outline).
    #: Answers it adds: 325000 0, 335000 0 (one answer 18.5 → 7.3 mm), 345000 1 pair and its
    #: twin (9.2 mm), 355000 1 (10.1 mm); 24 on the used ranges (6.4–30 mm), none wrong; rooms
    #: 370000 onwards, the confirmation: none.
    echo_pooled_inliers: float = 0.4
    #: An echoes' best pose laying fewer than echo_min_inliers of the echoes but this share or
    #: more is taken, no pair needed, where it puts the robot echo_far_mm or more from the place,
    #: leads every distinct pose by echo_margin and its edges reach echo_alone_edges times chance
    #: (``rotation._far_lead``; the checks after the echoes' margin still apply); 0: off. Chosen
    #: with echo_more_translations, above: of the pairs refused for "lay at best" on the twenty used
    #: ranges, 0.35–0.40 × a lead of 0.08–0.12 × edges 3–4 × chance held no pose more than 100 mm
    #: off from 500 mm away; the wrong poses with such a lead and edges all said 47–497 mm (the
    #: near check refuses most of them too), the distance kept at 800 mm for a margin (it costs
    #: one right answer at 584 mm). It answers 22 of the 51 pairs added there (3–28 mm off).
    echo_far_inliers: float = 0.35
    echo_far_mm: float = 800.0
    #: ``echofit.seen_through``: a current reading runs on past a target point within
    #: echo_ray_mm of its ray (or echo_ray_slope × the point's distance: the target's echoes lie a
    #: degree apart) when it is echo_through_mm or more longer than that point is far.
    echo_ray_mm: float = 60.0
    echo_ray_slope: float = 0.035
    echo_through_mm: float = 200.0
    #: Where the echoes would be refused (their best under echo_min_inliers, or two poses laid
    #: alike) and the features fixed no pose, the echoes' pose whose net share — laid less seen
    #: through (``echofit.seen_through``) — is this or more, leads every distinct pose's by
    #: echo_net_margin and has rot_min_pairs consistent feature pairs at it is taken
    #: (``rotation._net_lead``; every check after still applies), its covariance ×
    #: echo_net_sigma_scale²; 0: off. People and a moved box read short of the walls they hide,
    #: which is no evidence against the truth; what a wrong pose gives is readings running past the
    #: target's walls (at the unanswered pairs' truth 0–5 % of the echoes, at the wrong poses
    #: laying most 10–40 %; the diagnosis tool found the same on 420000, 425000, 560000 and
    #: 565000: counting the short ones as laid or leaving them out helps the wrong poses more).
    #: Chosen on the fresh development rooms 510000, 515000 and 520000 onwards (60 pairs a set,
    #: changed pairs and twins: 1,800 scans) with twenty used ranges 160000–405000 (the 884 scans
    #: of theirs unanswered) for wrong answers; confirmed on 525000 onwards. 0.3 × 0.1 without
    #: the pairs answered 74 on the used ranges, one of them a sparse room's quarter turn with no
    #: pair (174005/0, 2148 mm off, σ_v 10 mm, net 0.45 against 0.22): the pairs keep it out (and
    #: 11 right ones with none). Without the scale 15 of the 80 answers added lay outside 2σ_v (up
    #: to 4.2 σ_v: φ 1–4° off where σ_φ said a few tenths), with 3 none (err/σ_v at most 1.9). What it gives,
    #: changed pairs unanswered before → after (twins): 510000 8 → 5 (6 → 6), 515000 14 → 14
    #: (5 → 4), 520000 17 → 16 (7 → 6); the used ranges 36 changed pairs and 26 twins more; every
    #: answer added 0.3–59 mm off, all within 2σ_v, none confidently wrong; 525000 (the confirmation) 22 → 21
    #: (12 → 12), the answer added 11 mm off — one answer: a thin confirmation of the margin and
    #: of the scale. The diagnosis tool's replay on rooms nothing was chosen on (560000, 565000,
    #: 420000, 425000 onwards; 110 scans unanswered) added 11, all within 2σ_v, none wrong.
    echo_net_share: float = 0.3
    echo_net_margin: float = 0.1
    echo_net_sigma_scale: float = 3.0
    #: The echoes' net share and the light together (``rotation._net_and_light``,
    #: ``_joint_pick``; docs/ROTATION.md "What the pose reads through and the light, together"):
    #: where the echoes leave the pose undecided and every rule before would refuse it, each
    #: fitted pose scored by its net share plus echo_joint_light × its line sensors' agreement,
    #: the best taken when its net share is echo_joint_net or more, its light echo_joint_best or
    #: more, its score leads every distinct pose's by echo_joint_margin, its pose check is
    #: rot_min_pose or more, its edges line up echo_floor_edges times chance or more and each
    #: place is in sight of the other at it (``rotation._in_sight``); every later check applies,
    #: its covariance scaled as the net share's pick (echo_net_sigma_scale); not in the search
    #: after a refused features' pose; margin 0: off. With echo_joint_checks the checks that
    #: yield to the light, the net share's check and the outline's turns yield to the same score
    #: too. Chosen on a table of every pose fitted on the refused changed pairs of rooms 790000,
    #: 795000, 800000 and half of 805000 onwards (main at 9a1a15f): at these round figures the
    #: score took the truth on 14, its basin fitted 5° off on one, and two wrong poses, both out
    #: of each other's sight (the light weighed 0.5 took more wrong ones). The search after a
    #: refusal left out for 351013/0 (a test's; 1294 mm off with σ_v 23 mm), the edges' floor
    #: added for 910000's 914013/1 twin (2084 mm off, σ_v 171 mm, its edges at 0). Measured per
    #: scan, off against on: docs/ROTATION.md.
    echo_joint_light: float = 0.3
    echo_joint_net: float = 0.25
    echo_joint_best: float = 0.5
    echo_joint_margin: float = 0.1
    echo_joint_checks: bool = True
    #: The edges' floor of that score's pick yields where the pick's net share alone is that of a
    #: clear pose (echo_min_inliers + echo_margin: 0.6; 0: never): a sparse room's plain walls give
    #: no edge to line up, and the floor refused the truth laying 64–79 % there (rooms 870000
    #: onwards, 874001 pair 2 and 874012 pair 3); the pose it was made on (914013 pair 1's twin)
    #: laid 54 %. And with echo_joint_support the check that the features support the echoes'
    #: pose yields to the score as the other checks do (869009 pair 3). Chosen on rooms 860000,
    #: 865000 and 870000 onwards with the wider search below, checked on 875000, 1000000 and
    #: 1005000 onwards (docs/ROTATION.md "A wider search where the echoes would refuse").
    echo_joint_bare_net: float = 0.6
    echo_joint_support: bool = True
    #: Where the echoes' search leaves no pose it would take (every rule refuses it), each of the
    #: echo_wide_phis turns laying the most echoes (distinct by rot_distinct_deg) is laid again from
    #: a grid of translations echo_wide_step_mm apart within echo_wide_reach_mm of the place,
    #: screened as the echo fit's first stage weighs a pose (``echofit.screened``), its
    #: echo_wide_fits best (apart from each other and from the fits made by echo_distinct_mm)
    #: fitted, and the search's rules weigh them with the rest (``rotation._wide_translations``,
    #: docs/ROTATION.md "A wider search where the echoes would refuse"); echo_wide_phis 0: off.
    #: The turns of the features' echo_feature_starts best-supported fits are laid so too. People
    #: and a moved box take the registration's translation at the true turn elsewhere: on rooms
    #: 860000 onwards the echoes' fit from starts 300–400 mm off the truth still converged to it
    #: (its basin, the grid's step), and of seven refused scans whose truth no fit reached, the
    #: registration's 15 best translations at the true turn held it in two; the grid's screened
    #: four best held it in all seven. Chosen on rooms 860000, 865000 and 870000 onwards (main at
    #: 17c1b38), checked on 875000, 1000000 and 1005000 onwards.
    echo_wide_phis: int = 4
    echo_wide_step_mm: float = 300.0
    echo_wide_reach_mm: float = 2500.0
    echo_wide_fits: int = 4
    #: The wider search's turns beyond the echoes' and the features' (``rotation._wide_turns``):
    #: every echo_wide_turn_step_deg turn screened over a grid of C − T echo_wide_turn_grid_mm
    #: apart within echo_wide_reach_mm (``echofit.screened_turns``, a raster of the target's
    #: nearest points in echo_wide_turn_cell_mm cells), and the echo_wide_turns whose best
    #: translation weighs most searched as the others are, an answer of theirs taken only where
    #: it is a pose of theirs (none of the search's own turns); 0: off. In sparse rooms 1.2–2 m from
    #: home every turn the registration and the echoes' fits propose may be the room's outline
    #: turned: of go's 13 unanswered first and second scans of seed 1401 (main bf94993) a search
    #: of every turn put the truth first by 0.11–0.13 of the echoes in two no fit had reached.
    #: Chosen on rooms 1210000, 1215000 and 1220000 onwards (4, 8 and 36 tried: 1, 3 and 3
    #: refusals answered, none wrong there; 36 at twice the cost of 8; held to a pose of their
    #: own, 2 — development room 401007 pair 0 came back confidently wrong without it), checked
    #: on 1225000, 1230000 and 1235000 onwards: changed pairs unanswered 48 → 43, twins 15 → 14,
    #: none confidently wrong (docs/ROTATION.md "Every turn where the echoes would refuse"). The step: the echo fit's turn basin (of 84 changed pairs of those rooms whose
    #: truth lays 40 % or more, fitted from 5° off its turn 166 of 168 starts came back to it,
    #: from 300 mm off its place 250 of 252); the grid: about the screen's reach (600 mm); the
    #: cells: a tenth of the first stage's cut-off (400 mm).
    echo_wide_turns: int = 8
    echo_wide_turn_step_deg: float = 10.0
    echo_wide_turn_grid_mm: float = 600.0
    echo_wide_turn_cell_mm: float = 40.0
    #: Of two echoes' poses laid about alike (within echo_margin), the one the features confirm
    #: (echo_confirm_pairs pairs, edges echo_alone_edges times chance) where the other has fewer
    #: than echo_confirm_pairs pairs (``rotation._confirmed_of_two``; the runner-up too, where it
    #: lays echo_min_inliers); False: no answer. On the bases above: 335000 1 answer (337002/1,
    #: the runner-up, 32.5 mm with σ_v 15.8), the used ranges 2 (165007/1 and 173010/0 twins,
    #: 10.4 and 7.8 mm), none wrong; the others and 370000 none.
    echo_confirm_of_two: bool = True
    #: An echoes' pose is refused where their runner-up — another turn (beyond rot_distinct_deg)
    #: laid nearly as well (within echo_alone_margin) — lines up more of the features' edges than
    #: it does and echo_tiebreak_edges × chance or more (``rotation._alt_edges_lead``); False: off.
    #: Found on the development rooms 395000 onwards (398000/1's unchanged twin: the echoes'
    #: quarter turn, 51 % against 43 % for the truth, corroborated by the features' refused best,
    #: its edges 2.1 × chance against the truth's 6.3 × — 1703 mm off with σ_v 8 mm) and, in the
    #: form without the features' corroboration, on 400000 onwards (401007/0 and its twin: a
    #: quarter turn leading the truth 55 % to 43 %, edges 2.3 × against 3.2 ×, 851 mm off with
    #: σ_v 15 mm); checked after on 410000 onwards. Without the two limits (another
    #: turn, a lead under echo_alone_margin) it refused two right answers of the project's sparse
    #: set (a lead of 0.22; a runner-up of the same turn); with them, on rooms 160000, 175000,
    #: 205000 and 300000 onwards (2,400 scans) it refuses no answer within 40 mm.
    echo_runner_up_edges: bool = True
    #: Where the edges break the tie between two echoes' poses of the same turn (within
    #: rot_distinct_deg) whose C − T lie apart, their difference joins the answer's σ along its
    #: direction (``rotation._tie_spread``); False: off. The echoes then hold the turn, not the
    #: position along the line between the two. Found on the bench's own aligned pairs (room
    #: 20308 pair 1, not turned: the echoes lay 54 % at 0.7° and 50 % at 1.1° with C − T 1 m
    #: apart along a wall; the edges chose the first, 401 mm from the truth with σ_v 5 mm, the truth
    #: 400 mm beyond it). On 10 development ranges (160000–185000, 205000, 265000, 275000,
    #: 300000; 12,000 scans) the edges broke 11 ties, two of them of one turn (175005/0 and
    #: 209012/0, both right, 5–11 mm off): they keep their answers, with the wider σ.
    echo_tie_spread: bool = True
    echo_near_share: float = 0.55
    echo_near_share_per_m: float = 0.35
    #: For an echoes' pose the near check's bar is this much higher: its share is what the fit
    #: that placed it laid at best, where a features' pose's is laid as it stands. Found on
    #: fresh development rooms 385000 onwards (389005/1, sparse, everything changed: an echoes'
    #: pose with no pair saying 119 mm when the truth is 314 mm away, 201 mm off with σ_v 9 mm,
    #: laying 0.514 against a bar of 0.508). Over the echoes' answers of twenty ranges (325000,
    #: 335000, 340000–355000, 370000–385000 and the ten of echo_floor_edges: 6,525 answers) every
    #: other one laid 0.071 or more above the bar.
    echo_near_share_fitted: float = 0.05
    #: An echoes' pose (``Rotation.echo``) that puts the robot within echo_near_edges_mm of the
    #: place must move the features' edges into place: at the pose they must predict each
    #: other's at least echo_near_edges times as often as a pose unrelated to the scans does by
    #: chance (``rotation._near_edges``), or the rotation is not fixed; 0: off. From so near, what
    #: stayed in place lines up; the room's outline turned (a rectangle's half turn, a square's
    #: quarter turn) lays the echoes as well and moves no edge. Measured on the echoes' answers
    #: of 12 development ranges at once (160000–185000, 205000, 265000, 275000, 285000, 300000 and
    #: 320000, 60 pairs a set, changed pairs and twins: 4,946 answers): the 113 that say under
    #: 320 mm hold every confident wrong answer of the echoes there — four, 320001/0 and its
    #: twin, 320007/3 and twin 285013/0: 67–304 mm said, 1.0–1.4 m true, 55–63 % of the echoes
    #: laid, so the near check above passes them — with edges 0, 0, 0.6 and 2.6 times chance;
    #: the 109 right ones 5.3 times or more. Between 320 and 350 mm one right answer of 173 is
    #: refused with them (183005/2, 2.0 times). So the bar sits at 3 (echo_alone_edges' multiple
    #: for an echoes' pose alone) out to 350 mm.
    echo_near_edges: float = 3.0
    echo_near_edges_mm: float = 350.0
    #: An echoes' own pose that puts the robot within echo_near_edges_mm of the place needs
    #: echo_near_pairs feature pairs at it or the line sensors reading alike there (echo_near_light),
    #: or no rotation (``rotation._near_pairs``; 0 pairs: off). A room laid out alike half a turn
    #: about its middle lays the echoes from the place's reflection, turned by half a turn, as
    #: well as from the place. Found on go's changed trials (seed 811, world seed 297010, sparse
    #: room 297015 with one side's light changed: two steps driven on such answers, 21 and 161 mm
    #: said, 1.9 m true, σ_v 5–10 mm). Of the 150 scans of those trials solved again the half
    #: turn answered 10 (0–2.0 pairs, light 0.47–0.56), and 40 scans rendered near the
    #: reflection all (0–2.7 pairs, light 0.45–0.64); the 28 right answers of go's trials there
    #: on 1.9–3 pairs (seeds 801–831; 15 of them sparse room 297027's on 1.9–2.0) read
    #: 0.90–1.00, the evaluation's three (rooms 940000–954014, 2.98–2.99 pairs) 0.84–0.94. Three pairs:
    #: rot_outline_pairs; 0.75 between the two. Measured: docs/ROTATION.md "Checked against what
    #: it rests on".
    echo_near_pairs: float = 3.0
    echo_near_light: float = 0.75
    #: An echoes' own pose under a metre from the place on fewer than echo_near_pairs feature
    #: pairs whose edges line up fewer than echo_near_readings_edges times as often as chance is
    #: refused where the features' evidence at it is below another rotation's (within
    #: echo_near_outvoted_mm), or where the features fit another rotation at all and the line
    #: sensors read it alike to less than echo_near_readings_light (within echo_near_readings_mm)
    #: (``rotation._near_readings``; 0 mm: off). Found on a wider check after a verdict (rooms
    #: 1040000-1069999): 1052000/2 (light, and its twin: a quarter turn on no pair, 402 mm said,
    #: 1,721 mm off with sigma_v 6.6 mm, edges 2.3 x chance, light 0.74 and 0.753, the features'
    #: evidence at it 4.9 against 5.2 and 6.1 at another turn) and 1069013/3 (sparse, all: 2.0
    #: pairs, 400 mm said, 1,273 mm off, edges 3.7 x, light 0.57); then on fresh rooms 1075000
    #: and 1085000 onwards 1079007/2 (sparse, all: the right turn, the place 1.7 m off, 432 mm
    #: said, edges 2.9 x, light 0.757) and 1088006/0 (all: a quarter turn, 706 mm said, 860 mm
    #: off with sigma_v 8 mm, edges 2.4 x, light 0.78, outvoted 3.3 against 5.1). Over the
    #: echoes' own answers of 14 used ranges and go's captures solved by mains of the day
    #: (880000-950500, 1020000-1035000, seeds 801-921) and of rooms 1070000-1089999 and 1140000
    #: onwards (1,375 answers): on under 3 pairs with edges under 4 x chance, outvoted under
    #: 900 mm: those three confident wrong answers and no right one (from 926 mm on, right ones:
    #: 884007/2, 938009/3, 954508/0): 800 mm. Not outvoted, under 700 mm: eight confident wrong
    #: answers (also 949009/1, 1001014/3's twin, 55/0 of go's seed 811, 42/1 of seed 801: light
    #: -0.09-0.757) and right ones reading 0.78-0.98, but one (1144009/1, sparse, all: light
    #: 0.56, where the features fit no rotation at all: so the light is asked only where they
    #: fit one); 0.77 between 0.757 and 0.78. From 720 mm on, right ones read less (934006/1:
    #: light 0.68 at 742 mm): 700 mm. Right answers on a pair or two within 700 mm lined up
    #: 4.4-4.9 x chance reading 0.64-0.74 (944510/2, 944003/2, 1039000/0, 934007/0, 884004/3):
    #: 4. Measured on fresh rooms: docs/ROTATION.md "Checked against what it rests on".
    echo_near_readings_mm: float = 700.0
    echo_near_readings_edges: float = 4.0
    echo_near_readings_light: float = 0.77
    echo_near_outvoted_mm: float = 800.0
    #: The outvoted arm of the near readings above asks its edges to line up fewer than
    #: echo_near_outvoted_edges times as often as chance (the light's arm keeps
    #: echo_near_readings_edges). Found on the verdict on rooms 1090000 onwards: 1091001/2
    #: (furniture, and its twin: a quarter turn on no pair, 508 mm said, 1,739 mm off with sigma_v
    #: 65 mm, edges 4.35 x chance, outvoted 5.8 against 7.3 in the changed pair). With no edges'
    #: bar on this arm, rooms 1070000-1089999 and 1140000-1179999 (7,200 answers of main
    #: 7436c46) hold no right answer it would refuse; bases 1180000, 1185000 and 1190000 (900
    #: changed pairs and twins) no answer that moves; go's captures (1,229 scans of seeds
    #: 1201-1231 and 1401-1431) two right answers, narrowly outvoted on 2.0 pairs with edges
    #: 12.2 and 14.0 x chance, light 0.86 and 0.96: 8, between 4.35 and 12.2.
    echo_near_outvoted_edges: float = 8.0
    #: A pose (the features' or the echoes') under echo_near_contrary_mm from the place on fewer
    #: than rot_decisive_pairs pairs (an echoes' own pose: its feature pairs) is refused where the
    #: line sensors read it alike to less than echo_near_contrary_light (``light_at``: contrary)
    #: and its edges line up fewer than echo_near_contrary_edges times as often as chance
    #: (``rotation._near_contrary``; 0 edges: off). Found on the twin of the verdict's 1091001/2
    #: (furniture: an echoes' quarter turn on no pair, 510 mm said, 1,740 mm off with sigma_v
    #: 60 mm, not outvoted, edges 4.57 x chance, light -0.39) and on fresh rooms 1280000 onwards,
    #: 1283013/3 (all: a features' half turn on 3.5 pairs, 311 mm said, 1,102 mm off with
    #: sigma_v 80 mm, edges 2.97 x, light -0.62). Over 12,000 scans (rooms 1070000-1089999 and
    #: 1140000-1179999 on main 7436c46, 1250000-1289999 on main bf94993) no other answer reads
    #: under -0.3; the two right ones under 0 stand at 726 mm (1089011/3: -0.24, edges 6.7 x) and
    #: 1,117 mm (1159014/0: -0.22): 700 mm; within it the lowest right one reads 0.08 (1174013/1,
    #: edges 11.1 x): 0, between -0.39 and 0.08. Right answers on a pair or two within 700 mm line
    #: up 4.4-4.9 x chance reading 0.64-0.74 (``echo_near_readings_edges``' provenance): 8, as the
    #: outvoted arm of the near readings. Measured: docs/ROTATION.md "Checked against what it
    #: rests on".
    echo_near_contrary_mm: float = 700.0
    echo_near_contrary_light: float = 0.0
    echo_near_contrary_edges: float = 8.0
    #: A pose (the features' or the echoes') echo_near_contrary_mm or more from the place on fewer
    #: than rot_decisive_pairs pairs is refused where the line sensors read it alike to less than
    #: echo_far_contrary_light and its edges line up fewer than echo_near_contrary_edges times as
    #: often as chance (``rotation._far_contrary``; -1: off). Found on the twin of room 1290003
    #: pair 0 (people, nothing changed; the wider check after the verdict on rooms 1200000
    #: onwards): the echoes followed from a features' pose of 3.0 pairs 12 deg off to the right
    #: turn, 835 mm said, 525 mm off with sigma_v 5 mm, reading -0.86 (the truth 0.71), edges
    #: 1.4 x chance. Of 12,740 answers replayed (rooms 1070000-1089999, 1140000-1179999 and
    #: 1250000-1289999 on mains 7436c46/bf94993/ceaf3a3, go's 1,229 captured scans; 6,792 of them
    #: at 700 mm or more) none reads under -0.3 save a confident wrong one (1283013/3, -0.62 at
    #: 311 mm); the lowest right ones -0.24 (1089011/3, 726 mm) and -0.22 (1159014/0, 1,117 mm):
    #: -0.5, a round figure between -0.24 and -0.62 (fresh rooms 1350000-1389999: 4,648 answers,
    #: the lowest right one 0.06). Measured: docs/ROTATION.md "Checked against what it rests on".
    echo_far_contrary_light: float = -0.5
    #: A pose the light took under the bar (``rotation._light_under_bar``) whose runner-up is
    #: the same turn with C - T elsewhere has their difference join sigma
    #: (``rotation._light_pick_tie``, as ``echo_tie_spread`` for the edges' tie-break). Found on
    #: fresh rooms 1155000 onwards: 1159005/2 and its twin (sparse, everything changed: the turn
    #: 0.6-3.8 deg off, the place 537 and 529 mm off with sigma_v 9 and 41 mm, 854-878 mm said;
    #: the pick laid 0.42 and 0.41 of the echoes, its runner-up at the same turn 0.38 and 0.36).
    #: On the 7,200 scans of rooms 1070000-1089999 and 1140000-1179999 it moved those two (sigma_v
    #: 970 and 981 mm, 483 and 459 mm off) and five right answers (sigma_v 9-14 mm to 0.8-1.4 m):
    #: docs/ROTATION.md "Checked against what it rests on".
    echo_light_pick_tie: bool = True
    #: A fit of the features' own at an echoes' pose's turn with C - T farther than
    #: echo_distinct_mm from it, on echo_same_turn_pairs pairs or more (more than the pose's) and
    #: lining up at least as many of the edges, is a second reading whose difference joins sigma
    #: (``rotation._same_turn_reading``; 0: off). Found on fresh rooms 1180000 onwards: 1183013/2
    #: (all: the echoes' pose at the right turn on 2.975 pairs, 876 mm said, 307 mm off with
    #: sigma_v 7 mm; the features' fit at the turn 5.76 pairs at the truth, edges 0.277 against
    #: the pose's 0.128): sigma_v 311 mm. On fresh rooms 1250000-1289999 (2,400 changed pairs and
    #: twins, main bf94993) such fits of 3.1-3.9 pairs stood 302-1,488 mm from seven right
    #: echoes' poses (3-29 mm off), one of 5.49 pairs from 1277007/0 and its twin (397 mm off,
    #: sigma_v 367 mm before, 419 after): 4.5, between 3.9 and 5.49.
    echo_same_turn_pairs: float = 4.5
    #: Beyond echo_near_edges_mm and within echo_floor_edges_mm, an echoes' pose whose edges line
    #: up less often than echo_floor_edges times chance is refused the same way; 0: off. Found
    #: on a held-out verdict (rooms 350000–354999, 353010/3): an echoes' half turn refined from 6
    #: pairs, saying 401 mm where the truth is 1.08 m away (727 mm off, σ 14 mm), with its edges
    #: at 0.53 times chance. Measured on the echoes' answers of 10 development ranges (160000–
    #: 185000, 205000, 265000, 275000 and 300000, 60 pairs a set, changed pairs and twins: 4,101
    #: right answers): between 350 and 800 mm one right answer has its edges below chance
    #: (279003/0, 646 mm, 0 times); a bar of 1.5 out to 600 mm would refuse two, and a bar falling
    #: from 3 at 350 mm to 1 at 700 mm five.
    echo_floor_edges: float = 1.0
    echo_floor_edges_mm: float = 800.0
    #: A pose of fewer than rot_half_turn_pairs consistent pairs that puts the robot within
    #: rot_half_turn_mm of the place is asked about the half turn: at φ + 180° (and
    #: ± rot_half_turn_span_deg) the range profiles' rot_half_turn_starts best translations are
    #: laid by the echoes, and where one of those poses keeps rot_min_pairs feature pairs of its
    #: own (the same explanation: their C − T within echo_distinct_mm) and lines up as many of the
    #: features' edges as the answer or keeps as many pairs (an answer of rot_min_pairs or more:
    #: 633003/3, an echoes' pose on no pair, 6 mm off), no rotation (``rotation._half_turn``;
    #: 0 pairs: off). A room's outline turned by half a turn lays the echoes from near its middle,
    #: and a few pairs matched by chance there name it. Found on a held-out verdict (rooms
    #: 500000 onwards, 500012/1's twin: 4 pairs, 315 mm said, 984 mm off with σ_v 15 mm; the
    #: half turn's second translation is the truth, 2.97 pairs, edges 4.9 × chance against the
    #: answer's 3.8) and the diagnosis tool's hunts (463006/0's twin, 692000/0's twin). On the
    #: 137 + 85 such answers of rooms 610000–629999 and 680000–684999 (changed pairs and twins),
    #: all right, the half turn's best rival lined up at most 0.54 of the answer's edges with
    #: fewer pairs: none refused; checked on rooms 710000–729999 and 635000–639999 (3,000 scans,
    #: none chosen on): none refused (docs/ROTATION.md "What an answer claims against what else
    #: was read").
    rot_half_turn_pairs: float = 6.0
    rot_half_turn_mm: float = 800.0
    rot_half_turn_span_deg: float = 4.0
    rot_half_turn_starts: int = 6
    #: An echoes' own pose with fewer than rot_outline_pairs feature pairs at it, near or far, is
    #: asked about the room's outline turned: at φ + 90°, 180° and 270° the range profiles'
    #: rot_half_turn_starts best translations are laid by the echoes, and where
    #: one of those poses lays rot_outline_laid or more of the share the answer lays and lines up
    #: more of the features' edges, no rotation (``rotation._outline_turned``; 0 pairs: off). A
    #: rectangle's half turn and a square's quarter turn lay the echoes about as well from
    #: anywhere in a sparse room, and a pair or two at either are chance matches (``_half_turn``
    #: asks near poses only, and wants the rival's own pairs). Found on a hunt's sparse rooms
    #: (bases 765200, 775200, 780200 and 780800, used): the twins of 779212/3, 779212/1 and
    #: 784812/0, 0–2 pairs, 91–180° off, 858–2,316 mm off with σ_v 10–124 mm, their turned rivals
    #: laying 0.48–0.77 (0.98–1.25 of the answer's share) and lining up 16–42 % of the edges
    #: against 6–17 %. Three pairs: echo_confirm_pairs; 0.7 of the share: below the wrong ones'
    #: rivals, above every right answer's rival that lined up more edges there (131 such answers
    #: asked, at most 0.61 of its share); the floor of 0.4 after fresh rooms 853208/2's twin (a
    #: right net lead laying 0.33, its rival 0.30 with more edges). A tie of the edges does not
    #: refuse (769206/1, right: no edge at either). Measured: docs/ROTATION.md "What an answer
    #: claims against what else was read".
    rot_outline_pairs: float = 3.0
    rot_outline_laid: float = 0.7
    rot_outline_min_laid: float = 0.4
    #: The same echoes' own poses are asked the line sensors about the room's half turn: where
    #: one of its poses (as ``_outline_turned`` finds them, laying rot_outline_laid of the share
    #: and rot_outline_min_laid or more) reads alike (``light_at``) rot_outline_light or more
    #: above the answer, refused (``rotation._outline_light``; 0: off). Found on room 904007 pair
    #: 2's twin (sparse, unchanged; the held-out verdict on rooms 900000 onwards): a half turn on
    #: 1.9 pairs, 908 mm said, 2,199 mm off with σ_v 396 mm, laying 0.56 and lining up 0.35 of
    #: the edges against the truth's 0.45 and 0.23 — the truth read 0.95, the answer 0.83. The
    #: rival must also read echo_light_best or more (the bar of a pose the light takes): without
    #: it three wrong answers other checks refuse were refused at rivals of 0.10–0.41. On rooms
    #: 880000–935000 and 1,020,000–1,030,000 (4,200 scans, main 17c1b38) the 19 right answers
    #: whose half turn was laid well enough to ask read 0.41 or more above their rivals; 0.05, a
    #: round figure under 904007/2's 0.12.
    rot_outline_light: float = 0.05
    #: An echoes' own pose on fewer than rot_outline_pairs feature pairs whose line sensors read
    #: what it lays onto each other under echo_light_floor is refused (``rotation._light_opposite``;
    #: −1: off). Found on room 889007 pair 2 (sparse, changed; rooms 885000 onwards): a quarter
    #: turn on no pair, 626 mm said, 2,018 mm off with σ_v 8 mm, reading −0.54 (the truth 0.62).
    #: Of 498 right answers of that kind on fourteen bases (880000, 885000, 930000, 935000,
    #: 1,020,000–1,035,000 on main 17c1b38; 940500, 945500, 950500 before) the lowest read −0.08
    #: and −0.04 (1029003/3, 954505/1); the bench's aligned pair 20308/1 (φ right, 401 mm off
    #: along a wall, σ covering it: "the bench pair whose edges chose") reads −0.34. −0.4, a
    #: round figure under it. A light floor of 0.2 was tried before and not kept (docs/ROTATION.md
    #: "Checked against what it rests on").
    echo_light_floor: float = -0.4
    #: An echoes' pose followed from a features' pose of fewer than echo_followed_outline_pairs
    #: consistent pairs is asked the half turn's light as an echoes' own pose of fewer than
    #: rot_outline_pairs is (``rotation._followed_light``; 0: off). Found on fresh rooms 1380000
    #: onwards: 1384007/2 (sparse, everything changed): the echoes followed from a features' pose
    #: of 1.0 pair to half a turn from the truth, 1,527 mm said, 557 mm off with sigma_v 10 mm,
    #: the light reading 0.04 there and 0.91 at the truth, which lays more of the echoes (0.64
    #: against 0.53). Answers of that kind are few: of some 15,000 answers replayed (rooms
    #: 1070000-1089999, 1140000-1179999, 1250000-1289999, 1350000-1389999 and go's captures)
    #: two rest on fewer than 3 pairs, that one and a right one reading 1.00; 3, as
    #: rot_outline_pairs. Measured: docs/ROTATION.md "Checked against what it rests on".
    echo_followed_outline_pairs: float = 3.0
    #: An echoes' pose with rot_min_pairs to echo_confirm_pairs feature pairs at it whose edges
    #: line up less often than echo_edge_chance times chance is refused even where its evidence
    #: leads (``rotation._few_pairs_edges``; False: off): the evidence is the pairs plus
    #: rot_pose_weight × the pose check, and the pose check reads the same range profiles the
    #: echoes laid, so a lead built on it is the echoes' word twice, not the features'. Found by
    #: the diagnosis tool's hunt on fresh rooms (682004/3's twin, light: a quarter turn with 2.5
    #: pairs, edges 1.4 × chance, evidence 7.9 leading the features' best, the truth's turn, by
    #: 2.4; 1182 mm off with σ_v 29 mm). Of the echoes' answers on rooms 610000–634999 and
    #: 680000–699999 (changed pairs and twins, 5,400 scans) it is the only one it refuses. Not
    #: where the features' best explanation lies at the same turn: fresh rooms 710000 and 635000
    #: onwards each showed one right answer so refused (714006/1, 639001/3); on rooms 710000–729999
    #: and 635000–639999 (3,000 scans) it then refuses none.
    echo_few_pairs_edges: bool = True
    #: The same asked of a pose the net share took (``rotation._net_lead``), whatever its pairs
    #: (``rotation._few_pairs_edges``; False: off): a go capture's (seed 501, trial 18, first
    #: scan: 5 pairs, 84° off, edges 1.09 × chance, 1,766 mm off with σ_v 68 mm) and 635012/3's
    #: twin (3.5 pairs, a half turn, edges 1.1 × chance, 2,235 mm off with σ_v 26 mm). The net
    #: leads' right answers on rooms 760000–779999 lined up 2.4–6.7 × chance (16 answers).
    echo_net_lead_edges: bool = True
    #: An echoes' pose where the features were too few (the echoes' own, followed from the
    #: features' pose, or a features' pose of fewer than echo_refine_pairs refined) is fitted
    #: again without the current echoes of each of echo_leave_sectors equal sectors of bearing; a
    #: fit that moves beyond the two fits' combined σ (echo_sector_sigmas) joins σ with its
    #: move (``rotation._sector_spread``; 0: off). Eight: 45° each, about a box's or a person's
    #: width at 1–2 m; not tuned (one value tried). Found on room 714002 pair 0 (sparse, changed:
    #: an echoes' pose 181 mm off with σ_v 11 mm, a moved box's sector moving it 187 mm to the
    #: truth); its gate after rooms 720000 onwards (two refined poses of 10 and 12 pairs, right,
    #: widened): docs/ROTATION.md "What an answer claims against what else was read".
    echo_leave_sectors: int = 8
    #: ... and a sector's fit that moves beyond this many of the two fits' combined σ joins σ
    #: (``rotation._sector_spread``; echo_conflict_sigmas, 3, before). The two fits share all
    #: the echoes but one sector's, so their summed covariance overstates their difference's;
    #: at 3 two confident wrong answers passed, the verdict's twin 609000/1 (a sector moving it
    #: 79 mm, 2.1 σ; 101.7 mm off with σ_v 30 mm) and a hunt's 762205/0 (48 mm, 2.0 σ; 108 mm
    #: off, σ_v 21 mm). Two, a round bar below both; it widens only σ, never an answer
    #: (docs/ROTATION.md "What an answer claims against what else was read").
    echo_sector_sigmas: float = 2.0
    #: The same echoes' poses are asked whether another of the range profiles' echo_tie_starts
    #: best translations at their turn lays the echoes as well: its difference joins σ
    #: (``rotation._translation_tie``; 0: off). Six, as rot_half_turn_starts; no bar of its own
    #: (as many echoes or more). Found on room 634012 pair 0 (sparse, changed; rooms 630000
    #: onwards, a check): φ right, 571 mm off with σ_v 10 mm, the same turn's translation that
    #: lays 0.003 more within 10 mm of the truth; the right answers asked then (six rooms) had
    #: none laying within 0.098 (docs/ROTATION.md "What an answer claims against what else was
    #: read").
    echo_tie_starts: int = 6
    #: An echoes' own pose on fewer than rot_outline_pairs feature pairs is fitted again from
    #: translations slid every echo_probe_step_mm out to echo_probe_mm along its C − T and across
    #: it, both ways — those that as they stand lay echo_probe_laid of its share or more: the
    #: farthest fit at its turn laying as many joins σ (``rotation._translation_probe``; 0: off).
    #: Found on room 904000 pair 0 (sparse, changed; the held-out verdict on rooms 900000
    #: onwards): φ 0.6° off, 440 mm off with σ_v 33 mm, laying 0.56 against the truth's 0.60;
    #: no start of the search or of ``_translation_tie`` lay in the truth's basin, the start
    #: slid 400 mm across it did (laid 0.60 as it stood). A metre: the verdict's miss and half
    #: again; steps of 200 mm, the basins there 300–700 mm wide. The screen at 0.8 of the share
    #: keeps it to about 1 % of the estimate's CPU time (20 fits on every such pose: 28 %; rooms
    #: 885000 onwards, 600 scans, ``process_time``), and still starts 904000/0's.
    echo_probe_mm: float = 1000.0
    echo_probe_step_mm: float = 200.0
    echo_probe_laid: float = 0.8

    #: The share of σ_φ added to every θ_c's spread (fuzzy and robust modes): a sweep chose 0.6 of
    #: the σ_φ of the time (1.7 × the fit's σ), i.e. 1.02 × the fit's σ, which is 0.93 of today's.
    rot_spread_share: float = 0.93

    # --- "here" (beyond the paper) --------------------------------------------------------------
    #: A fused distance within this many of its σ of 0 is "here": no bearing is given.
    here_sigmas: float = 2.0

    def replace(self, **changes):
        """A copy with some constants changed (calibration, tests)."""
        return dataclasses.replace(self, **changes)


#: The calibrated defaults (docs/CALIBRATION.md).
DEFAULT = MethodConfig()
