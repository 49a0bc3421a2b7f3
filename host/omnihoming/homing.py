"""The homing loop: scan, solve against a stored place, move, until within tolerance.

Paper §2: the whole task is an iteration of local homing. Each step scans where the robot is,
solves the vector (l, α) from the place to here and the direction home in the robot's own frame,
and moves l that way. The loop ends when the estimated distance is within ``tolerance_mm`` and the
scan's match supports that answer (arrived), when the step limit is reached, when the scans cannot
support an answer, or when the match is too weak to trust (lost: too few pairs, pairs that disagree,
a large residual). Between scans the loop knows how it moved: the answer it drove on, moved by
that move, predicts the next answer (dead reckoning, ``Guess``); the next scan's rotation is also
estimated with that prediction as a prior, and an answer that disagrees with it is not driven on.
A route is a chain of such loops through stored places.

Moving is a ``Mover``: on the virtual board it drives the simulated robot as a differential-drive
base does (turn in place, then drive straight, with seeded errors on both; the board stops the
robot where it bumps into a wall or box); on a real robot it runs a configured drive command, or
prints the move for a person to make.

Directions: ``home_heading_deg`` is the direction home in the *current scan's* frame (measured like
the current scan's θ, from the scanner's index mark, counter-clockwise). A robot whose index mark
faces forward turns by ``turn_deg`` = that direction wrapped into (−180°, 180°] (ccw positive), then
drives ``distance_mm`` forward; a holonomic robot drives towards ``heading_deg`` (the same direction
in [0°, 360°)) without turning.
"""

import math
import random
import shlex
import shutil
import string
import subprocess
import sys
from dataclasses import dataclass, field

import numpy as np

from omnihoming import progress
from omnihoming.acquire import take_scan
from omnihoming.errors import BadInput, DriveError
from omnihoming.method import echofit, ranges
from omnihoming.method import rotation as rotation_mod
from omnihoming.method.config import DEFAULT as DEFAULT_CONFIG
from omnihoming.method.geometry import polar_to_xy, wrap180
from omnihoming.method.solve import as_arrays, estimate_rotation, solve
from omnihoming.report import scan_truth

#: The solver mode for homing: ``robust`` (fuzzy pairs fused as vectors, outliers down-weighted)
#: rather than the paper's ``fuzzy``. The paper's distance l̃ has a support that starts at 0 near a
#: place, so its centre of area cannot come near 0: ``fuzzy`` stalls some 40 mm short of the place
#: (estimates ~70 mm at 13-40 mm truth on the default world), while ``robust`` converges
#: (12 mm estimated at 13 mm truth). docs/CALIBRATION.md has the short-baseline figures.
DEFAULT_MODE = "robust"

#: When a scan's match supports its answer (``supports``); otherwise the robot is "lost". Measured
#: with tools/lost_stats.py on the default world (284 free poses 0-3 m from the target, robust
#: mode, docs/CALIBRATION.md "Lost or arrived"): every answer carried by 4 or more pairs was within
#: 4.3 % of the distance; every one that was off by metres was carried by 1-3 pairs. So a move needs
#: MIN_PAIRS_USED pairs carrying weight in the fusion and a distance uncertainty (which the fusion
#: scales up by the residuals' reduced χ² when the pairs scatter) of at most MAX_SIGMA_FRACTION of
#: the distance (good answers: at most 0.09). Arrival asks more, as it ends the loop on one scan:
#: within 40 mm of the place every answer had 25-28 pairs, agreement (the mean Tukey biweight;
#: 1 = every pair agrees) 0.90-0.99 and a 2 mm uncertainty, so ARRIVE_MIN_PAIRS, ARRIVE_MIN_AGREEMENT
#: and ARRIVE_MAX_L_SIGMA_MM leave a wide margin for real scans and refuse a chance match.
MIN_PAIRS_USED = 4
MAX_SIGMA_FRACTION = 0.5
ARRIVE_MIN_PAIRS = 8
ARRIVE_MIN_AGREEMENT = 0.6
ARRIVE_MAX_L_SIGMA_MM = 10.0
#: A place recorded with few features (a sparse room: plain walls, a few boxes, 7-9 features) can
#: never be matched by ARRIVE_MIN_PAIRS pairs, the less so when a box of it has moved: there,
#: arrival asks ARRIVE_MIN_SHARE of the place's own features, and never fewer than a move does (on
#: the shipped sparse world 6-7 of its 7 features carry the answer within 10 mm of the place, 4
#: after a box moved and one was added; the distance σ and agreement limits hold as for any place).
ARRIVE_MIN_SHARE = 0.5
ARRIVE_MIN_PAIRS_FEW = MIN_PAIRS_USED
#: An arrival confirmed by dead reckoning — the answer agrees with where the last answer driven on,
#: moved by the move since, says the robot is: two scans, from two places, say so — asks the pairs
#: a move does (MIN_PAIRS_USED) and a distance σ of at most ARRIVE_CONFIRMED_MAX_L_SIGMA_MM. Near
#: a place of a changed sparse room the answers have 3-4 pairs, σ_l 13-34 mm and often no
#: direction (too close to tell): alone they never arrive, and an exploratory move from there
#: costs two or three scans to come back.
ARRIVE_CONFIRMED_MAX_L_SIGMA_MM = 20.0

#: A weak answer: carried by fewer pairs than ``supports`` asks of a move (MIN_PAIRS_USED), but at
#: least WEAK_MIN_PAIRS and WEAK_MIN_SHARE of the place's own features, its rotation fixed within
#: WEAK_MAX_PHI_SIGMA_DEG (1σ) and its distance σ within MAX_SIGMA_FRACTION of the distance, as a
#: move asks. So only a place recorded with few features (fewer than 16: a sparse room's plain
#: walls and few boxes) has weak answers: 3 pairs, what its scans give 0.3-1.3 m from it. A weak
#: answer is driven on, but only for a short step (``weak_step``): l − σ_v (short of the place
#: when the answer is right to its σ; σ_v = √(σ_l² + (l·σ_α)²)), at least half of l, at most
#: WEAK_STEP_MAX_MM (the whole of l within NEAR_MM); then a new scan nearer the place, which
#: matches more pairs. Measured on first scans at 420 random starts 0.3-2 m from the place in the
#: 5 shipped changed worlds and 30 generated ones (from 70600, 70700 and 70900, apart from the
#: trials' seeds; robust mode, the method before the echoes' registration): 36 answers of 2-3
#: pairs passed the share and σ_l rules, all in sparse rooms (places of 6-13 features), errors
#: 4-202 mm, none confidently wrong; of the 30 of 3 pairs 3 were off by more than their σ_v, of
#: the 6 of 2 pairs 3 — a σ from the scatter of two vectors says little, and in the trials a
#: 2-pair answer was 167 mm off with a σ_v of 51 mm (seed 31, sparse-all: confidently wrong). The
#: other rules leave out what was not safe: a 3-pair answer of a 26-feature place 302 mm off; in
#: the trials a 2-pair answer of a feature-rich place 2 m off with a σ_v of 53 mm, and a 3-pair
#: answer whose rotation's σ was 15.3° 833 mm off with a σ_v of 199 mm (seed 1,
#: sparse-70261-people), where the 9 other weak answers driven on in those trials (errors 17-209
#: mm) had σ_φ 0.8-13.3°, all but one under 10°.
WEAK_MIN_PAIRS = 3
WEAK_MIN_SHARE = 0.2
WEAK_MAX_PHI_SIGMA_DEG = 10.0
WEAK_STEP_MAX_MM = 600.0

#: Where the sonar's echoes, registered point by point, fixed an answer's pose (``echo_fixed``:
#: the method does so where the features fix no rotation or few pairs), its l, α and σ are the
#: echoes' and its feature pairs are not what carries it: ``supports`` asks no pair count of it
#: (``echo_carried``) — at a place with few features (under 16, as weak answers) and with at least
#: ECHO_MIN_PAIRS feature pairs agreeing. Measured in three runs of go's trials
#: (``tools/go_trials.py changed --trials 4 --generated 10``: seed 1 with world seed 70260 once,
#: seed 11 with 70300 twice, with two versions of the loop; the method of main at d001630), echo
#: answers at sparse rooms' places: with 2-3 feature pairs 69, none
#: confidently wrong (errors 1-22 mm); with 1 pair 37, 2 of them 1.1-1.2 m off with a σ_v of
#: 8-10 mm; with none 18, 12 of them 1.0-2.0 m off so (a plain room's walls fit more than one
#: pose). At textured places all 4 echo answers with 0-2 pairs were so; the rest had 4 or more.
#: ECHO_MIN_PAIRS was 2 on that count; with the method's later checks, in ten trial sets (seeds 1,
#: 11, 23, 51, 61, 71, 81, 91, 101, 111 with world seeds 70260, 70300, 70400, 71000, 71100,
#: 71200, 71300, 71400, 71500, 71600; main at bf3202c) an echoes' answer on 2 pairs at a sparse place 1.87 m out said 476 mm
#: with σ_l 83 mm and was 3.19 m off (seed 111, sparse-71609-people): a step driven on a
#: confidently wrong answer. At 3 such an answer is ``tentative`` (remembered until a later scan
#: agrees): the same ten sets then drove no step on a confident wrong answer, and 533 of the 600
#: starts got home against 537 at 2.
ECHO_MIN_PAIRS = 3

#: The last move, arrived on by dead reckoning (``final_move``): a supported answer within
#: FINAL_MAX_MM of the place whose match would support arrival (``supports`` with ``arriving``;
#: ``confirmed`` when it agrees with dead reckoning) is driven the whole way, and the loop arrives
#: without another scan when the move did not bump and the robot's position after it is known to
#: within the tolerance: FINAL_SIGMAS × √(trace of its covariance) — the answer's σ_l along and
#: l·σ_α across, and the move's own errors as dead reckoning counts them (DR_TURN_SIGMA_DEG…) — at
#: most ``tolerance_mm``. For a 2-D Gaussian of equal σ each way, √trace = √2 σ, so 2√trace =
#: 2.83 σ, exceeded with probability e^−4 = 1.8 %. A long drive lands some 20-50 mm off (3 % of
#: the distance and a turn's 1.5° on the virtual robot); the short move from there, and its scan,
#: cost one scan each: in go's trials (seed 1, main at b201be3) 3 of the 4 arrivals in 5 scans
#: had scanned 40-49 mm from the place (σ_l 2-5 mm, 4-10 pairs) one scan before arriving.
FINAL_MAX_MM = 100.0
FINAL_SIGMAS = 2.0

#: An answer the echoes fixed on too few feature pairs to be carried by them (fewer than
#: ECHO_MIN_PAIRS, at least TENTATIVE_MIN_PAIRS; ``tentative``) is not driven on, but it is
#: remembered: moved by the exploratory moves made since (dead reckoning, ``Guess.moved``), it says
#: where a later scan should find the robot. The scans' own answer of a later scan that is such an
#: answer too and agrees with it (``Guess.agrees``) is taken (``confirms``): two scans from two
#: places, each solved alone, name one pose. A wrong echoes' pose of a plain room (walls that fit
#: more than one pose) moves as the truth does only where the room looks the same from both places.
#: Only the scans' own answer counts: one solved with the remembered rotation as a prior would
#: confirm it whether right or not. Of the two, at least one must have CONFIRM_MIN_PAIRS feature
#: pairs. Measured on go's trials' answers (``tools/go_trials.py changed --trials 4 --generated
#: 10``, the six sets of seeds 1, 11, 23, 51, 61 and 71, main at e068ff1): the echoes' answers at
#: places with few features with no feature pair, 8, all within 10 mm; with 1 pair 38, one of
#: them 1.7 m off (sparse-71009-people, seed 51; no later answer agreed with it). With the method
#: of d001630 most answers with no feature pair were wrong (12 of 18; two in a row agreed, both
#: wrong): TENTATIVE_MIN_PAIRS was 1, and one of two must still have a pair. In seed 61's trials
#: two runs had a right answer with no pair and a right one with 1 pair in a row, both refused, and
#: ended "lost".
TENTATIVE_MIN_PAIRS = 0
CONFIRM_MIN_PAIRS = 1
#: An echoes' answer that agrees with where the answer driven on last, moved by the moves since,
#: says the robot is (``supports``' ``confirmed``) is carried on ECHO_CONFIRMED_MIN_PAIRS feature
#: pairs (the one scan solved with that answer's rotation as a prior too: it must not carry itself).
ECHO_CONFIRMED_MIN_PAIRS = 1
#: ... but not an arrival, which ends the run: that asks ECHO_CONFIRMED_ARRIVE_MIN_PAIRS, the
#: ECHO_MIN_PAIRS an echoes' answer is carried on alone. In go's final check on 2026-12-25
#: (``tools/go_misses.py capture --trials 4 --generated 10 --seed 811 --world-seed 297010``, main
#: at 8dd7979, its loop and the loop after it alike) two runs in sparse-297015-light arrived
#: 1958 mm from the place: an echoes' answer of 1 pair saying about 300 mm (1.7 m out), confirmed
#: by the next (a plain room's wrong pose moves as the truth does), driven on, and the third
#: scan's 1-pair answer of 4 and 9 mm agreeing with dead reckoning. With 2 pairs asked they
#: arrived one scan later on 2-pair answers, 1957 and 1951 mm off. Of the arrivals on 1-2 pairs
#: in go's captures of that day (seeds 701-751 and 801-831, two loops each) 7 were right (0-13 mm)
#: and those 2 false; with the rule seed 811 had no false arrival, and the 7 right ones (seeds 721
#: and 821, sparse rooms with everything changed) waited for 3 pairs: 6 of them missed, 1 late.
ECHO_CONFIRMED_ARRIVE_MIN_PAIRS = ECHO_MIN_PAIRS
#: ... unless the line sensors read the place alike (``read_alike``): then an echoes' answer that
#: agrees with dead reckoning arrives on the ECHO_CONFIRMED_MIN_PAIRS it moves on. The method asks
#: an echoes' own pose within 350 mm of the place on fewer than three pairs to read alike
#: (``rotation._near_pairs``) or refuses it; a half turn from the place's reflection reads
#: 0.45-0.64 (sparse-297015-light), the right answers of 1-2 pairs at the place 0.90-1.00
#: (docs/ROTATION.md "Checked against what it rests on"). So the answer that arrives rests on
#: three readings that do not share a cause: the echoes' pose, the light there, and where dead
#: reckoning put the robot. The solve with dead reckoning's φ as a prior is not so checked
#: (the method stands aside where a prior holds φ), and arrives on ECHO_CONFIRMED_ARRIVE_MIN_PAIRS.
#: ... and on no pair at all where they read it all but exactly alike (``alike_arrival``: the
#: two line sensors' agreement at the echoes' pose, ``rotation.light_at``, at least
#: ARRIVE_ALIKE_LIGHT), the distance σ within ARRIVE_CONFIRMED_MAX_L_SIGMA_MM as ever. A place
#: whose boxes moved leaves no feature pair from the place itself: in go's final check of
#: 2026-12-25 (``tools/go_misses.py capture --trials 4 --generated 10 --seed 1421 --world-seed
#: 297140``, main at 7436c46) all four runs of sparse-297143-furniture drove to 6-16 mm from the
#: place on answers dead reckoning confirmed, and their scans there answered 1-15 mm (0-3 mm off,
#: σ_l 3 mm) on no pair, reading 0.9996-1.0000, and were never let arrive. The light names the
#: pose of the room, not where within centimetres (80 mm from that place it still reads 0.9991):
#: the distance is the echoes'. In the 240 captures of go's trials the steps that said under
#: 50 mm with the robot farther were the half turns from the place's reflection in
#: sparse-297015-light (1.9 m off, reading 0.45-0.64; the method now refuses them) and 21 from
#: 50-57 mm (solved again on main a6943a4's method: 42-61 mm said, 1-9 mm off, 0.75-0.9993). In
#: that room with its walls' and boxes' albedos made point-symmetric (a constructed adversary:
#: the light cannot tell the place from its reflection turned) the half turn reads 0.980-0.982.
ARRIVE_ALIKE_LIGHT = 0.998
#: ... from a scan at least CONFIRM_MIN_TRAVEL_MM (driven, by dead reckoning; the robot's own
#: size) from the one that gave the remembered answer: in go's trials an exploratory move that
#: bumped at once left the robot where it was, and its next scan gave the same wrong answer
#: (1.3 m off) again; a move stopped by a bump after 169 mm gave a right confirmation (seed 11).
CONFIRM_MIN_TRAVEL_MM = 100.0

#: Doubtful answers (no answer, or one whose match does not support driving on it: ``supports``).
#: ``go`` does not drive on one; it makes an exploratory move — EXPLORE_MM, towards the
#: doubtful answer's home direction when the scan's sonar shows that way free, else the freest
#: direction the sonar shows (not back the way the last exploratory move came) — and scans again,
#: at most EXPLORE_MOVES times in one run (``--explore N``); then, or when no direction is free, it
#: stops without arriving (exit 3) saying why. A move changes what the scanner sees (what a
#: person or a moved box hid, the features a far wall's edges gave too few of) and costs one scan.
#: 700 mm rather than 300: the scans with no answer are mostly 1.1-2 m from the place, where a
#: longer move brings more of it into view when it goes the right way; towards a doubtful answer
#: half the distance it says, at least EXPLORE_MIN_MM (``explore_distance``). Not a long way on a
#: doubtful answer: with no answer there is no distance to drive on, only a direction to look
#: in; the sonar must show the way free for the move and 250 mm more (``explore_heading``), and
#: a run makes at most EXPLORE_MOVES of them. In go's trials (``tools/go_trials.py changed
#: --trials 4 --generated 10``, 60 starts each; seed 1, seed 11 with world seed 70300, seed 23
#: with 70400; this machine, load 5-9 with other work running, 06:35-06:45): with the loop of
#: main at 5572c24, home 51, 50, 51 of 60 with 500 mm; 53, 51, 53 with 700; 52, -, 53 with 900;
#: with the loop of 7875bb3 (700 mm and the half-way rule) 53, 52, 53 — docs/CHANGED-WORLDS.md's
#: table. (With 300 mm, on the loop of fb25e50, seed 23 got 49 where 500 got 51.)
EXPLORE_MOVES = 2
EXPLORE_MM = 700.0
#: What an exploratory move went towards (a step's ``explore_towards`` in ``go --json`` and its
#: message): home as the answer driven on last, moved since, says (``Guess.home``); a doubtful
#: answer's home direction; home under the likeliest rotation (``likely_heading``); under the
#: echoes' best pose (``echo_heading``); the middle of the room (``middle_heading``); where the
#: sonar shows the most room (the preferred way not free, or none); around an obstacle in the way
#: home (``detour_heading``); with the exploratory moves spent, the tentative answer of the last
#: chance (``last_step``).
(TOWARDS_DEAD_RECKONING, TOWARDS_DOUBTFUL, TOWARDS_ROTATION, TOWARDS_ECHOES, TOWARDS_MIDDLE,
 TOWARDS_ROOM, TOWARDS_AROUND, TOWARDS_TENTATIVE, TOWARDS_EARLIER) = EXPLORE_TOWARDS = (
    "dead reckoning", "the doubtful answer", "the likeliest rotation", "the echoes' best pose",
    "the middle of the room", "the most room", "around an obstacle", "the tentative answer",
    "an earlier doubtful answer")
#: Near the place (an answer within NEAR_MM) a doubtful answer's exploratory move is
#: NEAR_EXPLORE_MM: one the length of an exploratory move would leave the place it nearly reached.
#: It is longer than the CONFIRM_MIN_TRAVEL_MM (100 mm) a later scan's answer must have travelled
#: from a remembered one to confirm it (``confirms``), by 20 mm, 5.6 σ of the virtual robot's 3 %
#: distance error (3.6 mm): at 100 mm, as it was, the move came up short of it about half the time. In go's
#: trial captures (``tools/go_misses.py capture``; seeds 61, 81-151, main at e234ebb-7c63ecd) 3
#: such moves were made; 2 travelled 93.6 and 93.8 mm, and the next scan's answer (the echoes', on
#: 2 feature pairs; 3 and 1 mm from the truth) agreed with the remembered one but could not confirm
#: it: both runs ended "lost" (seed 101, sparse-71507-all; seed 61, sparse-71103-furniture).
NEAR_MM = 300.0
NEAR_EXPLORE_MM = 120.0
#: Towards a doubtful answer's home direction an exploratory move goes half the distance the answer
#: says, but at least EXPLORE_MIN_MM (and at most ``explore_mm``): an answer not driven on is never
#: followed most of the way, and a move much shorter than this changes little of what the scanner
#: sees (the 300 mm every exploratory move was before the longer ones, ``EXPLORE_MM``).
EXPLORE_MIN_MM = 300.0
#: With no answer, the way explored is the home direction under the rotation that explains the
#: scans best (``likely_heading``), when the answer under it has LIKELY_MIN_PAIRS pairs or more,
#: else towards the middle of the room the sonar shows (``middle_heading``: the mean of the
#: echoes, from where more of the room is in view), else the freest direction. Measured on the
#: first scans with no answer at 120 random starts 1-2 m from the place in 15 changed worlds (the
#: shipped ones and generated ones from 70800, apart from the trials' seeds; 72 with no answer):
#: within 30° of the true way home — the freest direction 28 of 72 times, the middle of the room
#: 35, the best rotation's home direction 19 of the 33 times it has one (the middle 17 of those);
#: the two together 37 of 72, within 60° 46. (Between the home directions of two equally likely
#: rotations, when they agree within 45°: 15 of 30, the middle 17 of those.)
#: An exploratory direction is free when every sonar echo within EXPLORE_WINDOW_DEG of it (the
#: sonar's own cone already takes the nearest echo over ±7.5°) is farther than the move plus
#: EXPLORE_CLEAR_MM (the robot's radius, 100 mm, and room to spare); directions with no echo at
#: all say nothing and are not taken.
LIKELY_MIN_PAIRS = 2
EXPLORE_WINDOW_DEG = 15.0
EXPLORE_CLEAR_MM = 250.0
#: ... and it is not within EXPLORE_AVOID_DEG of the way back of the last exploratory move.
EXPLORE_AVOID_DEG = 60.0
#: The guesses in the order the loop takes them (``guess_heading``): the likeliest rotation's
#: home direction, else the middle of the room, else the echoes' best pose's (the echoes' came
#: before the middle). On go's trial captures of 2026-12-25 (``tools/go_misses.py capture
#: --trials 4 --generated 10``, seeds 1101, 1111, … 1171 with world seeds 296370, 296380, …
#: 296440; main 17c1b38's loop), of the 76 first scans with no answer, within 30° of the true way
#: home: the loop's way then 35 (more than 90° off 18), the echoes' best pose's 27 of 76 (19), the
#: middle's 39 of 73 (16), the likeliest rotation's 22 of the 41 it has one for (9), and in this
#: order 42 of 73 (15). The same eight sets run with it: 438 of 480 home against 436; on go's
#: final check (seeds 1201-1231 with world seeds 297080-297110, nothing chosen on them) 219 of
#: 240 either way, 3 runs changed (docs/CHANGED-WORLDS.md, "The middle before the echoes' pose").
GUESS_ORDER = (TOWARDS_ROTATION, TOWARDS_MIDDLE, TOWARDS_ECHOES)
#: The guesses of a scan with no answer after an exploratory move (nothing driven on, no doubtful
#: answer to go by): the middle of the room, else the echoes' best pose — not the likeliest
#: rotation, whose way from a second scan leads away more often than the others'. On go's trial
#: captures of development seeds (``tools/go_misses.py capture --trials 4 --generated 10``, seeds
#: 1101-1171 with world seeds 296370-296440 on main 17c1b38, 1301-1331 with 296450-296480 on main
#: 7436c46), of the 46 second scans with no answer after a first move on none, solved again: the
#: way GUESS_ORDER takes (where the sonar shows it free, else the most room) lay within 30° of
#: the true way home in 7 and more than 90° off in 20, this order's 10 and 15; the likeliest
#: rotation's own way, where it has one of 2 pairs or more, 3 of 21 and 12 of 21, the middle's 13
#: of 39 and 12 of 39 (on first scans the likeliest rotation's is the best of the three: the note
#: before GUESS_ORDER). The trials: docs/CHANGED-WORLDS.md, "After a move, not the likeliest
#: rotation".
AFTER_MOVE_ORDER = (TOWARDS_MIDDLE, TOWARDS_ECHOES)
#: Where a way an answer gives (a doubtful answer's home direction, an earlier doubtful answer's
#: moved since) is not free for the whole move, the move goes along it as far as the sonar shows
#: it free (``shorter_way``: at least EXPLORE_MIN_MM), else round it by the free corridor nearest
#: it (``detour_heading``, as dead reckoning's way is at once); only then the most room. A
#: doubtful answer's direction is seldom wrong where its distance is in doubt: of the 98 doubtful
#: answers explored towards in go's trial captures (``tools/go_misses.py capture --trials 4
#: --generated 10``, seeds 701-751 with world seeds 296250-296300, main at 8dd7979), 96 pointed
#: within 5° of the true way home (2: 83° and 173°, answers of 0 and 2 pairs 0.5-1 m off). Where
#: the way was not free (12 of them) the loop had taken the most room, 14-162° off that way, and
#: 5 of those 12 runs missed (3 stopped blocked after the detours, 2 with no answer).
#: After an exploratory move on a doubtful answer, a later scan with no answer (and none driven
#: on) is explored from where that answer, moved by the moves since, says home is
#: (TOWARDS_EARLIER, ``Guess.home``: half the distance it says, as for a doubtful answer), before
#: any guess: in the same captures a run whose first scan's doubtful answer was right (2 pairs,
#: 11 mm off) and whose second scan had none went 158° off home under the likeliest rotation.
#: With both, the six sets got 336 of 360 home against 331 with the loop before (seed 731: 58
#: against 53; docs/CHANGED-WORLDS.md, "A doubtful answer's way"). A guess's way (the likeliest
#: rotation's, the echoes' best pose's, the middle's) that is not free goes to the most room as
#: before: taken as far as it is free, in four of those sets (seeds 701-731) it changed 9 runs,
#: 1 home that had missed and 3 missed that had got home (in two of seed 701's the echoes' way lay
#: 145-146° off home, the most room 0-1°).
#: A move on a supported answer whose way is blocked — a place the sonar does not show free inside
#: the corridor the robot would sweep, before its end (``blocked_mm``, CORRIDOR_MARGIN_MM below),
#: or the last move bumped into something and home lies ahead again (within BLOCKED_AHEAD_DEG of
#: where the robot faces) — is not driven into the obstacle: the robot drives up to it, stopping
#: BLOCKED_MARGIN_MM short (its front that far from where the obstacle may begin: room to turn
#: away, and the virtual robot's 3 % distance error over a 5 m drive), when that is most of the
#: way, else makes an exploratory move around it (``detour_heading``: the free way nearest the
#: home direction), as far as its radius and BLOCKED_MARGIN_MM past where the obstacle may begin
#: when that way is free.
#: A robot that has just bumped touches what it bumped into, where it was driving (ahead, for a
#: base that turns to drive): no move within BLOCKED_AHEAD_DEG of that way gets anywhere (its
#: footprint would go further into the contact at once), so none is chosen — not a drive home,
#: an exploratory move nor a way around. In go's trial captures (``tools/go_misses.py capture``,
#: 18 sets of 60 starts, seeds 81-251) 35 moves after a bump went within 90° of the way it had
#: been driving: 33 of them did not move at all. (It was 60°, for a drive home only.)
BLOCKED_MARGIN_MM = 150.0
#: Of the drive home, the share the obstacle leaves to drive up to (``reach_mm``) under which the
#: loop goes round it instead (BLOCKED_ROUND_SHARE), and at or under which, with no way round, it
#: stops: nothing worth driving is left (BLOCKED_STOP_SHARE).
BLOCKED_ROUND_SHARE = 0.6
BLOCKED_STOP_SHARE = 0.1
BLOCKED_AHEAD_DEG = 90.0
#: The corridor a move sweeps: the robot's radius, CORRIDOR_MARGIN_MM (the sonar's range noise, a
#: few mm, and room to spare) and, a distance a along the path, a·tan(CORRIDOR_SPREAD_DEG) (how
#: far the robot's heading errors take it aside by then: the virtual robot's 1.5° turn and
#: 1.5°/m drift, 3° after a metre, 52 mm), each side of the path. Where a surface may stand is
#: what the sonar's cones do not show free (``free_range_mm``), not each echo drawn at its
#: reading's bearing with a wide margin: an echo is the nearest surface anywhere in a 15° cone,
#: and drawn so, a wall 170-250 mm beside the robot looked like one ahead. In go's trials (seeds
#: 1, 11, 23, 51, 61 and 71, main at e068ff1) 5 of the 9 runs stopped as blocked had a supported
#: answer and "no way around": a wall or box 145-250 mm beside the way home, with the old corridor
#: of 250 mm each side.
CORRIDOR_MARGIN_MM = 20.0
CORRIDOR_SPREAD_DEG = 3.0
#: Half the sonar's cone (degrees): the method's ``fz_r_cone_deg``, the virtual sonar's 15°.
SONAR_HALF_CONE_DEG = DEFAULT_CONFIG.fz_r_cone_deg / 2.0
#: The way around (``detour_heading``): the direction nearest home, DETOUR_STEP_DEG apart and at
#: most DETOUR_MAX_DEG off it, whose corridor is free for the move.
#: Where no way within DETOUR_MAX_DEG of home is free (a box beside a wall; just after a bump with
#: home ahead, when every way within BLOCKED_AHEAD_DEG of the contact is closed and DETOUR_MAX_DEG
#: leaves only the four at 90° and 105° each side), the way around is looked for all round
#: (WIDE_DETOUR_MAX_DEG: back the way it came too) and, when no way is free for a whole exploratory
#: move, for a move of EXPLORE_MIN_MM (``wide_detour``): a scan from a step aside sees the way
#: anew. In go's trial captures three runs stopped "blocked ... and no way around is free" with a
#: right answer and their explorations unused: seed 271 with world seed 296080 (main at 93759b3),
#: just after bumps, with 9 and 1 pairs 1.2 and 0.9 m from the place, and seed 311 with 296140
#: (main at 500ef82), on its first scan, with 3 pairs 1.1 m out, a person 103 mm ahead.
DETOUR_STEP_DEG = 15.0
DETOUR_MAX_DEG = 105.0
WIDE_DETOUR_MAX_DEG = 180.0

#: The robot's footprint radius (mm): what a blocked way home must leave room for (the virtual
#: robot's, ``boards/virtual/world.ROBOT_RADIUS_MM``).
ROBOT_RADIUS_MM = 100.0

#: Seconds a drive command may run before it is stopped (``--drive-timeout``).
DRIVE_TIMEOUT_S = 120.0


@dataclass
class Step:
    """One iteration: where the robot was (truth, virtual only), what the solver said, the move."""

    step: int
    answerable: bool
    l_mm: float | None
    alpha_deg: float | None
    home_heading_deg: float | None
    uncertainty: dict
    rotation_deg: float | None = None
    turn_deg: float | None = None
    moved_mm: float = 0.0
    bumped: bool = False
    pose: tuple | None = None  # the true (x_mm, y_mm, heading_deg) before the move (virtual board)
    true_error_mm: float | None = None  # |place - pose| (virtual board)
    true_alpha_deg: float | None = None  # the true α, in the target scan's frame (virtual board)
    explore: bool = False  # the move was an exploratory one (the answer was doubtful)
    doubt: str | None = None  # why the answer was not driven on
    #: the answer against where the answer driven on before, moved by the moves since, says the
    #: robot is (``Guess``): "agrees", "disagrees", or None (nothing predicted, or no answer)
    dead_reckoning: str | None = None
    #: the move was the last, arrived on by dead reckoning (``final_move``): no scan after it
    final: bool = False
    #: what an exploratory move (or the last chance's step) went towards (``EXPLORE_TOWARDS``), None
    #: for any other step
    explore_towards: str | None = None
    #: the answer is the pose this scan's echoes and the scan before's, laid as one, give
    #: (``joint_answer``): the scan alone had none to drive on
    joint: bool = False
    #: the step was driven on a tentative answer with the exploratory moves spent (``last_step``:
    #: this scan's, or one remembered since, ``remembered_from``); not an exploratory move
    last_chance: bool = False
    #: the step (its number) whose tentative answer, remembered since, the last chance was driven
    #: on where this scan had no answer (``Guess.last_chance``); None for any other step
    remembered_from: int | None = None
    #: the second leg of a step round what blocked the way home (``round_legs``): its turn, the
    #: distance asked and driven; None for any other step (the step's own turn is the first leg's,
    #: its moved_mm both legs')
    second_leg: dict | None = None

    @property
    def pose_mm(self):
        return None if self.pose is None else self.pose[:2]

    def as_dict(self):
        out = {"step": self.step, "answerable": self.answerable, "l_mm": _r(self.l_mm),
               "alpha_deg": _r(self.alpha_deg), "home_heading_deg": _r(self.home_heading_deg),
               "rotation_deg": _r(self.rotation_deg), "turn_deg": _r(self.turn_deg),
               "uncertainty": self.uncertainty, "moved_mm": _r(self.moved_mm), "bumped": self.bumped,
               "explore": self.explore, "doubt": self.doubt, "dead_reckoning": self.dead_reckoning,
               "final": self.final, "explore_towards": self.explore_towards, "joint": self.joint,
               "last_chance": self.last_chance, "remembered_from": self.remembered_from,
               "second_leg": self.second_leg}
        if self.pose is not None:
            out["pose"] = _pose_dict(self.pose)
            out["true_distance_mm"] = _r(self.true_error_mm)
            out["true_alpha_deg"] = _r(self.true_alpha_deg)
        return out


@dataclass
class HomingRun:
    place: str
    arrived: bool
    reason: str
    steps: list = field(default_factory=list)
    lost: bool = False
    final_pose: tuple | None = None
    final_true_distance_mm: float | None = None

    @property
    def final_pose_mm(self):
        return None if self.final_pose is None else self.final_pose[:2]

    @property
    def bumps(self):
        return sum(1 for s in self.steps if s.bumped)

    @property
    def explored(self):
        """The exploratory moves the run made on doubtful answers."""
        return sum(1 for s in self.steps if s.explore)

    def as_dict(self):
        out = {"place": self.place, "arrived": self.arrived, "lost": self.lost,
               "reason": self.reason, "scans": len(self.steps), "bumps": self.bumps,
               "explored": self.explored,
               "steps": [s.as_dict() for s in self.steps]}
        if self.final_pose is not None:
            out["final_pose"] = _pose_dict(self.final_pose)
            out["final_true_distance_mm"] = _r(self.final_true_distance_mm)
        return out


def _r(v, nd=2):
    return None if v is None else round(float(v), nd)


def _pose_dict(pose):
    return {"x_mm": pose[0], "y_mm": pose[1], "heading_deg": _r(pose[2])}


def turn_for(heading_deg):
    """The relative turn (degrees, ccw positive, in (−180, 180]) that faces ``heading_deg``."""
    t = wrap180(float(heading_deg))
    return 180.0 if t == -180.0 else t


@dataclass
class Moved:
    """What a mover reports back: how far the robot went and whether it bumped into something."""

    moved_mm: float
    bumped: bool = False


class VirtualMover:
    """Drives the virtual robot as a differential-drive base: turn in place, then drive straight.

    Errors (1σ, each multiplied by ``noise``, seeded): the turn is off by TURN_SIGMA_DEG; while
    driving the heading drifts by DRIFT_SIGMA_DEG_PER_M per metre (the path is the arc of a
    constant drift, sent to the board as its chord); the distance is off by DISTANCE_SIGMA_FRAC.
    The board moves the robot and stops it where its footprint first touches a wall or box (a bump).
    """

    TURN_SIGMA_DEG = 1.5
    DRIFT_SIGMA_DEG_PER_M = 1.5
    DISTANCE_SIGMA_FRAC = 0.03
    turns = True  # the scanner turns with the robot (dead reckoning adds the turn to φ)

    def __init__(self, dev, noise=1.0, seed=7):
        self.dev = dev
        self.noise = float(noise)
        self.rng = random.Random(seed)

    def move(self, heading_deg, distance_mm):
        """Turn to ``heading_deg`` (the current scan's frame), then drive ``distance_mm``."""
        (x, y, h), _ = self.dev.pose()
        s = self.noise
        facing = h + turn_for(heading_deg) + self.rng.gauss(0.0, self.TURN_SIGMA_DEG * s)
        d = max(0.0, distance_mm * (1.0 + self.rng.gauss(0.0, self.DISTANCE_SIGMA_FRAC * s)))
        drift = math.radians(self.rng.gauss(0.0, self.DRIFT_SIGMA_DEG_PER_M * s * d / 1000.0))
        # an arc of length d turning by `drift`: its chord leaves at half the drift, 2 R sin(δ/2) long
        chord = d if abs(drift) < 1e-9 else d * math.sin(drift / 2.0) / (drift / 2.0)
        a = math.radians(facing) + drift / 2.0
        want = (x + chord * math.cos(a), y + chord * math.sin(a))
        end_heading = (facing + math.degrees(drift)) % 360.0
        (nx, ny, _), bumped = self.dev.pose(set_to=(want[0], want[1], end_heading), move=True)
        return Moved(moved_mm=math.dist((x, y), (nx, ny)), bumped=bumped)


class _Number(float):
    """A number for a drive template: ``{distance_mm}`` prints with ``digits`` decimals,
    ``{distance_mm:.2f}`` (any float format spec) as asked."""

    def __new__(cls, value, digits):
        self = super().__new__(cls, value)
        self.digits = digits
        return self

    def __format__(self, spec):
        return format(float(self), spec or ".%df" % self.digits)


#: The fields a drive template may use, and their decimals when no format spec is given.
DRIVE_FIELDS = {"heading_deg": 1, "turn_deg": 1, "distance_mm": 0}


def check_drive_template(template):
    """Refuse (BadInput) a drive template that could not run: unknown fields, a lone brace, a bad
    format spec, an unbalanced quote, no program, or a program that is not found. → its argv for a
    sample move (checked, not run)."""
    where = "--drive %r" % (template,)
    try:
        names = [f for _, f, _, _ in string.Formatter().parse(template) if f is not None]
    except ValueError as exc:
        raise BadInput("%s: %s (write a literal brace as {{ or }})" % (where, exc)) from None
    unknown = sorted({n for n in names if n not in DRIVE_FIELDS})
    if unknown:
        raise BadInput("%s: unknown field(s) %s; use {heading_deg}, {turn_deg}, {distance_mm}"
                       % (where, ", ".join("{%s}" % n for n in unknown)))
    if "distance_mm" not in names or not ({"heading_deg", "turn_deg"} & set(names)):
        raise BadInput("%s: must contain {distance_mm} and {turn_deg} (a robot that turns in "
                       "place) or {heading_deg} (a holonomic one)" % where)
    argv = drive_argv(template, 90.0, 668.0, where)
    if not argv:
        raise BadInput("%s: no program to run" % where)
    if shutil.which(argv[0]) is None:
        raise BadInput("%s: program %r not found (or not executable)" % (where, argv[0]))
    return argv


def drive_argv(template, heading_deg, distance_mm, where="--drive"):
    """The drive command for one move, split like a shell line (no shell runs it)."""
    values = {"heading_deg": _Number(float(heading_deg) % 360.0, 1),
              "turn_deg": _Number(turn_for(heading_deg), 1),
              "distance_mm": _Number(distance_mm, 0)}
    try:
        cmd = template.format(**values)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError) as exc:
        raise BadInput("%s: %s" % (where, exc)) from None
    try:
        return shlex.split(cmd)
    except ValueError as exc:
        raise BadInput("%s: %s" % (where, exc)) from None


class CommandMover:
    """Runs a drive command for each move, with ``{turn_deg}``, ``{heading_deg}`` and
    ``{distance_mm}`` filled in (see the module docstring); checked when constructed."""

    def __init__(self, template, say, timeout_s=DRIVE_TIMEOUT_S):
        check_drive_template(template)
        self.template = template
        # a template without {turn_deg} drives a holonomic base, which does not turn
        self.turns = any(f == "turn_deg" for _, f, _, _ in string.Formatter().parse(template))
        self.say = say
        self.timeout_s = float(timeout_s)

    def move(self, heading_deg, distance_mm):
        argv = drive_argv(self.template, heading_deg, distance_mm)
        self.say("drive: %s" % shlex.join(argv))
        try:
            proc = subprocess.run(argv, capture_output=True, text=True, timeout=self.timeout_s,
                                  stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            raise DriveError("drive command did not finish within %g s (--drive-timeout); it was "
                             "stopped: %s" % (self.timeout_s, shlex.join(argv))) from None
        except OSError as exc:
            raise DriveError("drive command could not run: %s" % exc) from None
        if proc.returncode != 0:
            raise DriveError("drive command failed (exit %d): %s"
                             % (proc.returncode, (proc.stderr or proc.stdout).strip()[-200:]))
        return Moved(moved_mm=distance_mm)


class PromptMover:
    """No drive command on a real robot: print the move and wait for a person to make it."""

    turns = True

    def __init__(self, say):
        self.say = say

    def move(self, heading_deg, distance_mm):
        t = turn_for(heading_deg)
        self.say("turn the robot %.0f deg %s, then drive it %.0f mm forward; press Enter"
                 % (abs(t), "left" if t >= 0 else "right", distance_mm))
        if not sys.stdin.isatty():
            raise BadInput("no --drive command and no terminal to ask: cannot move a real robot")
        sys.stdin.readline()
        return Moved(moved_mm=distance_mm)


def arrival_pairs(n_target):
    """The matched pairs arrival needs at a place recorded with ``n_target`` features:
    ARRIVE_MIN_PAIRS, or for a place with few features ARRIVE_MIN_SHARE of them (at least
    ARRIVE_MIN_PAIRS_FEW)."""
    if not n_target:
        return ARRIVE_MIN_PAIRS
    return min(ARRIVE_MIN_PAIRS, max(ARRIVE_MIN_PAIRS_FEW, math.ceil(ARRIVE_MIN_SHARE * n_target)))


#: A features' answer (not one the echoes fixed) of at most FAR_FEW_PAIRS pairs that puts the
#: place FAR_MM or more away is doubtful where the sonar's echoes, laid from its pose, lay less than
#: FAR_MIN_LAID of them (the rotation's ``echo_laid_at_answer``, which the method measures where
#: its own near check asks anything: 55 % less 35 % a metre, 12 % at 1.2 m, nothing from about
#: 1.6 m on, where the floor then says nothing either): not driven on, not even a weak step
#: (``far_unlaid``). In the captures of go's trials (``tools/go_misses.py capture``: seeds
#: 81-191 and 201-231, 16 sets of 60 starts; every scan solved again with the method of main at
#: 3b497fa) 29 such answers claimed 1.0-2.0 m: the 27 within 50 mm of the truth laid 0.24 or more,
#: the 2 wrong ones 0.15 (6 pairs, 1217 mm, 1436 mm off: a turn about 103° off that go drove
#: 1127 mm on, seed 191 with world seed 296100) and 0.17 (3 pairs, 1245 mm, 324 mm off).
FAR_FEW_PAIRS = 8
FAR_MM = 1000.0
FAR_MIN_LAID = 0.2


def far_unlaid(sol):
    """Why the features' answer ``sol`` is doubtful for the echoes it leaves unlaid (FAR_MIN_LAID:
    few pairs, far, the echoes laid from its pose few), or None when that does not hold."""
    if not sol.answerable or sol.l_mm is None or sol.l_mm < FAR_MM or echo_fixed(sol):
        return None
    used = sol.uncertainty.get("pairs_used") or 0
    rot = getattr(sol, "rotation", None)
    share = None if rot is None else rot.evidence.get("echo_laid_at_answer")
    if used > FAR_FEW_PAIRS or share is None or share >= FAR_MIN_LAID:
        return None
    return ("the sonar's echoes lie only %.0f %% where the %d matched pair(s) put the robot, %.0f mm "
            "from the place (so far on so few pairs %.0f %% are asked)" % (
                100 * share, used, sol.l_mm, 100 * FAR_MIN_LAID))


def supports(sol, arriving=False, confirmed=False):
    """``(True, None)`` when the solution's match supports moving on its answer (or, ``arriving``,
    ending the loop on it), else ``(False, why)``. An answer the echoes carry (``echo_carried``)
    is asked no pair count and no pairs' agreement; its σ limits hold as for any answer.
    ``confirmed``: the answer agrees with where the last move must have taken the robot
    (``Guess.agrees``), so arrival asks the pairs a move does (MIN_PAIRS_USED) rather than
    ``arrival_pairs`` and a distance σ of at most ARRIVE_CONFIRMED_MAX_L_SIGMA_MM; a move a σ
    of at most that or half the distance; the echoes carry it on ECHO_CONFIRMED_MIN_PAIRS feature
    pairs (``echo_carried``); the agreement limit holds as ever. A far features' answer of few
    pairs whose pose the echoes do not lay is not supported (``far_unlaid``), nor, unless
    ``confirmed``, one whose pose the echoes fixed laying another about as well (``echoes_tied``)."""
    unlaid = far_unlaid(sol)
    if unlaid is not None:
        return False, unlaid
    unc = sol.uncertainty
    echoes = echo_carried(sol, confirmed, arriving)
    used = unc.get("pairs_used") or 0
    need = (MIN_PAIRS_USED if confirmed or not arriving
            else arrival_pairs(sol.n_target))
    if used < need and not echoes:
        return False, "only %d matched pair(s) carry the answer (%s needs %d)" % (
            used, "arrival" if arriving else "a move", need)
    close = None if confirmed else echoes_tied(sol)
    if close is not None:
        return False, close
    sigma = unc.get("l_sigma_mm")
    limit = ((ARRIVE_CONFIRMED_MAX_L_SIGMA_MM if confirmed else ARRIVE_MAX_L_SIGMA_MM) if arriving
             else MAX_SIGMA_FRACTION * sol.l_mm)
    if confirmed and not arriving:
        # near the place half the distance is less than a confirmed arrival's σ may be
        limit = max(limit, ARRIVE_CONFIRMED_MAX_L_SIGMA_MM)
    if sigma is None or not math.isfinite(sigma) or sigma > limit:
        return False, "the %s leave a large residual (distance uncertainty %s mm, at most " \
                      "%.0f mm)" % ("echoes" if echoes else "pairs",
                                    "?" if sigma is None else "%.0f" % sigma, limit)
    agreement = unc.get("agreement") or 0.0
    if arriving and agreement < ARRIVE_MIN_AGREEMENT and not echoes:
        return False, "the matched pairs disagree (agreement %.2f, arrival needs %.2f)" % (
            agreement, ARRIVE_MIN_AGREEMENT)
    return True, None


def echo_lead(sol):
    """How far the pose the echoes fixed for ``sol`` leads the next distinct one they lay: the
    rotation's ``echo_inliers`` less ``echo_alternative_inliers`` (shares of the echoes; none
    fitted: 0); None where the estimate gave no share (no echoes' pose, or two scans' pose)."""
    evidence = getattr(getattr(sol, "rotation", None), "evidence", None) or {}
    laid = evidence.get("echo_inliers")
    if not echo_fixed(sol) or laid is None:
        return None
    return float(laid) - float(evidence.get("echo_alternative_inliers") or 0.0)


def echoes_tied(sol):
    """Why an answer whose pose the echoes fixed is not driven on when they lay another pose about
    as well — a lead under LAST_MIN_LEAD of the echoes (``echo_lead``), the last chance's own bar
    —, or None. In go's trials (``tools/go_misses.py capture --trials 4 --generated 10 --seed 501``,
    the shipped default-all world, 1.98 m out) such an answer of 4 feature pairs at a place of
    28 features said 1343 mm, 1768 mm off with a σ_v of 68 mm: its echoes' pose laid 0.378 of the
    echoes, another 0.346, and its features' edges no more than chance; the loop drove 1331 mm on
    it. Of the other 168 answers driven on in the captures of seed 501 (the shipped worlds) and
    of seeds 521 and 531 (world seeds 296210, 296220) whose pose the echoes fixed, none led by
    less than 0.069 (one two scans confirmed; the others 0.12 or more)."""
    lead = echo_lead(sol)
    if lead is None or lead >= LAST_MIN_LEAD:
        return None
    evidence = sol.rotation.evidence
    return ("the sonar's echoes lay another pose about as well as the answer's (%.0f %% and "
            "%.0f %% of them; a lead of %.0f %% is asked)" % (
                100 * evidence["echo_inliers"], 100 * (evidence.get("echo_alternative_inliers") or 0.0),
                100 * LAST_MIN_LEAD))


def echo_fixed(sol):
    """True when the sonar's echoes, registered point by point, fixed the answer's pose
    (``method.echofit``: where the features fix no rotation or too few pairs): its l, α and σ are
    the echoes'."""
    rot = getattr(sol, "rotation", None)
    return rot is not None and getattr(rot, "echo", None) is not None


def read_alike(sol):
    """True when the method's near check let an echoes' pose near the place stand on few feature
    pairs for its light: the rotation's ``echo_near_light`` (the two line sensors' agreement
    there, ``rotation._near_pairs``) at least the method's ``echo_near_light``. False where the
    check did not run (farther out, three pairs or more, another kind of pose, or a solve with a
    prior φ)."""
    evidence = getattr(getattr(sol, "rotation", None), "evidence", None) or {}
    light = evidence.get("echo_near_light")
    return light is not None and light >= DEFAULT_CONFIG.echo_near_light


def alike_arrival(target_scan, current, sol):
    """True when ``sol``, an echoes' answer (``echo_fixed``) at a place with few features (fewer
    than 16, as ``echo_carried``), may arrive on no feature pair where dead reckoning agrees: its
    distance σ at most ARRIVE_CONFIRMED_MAX_L_SIGMA_MM and the two line sensors reading the place
    alike at its pose (``rotation.light_at``) to at least ARRIVE_ALIKE_LIGHT. The solve with a
    prior φ is not asked (its pose is dead reckoning's, not the scans')."""
    rot = getattr(sol, "rotation", None)
    if (not sol.answerable or not echo_fixed(sol) or rot.translation_mm is None
            or weak_pairs(sol.n_target) >= MIN_PAIRS_USED):
        return False
    s_l = sol.uncertainty.get("l_sigma_mm")
    if s_l is None or not math.isfinite(s_l) or s_l > ARRIVE_CONFIRMED_MAX_L_SIGMA_MM:
        return False
    light = rotation_mod.light_at(target_scan, current, rot.phi_deg, rot.translation_mm,
                                  DEFAULT_CONFIG)
    return light is not None and light >= ARRIVE_ALIKE_LIGHT


def echo_carried(sol, confirmed=False, arriving=False):
    """True when the echoes carry the answer (``supports`` asks no pair count of it): they fixed
    its pose (``echo_fixed``), at least ECHO_MIN_PAIRS feature pairs agree with it (``confirmed``
    by dead reckoning: ECHO_CONFIRMED_MIN_PAIRS, ECHO_CONFIRMED_ARRIVE_MIN_PAIRS ``arriving``
    unless the line sensors read the place alike, ``read_alike``),
    and the place has few features (fewer than 16: ``weak_pairs`` below MIN_PAIRS_USED)."""
    need = ((ECHO_CONFIRMED_ARRIVE_MIN_PAIRS if arriving and not read_alike(sol)
             else ECHO_CONFIRMED_MIN_PAIRS) if confirmed else ECHO_MIN_PAIRS)
    if not echo_fixed(sol) or (sol.uncertainty.get("pairs_used") or 0) < need:
        return False
    return weak_pairs(sol.n_target) < MIN_PAIRS_USED


def weak_pairs(n_target):
    """The pairs a weak answer needs at a place recorded with ``n_target`` features: WEAK_MIN_PAIRS,
    and WEAK_MIN_SHARE of the place's features (MIN_PAIRS_USED, i.e. no weak answer, when the
    place's size is unknown)."""
    if not n_target:
        return MIN_PAIRS_USED
    return max(WEAK_MIN_PAIRS, math.ceil(WEAK_MIN_SHARE * n_target))


def weak_step(sol):
    """The step a weak answer is driven on (mm; see WEAK_MIN_PAIRS), or None when ``sol`` is not
    one: answered with a direction, carried by fewer than MIN_PAIRS_USED pairs but at least
    ``weak_pairs`` of the place, a rotation σ of at most WEAK_MAX_PHI_SIGMA_DEG, and a distance σ
    of at most MAX_SIGMA_FRACTION of the distance.
    The step is l − σ_v, at least l / 2 and at least NEAR_MM, at most WEAK_STEP_MAX_MM (σ_v =
    √(σ_l² + (l·σ_α)²), the answer's position σ); within NEAR_MM of the place the whole of l
    (halving the way there would cost a scan for each halving). Not where the echoes do not lay
    its pose (``far_unlaid``)."""
    if (not sol.answerable or sol.l_mm is None or sol.home_heading_deg is None or echo_fixed(sol)
            or far_unlaid(sol) is not None):
        return None
    unc = sol.uncertainty
    used = unc.get("pairs_used") or 0
    s_l = unc.get("l_sigma_mm")
    if not weak_pairs(sol.n_target) <= used < MIN_PAIRS_USED or s_l is None or not math.isfinite(s_l):
        return None
    s_phi = getattr(sol.rotation, "sigma_deg", None)
    if s_phi is None or s_phi > WEAK_MAX_PHI_SIGMA_DEG:
        return None
    l_mm = float(sol.l_mm)
    if s_l > MAX_SIGMA_FRACTION * l_mm:
        return None
    s_a = unc.get("alpha_sigma_deg")
    across = l_mm * math.radians(s_a) if s_a is not None and math.isfinite(s_a) else 0.0
    sigma_v = math.hypot(s_l, across)
    return min(WEAK_STEP_MAX_MM, max(0.5 * l_mm, l_mm - sigma_v, min(l_mm, NEAR_MM)))


def sonar_clear_mm(scan, heading_deg, window_deg):
    """The nearest sonar echo of ``scan`` within ``window_deg`` of ``heading_deg`` (its frame), mm;
    0 when that window has no echo (nothing said) or the scan has no range profile."""
    ranges = scan.ranges_mm
    if not ranges:
        return 0.0
    n = len(ranges)
    step = 360.0 / n
    k0 = int(round((heading_deg % 360.0) / step))
    half = max(0, int(round(window_deg / step)))
    echoes = [r for r in (ranges[(k0 + d) % n] for d in range(-half, half + 1)) if r and r > 0]
    return float(min(echoes)) if echoes else 0.0


def free_range_mm(scan, bearings_deg):
    """How far the sonar shows the room free along each of ``bearings_deg`` (the scan's frame):
    a reading r at θ is the nearest surface anywhere in θ ± half the sonar's cone
    (``fz_r_cone_deg``), so every point of that cone nearer than r is free, and a bearing is free
    out to the farthest reading whose cone holds it (the surface that stops it lies there or beyond:
    several readings' cones overlap each bearing, each clears its own part). A bearing that no
    reading with an echo holds is free without end (``math.inf``: nothing said, as a window with
    no echo); one at the sonar's maximum is free to it. An array like ``bearings_deg``; None when
    the scan has no range profile."""
    if not scan.ranges_mm:
        return None
    r = np.asarray(scan.ranges_mm, float)
    theta = np.arange(len(r)) * scan.range_step_deg
    has = r > 0
    b = np.asarray(bearings_deg, float)
    inside = np.abs((b[:, None] - theta[None, has] + 180.0) % 360.0 - 180.0) <= SONAR_HALF_CONE_DEG
    far = np.where(inside, r[None, has], -np.inf).max(axis=1)
    return np.where(np.isfinite(far), far, np.inf)


#: The bearings (degrees, [0, 360)) ``blocked_mm`` looks along: every BLOCKED_BEARING_STEP_DEG,
#: offset by half a step from the readings' whole degrees (no bearing on a cone's edge).
BLOCKED_BEARING_STEP_DEG = 0.5
_BEARINGS = np.arange(0.25, 360.0, BLOCKED_BEARING_STEP_DEG)


def blocked_mm(scan, heading_deg, distance_mm):
    """How far along ``heading_deg`` (the scan's frame) the robot's corridor — within
    ROBOT_RADIUS_MM + CORRIDOR_MARGIN_MM + a·tan(CORRIDOR_SPREAD_DEG) of the path a distance a
    along it, up to ``distance_mm`` + ROBOT_RADIUS_MM — meets the first place the sonar does not
    show free (``free_range_mm``: where a surface may stand), mm; None when the whole corridor is
    free."""
    free = free_range_mm(scan, _BEARINGS)
    if free is None:
        return None
    ok = np.isfinite(free)
    d = np.radians((_BEARINGS[ok] - heading_deg + 180.0) % 360.0 - 180.0)
    along, across = free[ok] * np.cos(d), free[ok] * np.sin(d)
    hit = ((along > 0.0) & (along < distance_mm + ROBOT_RADIUS_MM)
           & (np.abs(across) < ROBOT_RADIUS_MM + CORRIDOR_MARGIN_MM
              + along * math.tan(math.radians(CORRIDOR_SPREAD_DEG))))
    return float(along[hit].min()) if hit.any() else None


def _touching(heading_deg, touching_deg):
    """True when a move towards ``heading_deg`` would press into what the robot touches, towards
    ``touching_deg`` (None: nothing): within BLOCKED_AHEAD_DEG of it."""
    return touching_deg is not None and abs(wrap180(heading_deg - touching_deg)) < BLOCKED_AHEAD_DEG


#: Where a robot that bumped touches what stopped it: anywhere within BLOCKED_AHEAD_DEG of the way
#: it drove (a box's corner grazed at the side stops it as a wall ahead does). Where the sonar
#: shows an echo within CONTACT_MM (the robot's radius and CORRIDOR_MARGIN_MM) in that half, the
#: contact is at the nearest one's bearing; else (nothing the sonar sees: a walker's way, a thin
#: edge) ahead (``contact_heading``). In go's trial captures (seeds 221, 261, 271, 281, 291 and
#: 301; main at 3b497fa-500ef82) the scans after 11 bumps: where the nearest echo lay at 91-96 mm (5) its bearing was
#: within 1-8° of the contact's true direction (the one that brings the robot nearest the
#: obstacle), 27-88° off ahead; where it lay at 127 mm or more (6) the contact was not what the
#: sonar showed (a walker's way, or a corner in no echo's cone). A move 27° from a contact at 88°,
#: chosen as if it were ahead, went nowhere (seed 281, sparse-furniture).
CONTACT_MM = ROBOT_RADIUS_MM + CORRIDOR_MARGIN_MM


def contact_heading(scan, ahead_deg):
    """Where the robot touches what it just bumped into (the scan's frame, degrees): the bearing of
    the sonar's nearest echo when it lies within CONTACT_MM and within BLOCKED_AHEAD_DEG of
    ``ahead_deg`` (the way it drove), else ``ahead_deg``."""
    if not scan.ranges_mm:
        return float(ahead_deg) % 360.0
    r = np.asarray(scan.ranges_mm, float)
    theta = np.arange(len(r)) * scan.range_step_deg
    near = (r > 0) & (r <= CONTACT_MM) & (np.abs((theta - ahead_deg + 180.0) % 360.0 - 180.0)
                                          < BLOCKED_AHEAD_DEG)
    if not near.any():
        return float(ahead_deg) % 360.0
    k = np.flatnonzero(near)[np.argmin(r[near])]
    return float(theta[k]) % 360.0


def explore_heading(scan, distance_mm=EXPLORE_MM, prefer_deg=None, avoid_deg=None, among=None,
                    touching_deg=None):
    """Where a short exploratory move from the place of ``scan`` can go: ``(heading_deg,
    distance_mm)`` in the scan's frame, or None when the sonar shows no direction free.

    A direction is free for ``distance_mm`` when every echo within EXPLORE_WINDOW_DEG of it is
    farther than ``distance_mm`` + EXPLORE_CLEAR_MM (a window with no echo says nothing: not taken).
    ``prefer_deg`` (a doubtful answer's home direction) is taken when free; else the freest of
    ``among`` (default every 5°), none within EXPLORE_AVOID_DEG of ``avoid_deg``. When no direction
    is free that far, the freest one and what it leaves room for, if that is at least a third of
    the move. Nothing within BLOCKED_AHEAD_DEG of ``touching_deg`` (where the robot just bumped
    into something; None: nowhere) is taken.
    """
    if not scan.ranges_mm:
        return None
    need = distance_mm + EXPLORE_CLEAR_MM
    if (prefer_deg is not None and not _touching(prefer_deg, touching_deg)
            and sonar_clear_mm(scan, prefer_deg, EXPLORE_WINDOW_DEG) >= need):
        return float(prefer_deg) % 360.0, float(distance_mm)
    cands = [(theta % 360.0, sonar_clear_mm(scan, theta, EXPLORE_WINDOW_DEG))
             for theta in (among if among is not None else [5.0 * k for k in range(72)])
             if (avoid_deg is None or abs(wrap180(theta - avoid_deg)) >= EXPLORE_AVOID_DEG)
             and not _touching(theta, touching_deg)]
    if not cands:
        return None
    top = max(c for _, c in cands)
    # of the directions as free as the freest, the middle of the longest run of them (the middle
    # of an opening, not its edge)
    runs, run = [], []
    for theta, c in cands + cands[:1]:
        if c == top and (not run or abs(wrap180(theta - run[-1])) <= 5.0 + 1e-9):
            run.append(theta)
        else:
            if run:
                runs.append(run)
            run = [theta] if c == top else []
    if run:
        runs.append(run)
    longest = max(runs, key=len)
    best = (longest[len(longest) // 2], top)
    if best[1] <= EXPLORE_CLEAR_MM:
        return None
    room = min(float(distance_mm), best[1] - EXPLORE_CLEAR_MM)
    if room < distance_mm / 3.0:
        return None
    return best[0], room


def shorter_way(scan, heading_deg, distance_mm, touching_deg=None):
    """A move towards ``heading_deg`` (the last chance's way home, ``Guess.last_chance``) as far
    as the sonar shows that way free, at most ``distance_mm``: ``(heading_deg, mm)``, the nearest
    echo within EXPLORE_WINDOW_DEG less EXPLORE_CLEAR_MM (``explore_heading``'s own test of a free
    way); None when that is less than EXPLORE_MIN_MM (or the whole move, when that is less), or
    the way presses into what the robot touches (``_touching``): not elsewhere instead."""
    if _touching(heading_deg, touching_deg):
        return None
    room = sonar_clear_mm(scan, heading_deg, EXPLORE_WINDOW_DEG) - EXPLORE_CLEAR_MM
    if room < min(float(distance_mm), EXPLORE_MIN_MM):
        return None
    return float(heading_deg) % 360.0, float(min(float(distance_mm), room))


def detour_heading(scan, home_deg, distance_mm, side=0, touching_deg=None, max_deg=DETOUR_MAX_DEG):
    """Around an obstacle in the way home: ``(heading_deg, distance_mm)``, the direction nearest
    ``home_deg`` (DETOUR_STEP_DEG apart, at most ``max_deg`` off; on ``side`` only, +1 left
    and −1 right, when not 0) whose corridor is free for ``distance_mm`` (``blocked_mm``) and whose
    sonar window shows the room an exploratory move needs (``explore_heading``), not within
    BLOCKED_AHEAD_DEG of ``touching_deg`` (what the robot just bumped into); None when none is."""
    tried = set()
    for k in range(1, int(max_deg // DETOUR_STEP_DEG) + 1):
        for sign in ((side,) if side else (1, -1)):
            heading = (home_deg + sign * k * DETOUR_STEP_DEG) % 360.0
            if round(heading, 6) in tried:
                continue  # 180° off, reached from both sides
            tried.add(round(heading, 6))
            if not _touching(heading, touching_deg) and blocked_mm(scan, heading, distance_mm) is None:
                way = explore_heading(scan, distance_mm, among=[heading])
                if way is not None and way[1] >= distance_mm:
                    return way
    return None


def reach_mm(wall_mm):
    """How far the robot may drive towards an obstacle ``wall_mm`` ahead: up to BLOCKED_MARGIN_MM
    short of it, measured from the robot's front (ROBOT_RADIUS_MM)."""
    return wall_mm - ROBOT_RADIUS_MM - BLOCKED_MARGIN_MM


def way_around(scan, home_deg, distance_mm, wall_mm, explore_mm, side=0, touching_deg=None):
    """The move round what blocks the way home ``wall_mm`` ahead of a drive of ``distance_mm``:
    the way nearest home whose corridor is free (``detour_heading``; on ``side``, the side taken
    before, once one is), far enough to pass the obstacle when the way there is free, else an
    exploratory move's length; where none near home is free, the way all round
    (``wide_detour``) — but only where the loop would otherwise stop, the obstacle within a
    tenth of the drive (``reach_mm`` at most BLOCKED_STOP_SHARE of it): farther off, driving up
    to it and scanning again keeps the explorations (in go's final trials on 2026-12-24 a run whose way home stood
    blocked part of the way there spent both on turns of −128° and −164° all round, and
    stopped blocked where driving up to it had got home). → (heading, mm) or None."""
    past = min(distance_mm, max(explore_mm, wall_mm + ROBOT_RADIUS_MM + BLOCKED_MARGIN_MM))
    way = (detour_heading(scan, home_deg, past, side, touching_deg)
           or detour_heading(scan, home_deg, explore_mm, side, touching_deg))
    if way is None and reach_mm(wall_mm) <= BLOCKED_STOP_SHARE * distance_mm:
        way = wide_detour(scan, home_deg, explore_mm, touching_deg)
    return way


def wide_detour(scan, home_deg, explore_mm, touching_deg=None):
    """The way around an obstacle in the way home when ``detour_heading`` finds none within
    DETOUR_MAX_DEG of home: the nearest free one all round (WIDE_DETOUR_MAX_DEG) for
    ``explore_mm``, else for EXPLORE_MIN_MM (or ``explore_mm`` when that is less), none within
    BLOCKED_AHEAD_DEG of ``touching_deg``; None when neither is free."""
    for distance in (float(explore_mm), float(min(explore_mm, EXPLORE_MIN_MM))):
        way = detour_heading(scan, home_deg, distance, 0, touching_deg, WIDE_DETOUR_MAX_DEG)
        if way is not None:
            return way
    return None


#: A supported answer whose way home is blocked is driven round what blocks it in one step, two
#: legs (``round_legs``): the first towards a way DETOUR_STEP_DEG apart, at most DETOUR_MAX_DEG off
#: home, ROUND_LEG_STEP_MM to ROUND_LEG_MAX_MM long, its corridor free (``blocked_mm``); the second
#: from there to where the answer says home is, its corridor clear of every place the sonar does
#: not show free from here up to ROUND_SHADOW_MM beyond (``clear_of``: what stops a reading is a
#: surface there, and a box or person behind it as deep as the largest box's diagonal; beyond,
#: what the sonar does not see is taken as free, as a bearing with no echo is by ``blocked_mm``)
#: — the pair of the shortest way. The next scan is checked against the answer moved by both legs
#: (dead reckoning), and arrival still needs a scan of its own; a bump on either leg stops the
#: step there. The exploratory moves are kept for doubtful scans. Where no pair is clear the loop
#: drives up to the obstacle or makes an exploratory move round it, as before. In go's final
#: trials of 2026-12-25 (seeds 1601-1651 with world seeds 297520-297570, main 76107f8) 5 of the
#: 25 misses stopped blocked, two with answers of 12 and 6 pairs on their first scan whose way
#: round was an exploratory move 60° and 92° off home, one whose third scan (8 pairs) drove up to
#: a box and whose fourth stopped at it. With it, on development sets (``tools/go_misses.py capture
#: --trials 4 --generated 10``, seeds 1701 and 1711 with world seeds 297200 and 297210, main
#: 76107f8, the two loops in turn) 112 of 120 home against 109 (three runs the loop before left
#: at an obstacle), and on seeds 1641 and 1651 (world seeds 297560 and 297570) 117 of 120 as
#: before; 15 such steps, 6 of them bumping (all in seed 1711's default-all and
#: sparse-297219-people, next to walking people); no false arrival, no step on a confident wrong
#: answer.
#: A step round that bumps (into what the sonar did not show: a walking person's way, which the
#: virtual board blocks whole, or a contact where it is not) tells the loop the sonar's view of
#: the way is wrong there: after ROUND_MAX_BUMPS such steps in a run the loop goes by the rules
#: before (up to the obstacle, an exploratory move round it, or a stop). In go's trials the step
#: right after a bump often bumped at once (the first leg 0 mm) and the next went round
#: (development seed 1711, world seed 297210: sparse-297219-people #60; the final check's seed
#: 1821, evaluation-297700-people #21); without a bound one run (seed 1821's #22) tried 7 steps
#: round from one spot, each bumping at once, until the step limit.
ROUND_LEG_STEP_MM = 100.0
ROUND_LEG_MAX_MM = 1500.0
ROUND_SHADOW_MM = 900.0
ROUND_MAX_BUMPS = 2


def clear_of(scan, points_mm, free=None):
    """Which of ``points_mm`` ((n, 2), the scan's frame, mm from the robot) lie clear of where a
    surface may stand: nearer than ``free_range_mm`` along their bearing (``_BEARINGS``' grid; a
    bearing no reading holds is free, as in ``blocked_mm``), or more than ROUND_SHADOW_MM beyond
    it. A bool array; all False without a range profile."""
    pts = np.asarray(points_mm, float).reshape(-1, 2)
    if free is None:
        free = free_range_mm(scan, _BEARINGS)
    if free is None:
        return np.zeros(len(pts), bool)
    b = np.degrees(np.arctan2(pts[:, 1], pts[:, 0])) % 360.0
    k = np.minimum((b / BLOCKED_BEARING_STEP_DEG).astype(int), len(_BEARINGS) - 1)
    r = np.hypot(pts[:, 0], pts[:, 1])
    return (r < free[k]) | (r > free[k] + ROUND_SHADOW_MM)


def leg_free(scan, start_mm, end_mm, before_mm=0.0, free=None):
    """True when the corridor of a drive from ``start_mm`` to ``end_mm`` (the scan's frame, mm from
    the robot) lies clear of where a surface may stand (``clear_of``): ROBOT_RADIUS_MM +
    CORRIDOR_MARGIN_MM + a·tan(CORRIDOR_SPREAD_DEG) each side of the path, a the distance driven
    by then (``before_mm`` before this leg), up to ROBOT_RADIUS_MM past its end; sampled every
    CORRIDOR_SAMPLE_MM along and across."""
    p0, p1 = np.asarray(start_mm, float), np.asarray(end_mm, float)
    length = float(np.hypot(*(p1 - p0)))
    if length <= 0.0:
        return True
    u = (p1 - p0) / length
    n = np.array([-u[1], u[0]])
    t = np.arange(0.0, length + ROBOT_RADIUS_MM + 1e-9, CORRIDOR_SAMPLE_MM)
    half = (ROBOT_RADIUS_MM + CORRIDOR_MARGIN_MM
            + (before_mm + t) * math.tan(math.radians(CORRIDOR_SPREAD_DEG)))
    s = np.linspace(-1.0, 1.0, 2 * int(math.ceil(half.max() / CORRIDOR_SAMPLE_MM)) + 1)
    pts = (p0[None, None, :] + t[:, None, None] * u[None, None, :]
           + (half[:, None] * s[None, :])[:, :, None] * n[None, None, :])
    return bool(clear_of(scan, pts.reshape(-1, 2), free).all())


#: How far apart ``leg_free`` samples a corridor (mm).
CORRIDOR_SAMPLE_MM = 20.0


def round_legs(scan, home_deg, distance_mm, touching_deg=None):
    """The shortest way round what blocks the drive home (``home_deg``, ``distance_mm``; the
    scan's frame) in two legs, each free (ROUND_LEG_STEP_MM and the note before it):
    ``((heading_deg, mm), (heading_deg, mm))``, both headings in the scan's frame; None when no
    pair is free. No first leg presses into what the robot touches (``touching_deg``)."""
    free = free_range_mm(scan, _BEARINGS)
    if free is None:
        return None
    home = np.array(polar_to_xy(float(distance_mm), float(home_deg)))
    best = None
    for k in range(1, int(DETOUR_MAX_DEG // DETOUR_STEP_DEG) + 1):
        for sign in (1, -1):
            heading = (home_deg + sign * k * DETOUR_STEP_DEG) % 360.0
            if _touching(heading, touching_deg):
                continue
            for d1 in np.arange(ROUND_LEG_STEP_MM, ROUND_LEG_MAX_MM + 1e-9, ROUND_LEG_STEP_MM):
                if blocked_mm(scan, heading, d1) is not None:
                    break  # farther along this way is no freer
                via = np.array(polar_to_xy(float(d1), heading))
                d2 = float(np.hypot(*(home - via)))
                total = float(d1) + d2
                if best is not None and total >= best[0]:
                    continue
                if leg_free(scan, via, home, float(d1), free):
                    second = math.degrees(math.atan2(*(home - via)[::-1])) % 360.0
                    best = (total, (heading, float(d1)), (second, d2))
    return None if best is None else best[1:]


def way_blocked_mm(scan, heading_deg, distance_mm, touching_deg=None):
    """How far along ``heading_deg`` the way is blocked (``blocked_mm``; None: free), and 0 when
    that way presses into what the robot just bumped into (``touching_deg``, ``_touching``),
    whatever the sonar shows there: what stopped the robot may be nothing the sonar sees (a wall
    it shows farther along is not what stopped it)."""
    if _touching(heading_deg, touching_deg):
        return 0.0
    return blocked_mm(scan, heading_deg, distance_mm)


def likely_heading(target_scan, current, sol, mode):
    """For a scan that fixed no rotation: the direction home (the scan's frame, degrees) under the
    rotation that explains the scans best (the rotation's ``chosen_deg``), when the answer under
    it has a direction and at least LIKELY_MIN_PAIRS pairs; else None. Not an answer to drive on —
    a way to explore that leads home more often than others (the figures before
    EXPLORE_WINDOW_DEG)."""
    rot = sol.rotation
    phi = None if rot is None else rot.evidence.get("chosen_deg")
    if phi is None:
        return None
    s = solve(target_scan, current, mode=mode, details=False, rotation=rotation_mod.given(phi))
    if (not s.answerable or s.home_heading_deg is None
            or (s.uncertainty.get("pairs_used") or 0) < LIKELY_MIN_PAIRS):
        return None
    return s.home_heading_deg % 360.0


def middle_heading(scan):
    """The direction (the scan's frame, degrees) of the mean of the sonar's echo points
    (``ranges.echoes``: none at the sonar's maximum): towards the middle of the room the scanner
    sees. None without echoes or when the mean lies within ROBOT_RADIUS_MM of the robot (it is in
    the middle already)."""
    got = ranges.echoes(scan)
    if got is None or not len(got[1]):
        return None
    x, y = (float(v) for v in got[1].mean(axis=0))
    if math.hypot(x, y) < ROBOT_RADIUS_MM:
        return None
    return math.degrees(math.atan2(y, x)) % 360.0


def guess_heading(target_scan, current, sol, mode, order=GUESS_ORDER):
    """Where a scan with no answer, and nothing remembered to go by, explores: ``(heading,
    source)`` — home under the likeliest rotation (``likely_heading``), else the middle of the
    room the sonar shows (``middle_heading``), else home under the echoes' best pose
    (``echo_heading``); ``(None, TOWARDS_MIDDLE)`` when none gives a way (GUESS_ORDER; ``order``
    another order of them, or fewer: AFTER_MOVE_ORDER)."""
    for source in order:
        if source == TOWARDS_ROTATION:
            got = likely_heading(target_scan, current, sol, mode)
        elif source == TOWARDS_MIDDLE:
            got = middle_heading(current)
        else:
            got = echo_heading(target_scan, current, sol)
        if got is not None:
            return got, source
    return None, TOWARDS_MIDDLE


def echo_heading(target_scan, current, sol=None):
    """For a scan that fixed no pose: the direction home (the scan's frame, degrees) under the
    pose the echoes lay best (``rotation.echo_poses``' first: φ and C − T, so home lies along
    −(C − T), turned by −φ into the scan's frame); None without one. Not an answer to drive on
    (the method refused it): a way to explore. The poses are the ones the estimate of ``sol``
    (the scan's answer) fitted already, when it did (``Rotation.range_poses``), else fitted here
    (some 0.1-0.25 s for a scan of a sparse room). On go's trials' scans with no answer a floor
    on the share of the echoes laid gave no better way (0.3, 0.4 or 0.5: 30, 28, 27 of 66 within
    30° of the true way home against 31 with none)."""
    poses = getattr(getattr(sol, "rotation", None), "range_poses", None)
    if poses is None:
        poses = rotation_mod.echo_poses(target_scan, current)
    if not poses:
        return None
    d = poses[0].d_mm
    return (math.degrees(math.atan2(-float(d[1]), -float(d[0]))) - poses[0].phi_deg) % 360.0


#: Dead reckoning between scans. After a move the robot knows roughly where it went: the scanner
#: turned with the robot (``turn_for`` of the move's heading, when the mover turns), and it drove
#: ``moved_mm`` along the move's heading. So the answer it drove on, moved so (``Guess``),
#: predicts the next scan's rotation and homing vector. The next scan's rotation is also estimated
#: with the predicted one as a prior (``solve.estimate_rotation``'s ``prior``: one more basin, one
#: more equation in the fit), and an answer is taken only when its match supports it and it agrees
#: with the prediction (``Guess.agrees``). One that disagrees is doubtful — it, or the answer
#: driven on before, is wrong —: a short exploratory move and a new scan, which decides alone.
#: The errors of a move, 1σ (generous against the virtual robot's 1.5°, 1.5°/m and 3 %, for real
#: bases whose turns slip): the turn, the heading's drift per metre driven, the distance's share.
DR_TURN_SIGMA_DEG = 5.0
DR_DRIFT_SIGMA_DEG_PER_M = 4.0
DR_DISTANCE_SIGMA_FRAC = 0.06
#: An answer agrees with a prediction when their positions differ by at most DR_AGREE_SIGMAS in
#: their joint covariance (both answers' σ_l along and l·σ_α across, the move's errors, and
#: DR_FLOOR_MM each way for what no σ says), or by at most DR_AGREE_MIN_MM; and their rotations by
#: at most DR_AGREE_SIGMAS of the joint σ plus DR_PHI_FLOOR_DEG.
DR_AGREE_SIGMAS = 3.0
DR_AGREE_MIN_MM = 40.0
DR_FLOOR_MM = 20.0
DR_PHI_FLOOR_DEG = 3.0


@dataclass
class Guess:
    """Where the robot is, as an answer says (the target scan's frame): the rotation φ of the
    scanner against the target's and the position (x, y) of the robot from the place, with a
    covariance."""

    phi_deg: float
    phi_sigma_deg: float
    x_mm: float
    y_mm: float
    cov: tuple  # (xx, xy, yy), mm²
    travelled_mm: float = 0.0  # how far the robot drove since the answer that made it
    pairs: float = 0.0  # the feature pairs that carry the answer that made it (``pairs_used``)
    last: bool = False  # made by a tentative answer clear enough for the last chance (``last_step``)
    step: int = 0  # the loop's step whose answer made it (0: not known)

    @classmethod
    def of(cls, sol):
        """The guess a solved answer makes (None without an answer or its σ)."""
        if not sol.answerable or sol.rotation_deg is None or sol.l_mm is None:
            return None
        unc = sol.uncertainty
        s_l = unc.get("l_sigma_mm")
        s_a = unc.get("alpha_sigma_deg")
        if s_l is None or not math.isfinite(s_l):
            return None
        l_mm = float(sol.l_mm)
        alpha = sol.alpha_deg if sol.alpha_deg is not None else 0.0
        across = l_mm * math.radians(s_a) if s_a is not None and sol.alpha_deg is not None else s_l
        x, y = polar_to_xy(l_mm, alpha)
        return cls(float(sol.rotation_deg) % 360.0, float(sol.rotation.sigma_deg or 0.0), x, y,
                   _polar_cov(alpha, s_l, across), pairs=float(unc.get("pairs_used") or 0))

    def moved(self, heading_deg, moved_mm, turns=True):
        """The guess after a move towards ``heading_deg`` (the scan's frame) of ``moved_mm``."""
        way = math.radians(self.phi_deg + heading_deg)  # the move's direction, target's frame
        m = float(moved_mm)
        turn = turn_for(heading_deg) if turns else 0.0
        s_turn = math.hypot(DR_TURN_SIGMA_DEG if turns else 0.0, DR_DRIFT_SIGMA_DEG_PER_M * m / 1000.0)
        across = m * math.radians(math.hypot(s_turn, self.phi_sigma_deg))
        along = DR_DISTANCE_SIGMA_FRAC * m
        add = _polar_cov(math.degrees(way), along, across)
        return Guess((self.phi_deg + turn) % 360.0, math.hypot(self.phi_sigma_deg, s_turn),
                     self.x_mm + m * math.cos(way), self.y_mm + m * math.sin(way),
                     tuple(a + b for a, b in zip(self.cov, add)), self.travelled_mm + m,
                     self.pairs, self.last, self.step)

    def way(self):
        """Home as this guess says it lies: ``(heading_deg, distance_mm)`` in the current frame
        (the direction −(x, y) turned by −φ)."""
        return ((math.degrees(math.atan2(-self.y_mm, -self.x_mm)) - self.phi_deg) % 360.0,
                math.hypot(self.x_mm, self.y_mm))

    def home(self, explore_mm=EXPLORE_MM, guided=False):
        """An exploratory move towards home as this guess says it lies, for a scan with no answer:
        ``(heading_deg, distance_mm)`` in the current frame (the direction −(x, y) turned by −φ;
        as far as ``explore_distance`` goes towards a doubtful answer that says so, ``guided``
        included: the guess of an answer driven on is carried across the move and the next scan
        is checked against it, so within NEAR_EXPLORE_MM of the place it goes as far as it says,
        not past the place)."""
        heading, l_mm = self.way()
        far = _towards_mm(l_mm, explore_mm)
        return heading, float(min(far, l_mm)) if guided else far

    def last_chance(self, explore_mm=EXPLORE_MM):
        """The last chance's step towards home as this remembered guess says it lies (``last_step``'s
        length, ``_last_mm``, with σ_v the guess's own, moved since: √(trace of its covariance)):
        ``(heading_deg, distance_mm)`` in the current frame."""
        heading, _ = self.home(explore_mm)
        l_mm = math.hypot(self.x_mm, self.y_mm)
        return heading, _last_mm(l_mm, math.sqrt(max(self.cov[0] + self.cov[2], 0.0)), explore_mm)

    def off(self, other):
        """(position difference mm, its size in joint σ, rotation difference deg, its joint σ)."""
        dx, dy = other.x_mm - self.x_mm, other.y_mm - self.y_mm
        f2 = DR_FLOOR_MM ** 2
        xx, xy, yy = (a + b for a, b in zip(self.cov, other.cov))
        xx, yy = xx + f2, yy + f2
        det = xx * yy - xy * xy
        m2 = (yy * dx * dx - 2.0 * xy * dx * dy + xx * dy * dy) / det if det > 0 else math.inf
        dphi = abs(wrap180(other.phi_deg - self.phi_deg))
        return math.hypot(dx, dy), math.sqrt(max(m2, 0.0)), dphi, math.hypot(self.phi_sigma_deg,
                                                                             other.phi_sigma_deg)

    def agrees(self, other):
        """True when ``other`` (a guess of the same moment) is where this one says the robot is."""
        d, sig, dphi, s_phi = self.off(other)
        return ((d <= DR_AGREE_MIN_MM or sig <= DR_AGREE_SIGMAS)
                and dphi <= DR_AGREE_SIGMAS * s_phi + DR_PHI_FLOOR_DEG)


def _polar_cov(alpha_deg, along, across):
    """The covariance (xx, xy, yy) of σ ``along`` the direction ``alpha_deg`` and ``across`` it."""
    a = math.radians(alpha_deg)
    c, s = math.cos(a), math.sin(a)
    va, vc = along * along, across * across
    return (va * c * c + vc * s * s, (va - vc) * c * s, va * s * s + vc * c * c)


def _judge(sol, tolerance_mm):
    """(arriving, supported, why not) of one answer (``supports``; a move needs a direction)."""
    if not sol.answerable:
        return False, False, sol.reason
    arriving = sol.l_mm <= tolerance_mm
    ok, why = supports(sol, arriving=arriving)
    if ok and not arriving and sol.home_heading_deg is None:
        ok, why = False, "the answer gives no direction (%.0f mm, too close to tell)" % sol.l_mm
    return arriving, ok, why


def choose_answer(target_scan, current, free, guess, mode, tolerance_mm, remembered=()):
    """The answer to act on from one scan: ``(sol, arriving, ok, why, check)``; ``check`` is the
    answer against ``guess`` ("agrees", "disagrees", or None: nothing to check, or no answer).

    ``free`` is the scan's answer from the scans alone; ``guess`` (a ``Guess``, moved by the moves
    since) is where the answer driven on last says the robot is, or None. Without a guess, ``free``
    as ``supports`` judges it. With one, the scan is also solved with the guess's rotation as a
    prior; of the two answers, the first (the scans alone first) whose match supports it and that
    agrees with the guess is taken; an arrival that lacks only pairs or has a somewhat larger σ
    (``supports``' ``confirmed``) is taken when it agrees. When neither agrees but the scans alone
    support their answer, it is doubtful: it disagrees with where the move must have taken the
    robot. With no supported
    answer, a weak one (``weak_step``) is checked the same way: one that agrees is returned (not
    ``ok``, "agrees": a short step may be driven on it), one that disagrees is "disagrees".
    Without a guess, ``remembered`` (earlier tentative answers, moved since: ``confirms``) lets a
    tentative ``free`` answer that agrees with one of them move ("confirms"; not arrive)."""
    arriving, ok, why = _judge(free, tolerance_mm)
    if guess is None:
        if not ok and not arriving and remembered and confirms(remembered, free):
            return free, arriving, True, None, "confirms"
        return free, arriving, ok, why, None
    rot = estimate_rotation(target_scan, current, prior=(guess.phi_deg, guess.phi_sigma_deg))
    prior = solve(target_scan, current, mode=mode, details=False, rotation=rot)
    judged = ((free, (arriving, ok, why)), (prior, _judge(prior, tolerance_mm)))
    for s, (arr, good, _) in judged:
        mine = Guess.of(s) if good else None
        if mine is not None and guess.agrees(mine):
            return s, arr, True, None, "agrees"
    # an arrival that lacks only pairs (or has a σ_l up to ARRIVE_CONFIRMED_MAX_L_SIGMA_MM), where
    # the last move must have taken the robot: arrived
    for s, (arr, good, _) in judged:
        mine = Guess.of(s) if arr and not good and supports(s, True, confirmed=True)[0] else None
        if mine is not None and guess.agrees(mine):
            return s, True, True, None, "agrees"
    # an arrival the echoes fixed on no pair, or too few, where the line sensors read the place
    # all but exactly alike and the last move must have taken the robot: arrived
    mine = (Guess.of(free) if arriving and not ok and alike_arrival(target_scan, current, free)
            else None)
    if mine is not None and guess.agrees(mine):
        return free, True, True, None, "agrees"
    # a move the match supports only where the last move must have taken the robot (an answer
    # the echoes fixed on one feature pair; near the place a σ_l up to a confirmed arrival's)
    for s, (arr, good, _) in judged:
        mine = (Guess.of(s) if not arr and not good and s.home_heading_deg is not None
                and supports(s, False, confirmed=True)[0] else None)
        if mine is not None and guess.agrees(mine):
            return s, False, True, None, "agrees"
    mine = Guess.of(free) if ok else None
    if mine is not None:
        return free, arriving, False, _disagreement(guess, mine), "disagrees"
    # no supported answer: a weak one (``weak_step``) is checked against the guess the same way
    for s, (arr, _, w) in judged:
        mine = Guess.of(s) if weak_step(s) is not None else None
        if mine is not None and guess.agrees(mine):
            return s, arr, False, w, "agrees"
    mine = Guess.of(free) if weak_step(free) is not None else None
    if mine is not None:
        return free, arriving, False, _disagreement(guess, mine), "disagrees"
    return free, arriving, ok, why, None


#: Evidence from two scans (``joint_pose``). A scan with no answer from 1.1-2 m sees too little of
#: what the place's scan saw; after an exploratory move the robot knows, by dead reckoning, where
#: the scan before was against this one (``scan_move``), so the echoes of both can be laid onto the
#: place's as one cloud (``echofit.joined``): one pose (φ, C − T) of this scan, the other's tied to
#: it by the move. Its answer is driven on (``joint_answer``) when the joint fit lays at least
#: JOINT_MIN_SHARE of the points, leads every distinct pose by JOINT_MIN_LEAD of them, does not
#: slide along a wall (``echofit.slides``), and the features of BOTH scans, each at its own pose,
#: predict each other's edges (``rotation.edges_at``) at least JOINT_MIN_EDGES of the time and
#: JOINT_EDGE_CHANCE times as often as a pose unrelated to the scans, one of the two at least
#: JOINT_STRONG_EDGES (below): the echoes of a plain room lay its outline turned by a quarter or
#: half turn from two places alike; the features of two scans lay so less often than at the truth.
#: The better of the two scans' edge checks must reach JOINT_STRONG_EDGES: in go's trials
#: (``tools/go_trials.py changed --trials 4 --generated 10``, seeds 1, 11, 61, 71, 81, 91, 101, 111)
#: the rule without it drove on 19 joint poses, 18 within 14 mm; the 19th (seed 111,
#: sparse-71609-people, 1.87 m out) was a quarter turn 3.2 m off that laid 0.50 of the points with
#: a lead of 0.12, both scans' edges 0.15 and 0.14 (5 times chance): a room's outline turned lays
#: the edges of two scans too, less often than the truth. The right ones' better check was 0.14 in
#: 2, 0.17 in 1 and 0.19 in 1, at least 0.20 in the other 14.
#: The share was 0.5 (the echoes' own ``echo_min_inliers``) for those trials; the quarter turn laid
#: 0.504, the right ones 0.52-0.81 (a replay of the rule on the captures of seeds 81, 91,
#: 101 and 111: 0.58-0.75), so JOINT_MIN_SHARE 0.55 refuses it on a second axis. These bars are
#: go's own, chosen on go's captures and trials (docs/CHANGED-WORLDS.md, "Evidence from two
#: scans"), not the method's for one scan.
JOINT_MIN_SHARE = 0.55
JOINT_MIN_LEAD = 0.1
JOINT_MIN_EDGES = 0.1
JOINT_EDGE_CHANCE = 2.0
JOINT_STRONG_EDGES = 0.2


@dataclass
class Before:
    """The scan before this one, its answer (``Solution``), and the move from there: towards
    ``heading_deg`` (that scan's frame), ``moved_mm`` far, turning with it when ``turns``."""

    scan: object
    sol: object
    heading_deg: float
    moved_mm: float
    turns: bool = True


def scan_move(heading_deg, moved_mm, turns=True):
    """Where the scan after a move towards ``heading_deg`` of ``moved_mm`` (the scan before's
    frame) stands against the scan before, by dead reckoning: (its turn, degrees ccw; its place,
    mm (2,), in the scan before's frame) — the scanner turns with the robot (``turn_for``) and
    drives straight."""
    a = math.radians(float(heading_deg))
    return (turn_for(heading_deg) if turns else 0.0,
            np.array([math.cos(a), math.sin(a)]) * float(moved_mm))


def tied(phi_deg, d_mm, turn_deg, origin_mm):
    """The pose (φ, C − T) of the scan after a move (``scan_move``'s turn and place, in the scan
    before's frame) from the pose of the scan before: φ + the turn, C − T + R(φ)·the place (as
    ``Guess.moved`` moves an answer)."""
    a = math.radians(float(phi_deg))
    c, s = math.cos(a), math.sin(a)
    o = np.asarray(origin_mm, float)
    return ((float(phi_deg) + turn_deg) % 360.0,
            np.asarray(d_mm, float) + np.array([c * o[0] - s * o[1], s * o[0] + c * o[1]]))


@dataclass
class JointPose:
    """The pose two scans' echoes laid as one give this scan (``joint_pose``): the fit
    (``echofit.EchoFit``: φ, C − T, covariance, the share laid), the best distinct one (or None),
    whether it slides, the pose of the scan before that the move ties to it, and each scan's
    edge check at its pose against chance (``rotation.edges_at``)."""

    fit: object
    alternative: object
    slides: bool
    before_phi_deg: float
    before_d_mm: np.ndarray
    edges: tuple  # (this scan's, the scan before's)
    chance: tuple

    @property
    def lead(self):
        return self.fit.inliers - (self.alternative.inliers if self.alternative is not None else 0.0)

    def accepted(self):
        """(True, None) when its answer may be driven on (JOINT_MIN_SHARE…), else (False, why)."""
        if self.fit.inliers < JOINT_MIN_SHARE:
            return False, "the two scans' echoes lay at best %.0f %% onto the place's" % (
                100 * self.fit.inliers)
        if self.lead < JOINT_MIN_LEAD:
            return False, "the two scans' echoes fit two poses about equally well (%.0f %% and %.0f %%)" % (
                100 * self.fit.inliers, 100 * self.alternative.inliers)
        if self.slides:
            return False, "the two scans' echoes fit their pose slid along a wall as well"
        for (e, c), which in zip(zip(self.edges, self.chance), ("this scan's", "the scan before's")):
            if e < JOINT_MIN_EDGES or e < JOINT_EDGE_CHANCE * c:
                return False, ("the two scans' echoes' pose is not one %s features confirm (%.0f %% "
                               "of the edges predicted where chance gives %.0f %%)" % (
                                   which, 100 * e, 100 * c))
        if max(self.edges) < JOINT_STRONG_EDGES:
            return False, ("the two scans' features confirm the echoes' pose only weakly (%.0f %% and "
                           "%.0f %% of the edges predicted, at best %.0f %% asked)" % (
                               100 * self.edges[0], 100 * self.edges[1], 100 * JOINT_STRONG_EDGES))
        return True, None


def with_own_reading(tc, cc, joint, cfg=DEFAULT_CONFIG):
    """Let this scan's own echoes (``cc``), fitted alone from the joint pose ``joint`` (an
    ``echofit.EchoFit`` of the joined cloud), read C − T a second time: how far they move it joins
    the joint's covariance along that direction (``EchoFit.disagreement_mm``, as the features' fit
    joins an echoes' pose's σ). The joint fit's own covariance sees only the residuals of the
    points it laid, not the move's errors that placed the scan before's points (a turn off by 1.5°
    puts an echo 2 m away 50 mm aside): where those pull the pose, this scan's echoes pull it back
    by about as much. Nothing is added when they cannot be fitted alone. → ``joint``."""
    own = echofit.fit(tc, cc, joint.phi_deg, joint.d_mm, cfg)
    if own is not None:
        joint.disagreement_mm = np.asarray(own.d_mm, float) - np.asarray(joint.d_mm, float)
    return joint


def joint_pose(target_scan, current, before, sol=None, cfg=DEFAULT_CONFIG):
    """The pose of ``current`` that its echoes and those of the scan before (``before``, moved into
    this scan's frame by ``scan_move``) lay best onto the place's, as one cloud
    (``echofit.joined``): a ``JointPose``, or None without range profiles or a fit. The fits start
    from the poses each scan's own registration proposed (``Rotation.range_poses`` of ``sol`` and
    ``before.sol`` where their estimates made them, else ``rotation.echo_poses``), the scan
    before's moved by the move: φ + the turn, C − T + R(φ)·the place moved to."""
    tc, c2, c1 = (echofit.cloud(s, cfg) for s in (target_scan, current, before.scan))
    if tc is None or c2 is None or c1 is None:
        return None
    turn, origin = scan_move(before.heading_deg, before.moved_mm, before.turns)
    cc = echofit.joined(c2, echofit.moved(c1, turn, origin))

    def poses(scan, s):
        got = getattr(getattr(s, "rotation", None), "range_poses", None)
        return got if got is not None else rotation_mod.echo_poses(target_scan, scan, cfg)

    starts = [(f.phi_deg, f.d_mm) for f in poses(current, sol)]
    starts += [tied(f.phi_deg, f.d_mm, turn, origin) for f in poses(before.scan, before.sol)]
    best, alt = echofit.ranked(echofit.fitted(tc, cc, starts, cfg), cfg)
    if best is None:
        return None
    with_own_reading(tc, c2, best, cfg)
    phi1 = (best.phi_deg - turn) % 360.0
    d1 = best.d_mm - (tied(phi1, (0.0, 0.0), turn, origin)[1])
    tgt = as_arrays(target_scan)
    e2 = rotation_mod.edges_at(tgt, as_arrays(current), best.phi_deg, best.d_mm, cfg)
    e1 = rotation_mod.edges_at(tgt, as_arrays(before.scan), phi1, d1, cfg)
    return JointPose(best, alt, echofit.slides(tc, cc, best, cfg), phi1, d1, (e2[0], e1[0]),
                     (e2[1], e1[1]))


def joint_answer(target_scan, current, before, sol, mode=DEFAULT_MODE):
    """The answer of the pose two scans' echoes give this scan (``joint_pose``) when it may be
    driven on (``JointPose.accepted``): ``(Solution, None)`` — solved at that pose, its l, α and
    σ the joint fit's —, else ``(None, why)``."""
    got = joint_pose(target_scan, current, before, sol)
    if got is None:
        return None, "the two scans' echoes lay no pose onto the place's"
    ok, why = got.accepted()
    if not ok:
        return None, why
    f = got.fit
    rot = rotation_mod.Rotation(
        phi_deg=f.phi_deg, sigma_deg=f.sigma_deg(), fixed=True, echo=f,
        translation_mm=np.asarray(f.d_mm, float),
        evidence={"joint_inliers": f.inliers, "joint_lead": got.lead,
                  "joint_edges_agreement": got.edges[0], "joint_before_edges_agreement": got.edges[1]})
    joint = solve(target_scan, current, mode=mode, details=False, rotation=rot)
    if not joint.answerable or joint.l_mm is None:
        return None, joint.reason
    return joint, None


def tentative(sol):
    """The ``Guess`` of an answer the echoes fixed that ``supports`` refuses only for its pairs
    (fewer than ECHO_MIN_PAIRS feature pairs, at least TENTATIVE_MIN_PAIRS), at a place with few
    features, with a direction and a distance σ within MAX_SIGMA_FRACTION of the distance; else
    None. Remembered, not driven on (``confirms``)."""
    if (not echo_fixed(sol) or not sol.answerable or sol.home_heading_deg is None
            or sol.l_mm is None or weak_pairs(sol.n_target) >= MIN_PAIRS_USED):
        return None
    used = sol.uncertainty.get("pairs_used") or 0
    s_l = sol.uncertainty.get("l_sigma_mm")
    if not TENTATIVE_MIN_PAIRS <= used < ECHO_MIN_PAIRS or s_l is None or not math.isfinite(s_l):
        return None
    if s_l > MAX_SIGMA_FRACTION * sol.l_mm:
        return None
    got = Guess.of(sol)
    if got is not None:
        got.pairs = corroborating_pairs(sol)
    return got


#: The last chance: a run whose exploratory moves are spent (``explore_moves``, when any were
#: allowed) stops where it is unless its scan has something to drive on. Once in a run, a
#: ``tentative`` answer (the echoes fixed its pose on fewer than ECHO_MIN_PAIRS feature pairs) of
#: at least LAST_MIN_PAIRS pairs whose echoes' pose leads the next distinct one by LAST_MIN_LEAD
#: of the echoes (the rotation's ``echo_inliers`` less ``echo_alternative_inliers``) is then
#: explored towards (``last_step``): l − σ_v, at least half of l (the whole of it within
#: NEAR_MM), and never farther than an exploratory move (``explore_mm``): not a long way on an
#: answer the loop does not drive on otherwise. The answer is kept for dead reckoning, so the
#: scan from there is checked against it, and the step counts as one driven on the answer. Chosen
#: on the scans of go's trial captures (seeds 81-291, 30 sets of 60 starts; each solved again with
#: the method of main at 500ef82): 161 such answers of 2 pairs at places with few features, 160
#: within 50 mm of the truth; the wrong one (seed 241, 287 mm, 1300 mm off) laid its echoes as well
#: at another pose (a lead of 0.00; LAST_MIN_LEAD leaves out 6 right ones with it). With 1 pair
#: 100 right, 7 wrong; with none 10 and 6: not taken. It was the right answer of 9 runs' third
#: scans in the captures (0.42-2.4 m from the place), 2 of them misses of the final trials of
#: seeds 261 and 271 (0.42 and 0.83 m; at 0.83 m a step of 700 mm leaves 0.13 m for the fourth
#: scan). Go's final trials of the evening of 2026-12-24 (fresh seeds 401-431) are the first run
#: apart from those it was chosen on (docs/CHANGED-WORLDS.md, "The last chance").
#: Where the scan with the moves spent has no answer at all, and none was driven on before, the
#: last chance is the latest such answer of an earlier scan of the run, remembered since and moved
#: by the moves made since (``Guess.last_chance``: the same step, with σ_v the moved guess's own),
#: as far as the sonar shows that way free (``shorter_way``); the step's ``remembered_from`` names
#: the scan it came from. In go's trials (seed 531 with world seed 296220) a run whose second
#: scan had such an answer (1273 mm, 10 mm off) and whose third had none stopped "no answer"
#: 635 mm from the place; with it, it got home in 5 scans.
LAST_MIN_PAIRS = 2
LAST_MIN_LEAD = 0.05
#: ... and its position σ_v (√(σ_l² + (l·σ_α)²)) within LAST_MAX_SIGMA_V_FRACTION of l, the share a
#: move asks of the distance σ (MAX_SIGMA_FRACTION), across as well as along: tentative answers
#: ask it of σ_l alone, and in go's trial captures of seeds 701-751 (world seeds 296250-296300)
#: the one last chance taken, on the loop of main at 8dd7979 as on the loop after it, was a
#: 2-pair answer at a place of fewer than 16 features (an evaluation room's) saying 353 mm with σ_l 122 mm
#: and σ_α 31.7° (σ_v 230 mm, 0.65 of l) 2.9 m from the truth (seed 711, evaluation-296268-people,
#: 2.5 m out): a step driven on a confident wrong answer. No other last chance was taken there.
LAST_MAX_SIGMA_V_FRACTION = MAX_SIGMA_FRACTION
#: A remembered answer that, moved since, puts the robot within the tolerance of the place is no
#: last chance: it says the robot is there already, where the scan has no answer, and a move of
#: a few mm changes nothing the scanner sees. In go's trials (``tools/go_misses.py capture
#: --trials 4 --generated 10 --seed 1531 --world-seed 297190``, main a6943a4; sparse-297193-
#: furniture, 1.5 m out) the first scan's answer of 2 pairs said 416 mm (1.65 m off, σ_l 7 mm),
#: two exploratory moves went the 306 + 112 mm it said, and the last chance on it drove 2.8 mm:
#: a step on a confident wrong answer, the run a miss either way. The one last chance of the 21 in
#: go's captures of that day and the day before that moved less than 60 mm.


def last_step(sol, explore_mm=EXPLORE_MM):
    """The step (mm) a run whose exploratory moves are spent takes towards ``sol`` (LAST_MIN_PAIRS),
    or None when it is not such an answer: ``tentative``, at least LAST_MIN_PAIRS feature pairs
    used, its echoes' pose ahead of the next by LAST_MIN_LEAD, its position σ_v within
    MAX_SIGMA_FRACTION of l (LAST_MAX_SIGMA_V_FRACTION); l − σ_v, at least l / 2 and
    ``min(l, NEAR_MM)``, at most ``explore_mm``."""
    if tentative(sol) is None or (sol.uncertainty.get("pairs_used") or 0) < LAST_MIN_PAIRS:
        return None
    lead = echo_lead(sol)
    if lead is None or lead < LAST_MIN_LEAD:
        return None
    unc = sol.uncertainty
    l_mm, s_l, s_a = float(sol.l_mm), unc.get("l_sigma_mm"), unc.get("alpha_sigma_deg")
    across = l_mm * math.radians(s_a) if s_a is not None and math.isfinite(s_a) else 0.0
    sigma_v = math.hypot(s_l, across)
    if sigma_v > LAST_MAX_SIGMA_V_FRACTION * l_mm:
        return None
    return _last_mm(l_mm, sigma_v, explore_mm)


def _last_mm(l_mm, sigma_v_mm, explore_mm):
    """The last chance's step (``last_step``) towards a home ``l_mm`` away known to ``sigma_v_mm``:
    l − σ_v, at least l / 2 and ``min(l, NEAR_MM)``, at most ``explore_mm``."""
    return float(min(explore_mm, max(0.5 * l_mm, l_mm - sigma_v_mm, min(l_mm, NEAR_MM))))


def corroborating_pairs(sol):
    """The feature pairs that corroborate an answer the echoes fixed: those consistent with the
    echoes' pose itself (the rotation's ``echo_feature_pairs``), not a pair the solve at its φ
    matched elsewhere; the answer's ``pairs_used`` when the estimate did not count them. In a
    room that looks alike turned by a quarter turn, an echoes' pose so turned moves as the truth
    does, and a later scan's answer agrees with it (``confirms``) as with the truth: only the
    features can tell them apart. In go's trials (seed 171, world seed 72200, main at 1a79d00;
    sparse-72201-people, 1.93 m out) two such answers, each with one pair used and none
    consistent with the pose, agreed and were driven on: 2.56 m off with σ_l 3-5 mm. Of the 58
    confirmations in go's trial captures (seeds 1-171) that one alone was wrong; 4 right ones had
    no corroborating pair in either scan either (each laid 0.72-0.92 of the echoes)."""
    evidence = getattr(getattr(sol, "rotation", None), "evidence", None) or {}
    pairs = evidence.get("echo_feature_pairs")
    if pairs is None or "echo_followed_from_deg" in evidence:
        # not counted, or counted at the echoes' own best pose while the answer's is the one the
        # echoes followed from a features' pose (its pairs are those features')
        return float(sol.uncertainty.get("pairs_used") or 0)
    return float(pairs)


def confirms(remembered, sol):
    """True when ``sol`` is a ``tentative`` answer that agrees with one of ``remembered`` (the
    ``Guess``es of earlier tentative answers, moved by the moves since) made at least
    CONFIRM_MIN_TRAVEL_MM away (a scan from where the robot stood, or nearly, is no second
    reading: a bump can stop an exploratory move at once), one of the two corroborated by at least
    CONFIRM_MIN_PAIRS feature pairs (``corroborating_pairs``)."""
    mine = tentative(sol)
    return mine is not None and any(g.travelled_mm >= CONFIRM_MIN_TRAVEL_MM and g.agrees(mine)
                                    and max(g.pairs, mine.pairs) >= CONFIRM_MIN_PAIRS
                                    for g in remembered)


def explore_distance(sol, explore_mm=EXPLORE_MM, guided=False):
    """How far an exploratory move on the doubtful answer ``sol`` goes (mm): ``explore_mm`` with
    no answer; towards a doubtful answer's home direction half the distance it says, but at least
    EXPLORE_MIN_MM and at most ``explore_mm``; within NEAR_MM of the place NEAR_EXPLORE_MM (a
    full move would leave the place it nearly reached), or ``explore_mm`` when that is less.
    ``guided``: dead reckoning carries an answer driven on before across the move (``Guess``), so
    the next scan's answer is checked against it rather than confirmed by a second tentative one
    that must have travelled CONFIRM_MIN_TRAVEL_MM: a doubtful answer that says less than that
    move is explored to, as far as it says. In go's trials (seed 271 with world seed 296080) a
    doubtful answer of no pair said 31 mm, 26 mm from the truth, after a drive on the pose of two
    scans: a move of 120 mm took the robot 89 mm past the place, and home cost a fifth scan."""
    if not sol.answerable or sol.l_mm is None:
        return float(explore_mm)
    far = _towards_mm(sol.l_mm, explore_mm)
    return float(min(far, sol.l_mm)) if guided else far


def _towards_mm(l_mm, explore_mm):
    """An exploratory move towards a home ``l_mm`` away that is not driven on (``explore_distance``)."""
    if l_mm <= NEAR_MM:
        return float(min(explore_mm, NEAR_EXPLORE_MM))
    return float(min(explore_mm, max(EXPLORE_MIN_MM, 0.5 * l_mm)))


def final_move(sol, check, tolerance_mm):
    """The last move (mm: the whole of l) of a supported answer that arrives by dead reckoning
    (FINAL_MAX_MM), or None: within FINAL_MAX_MM with a direction, a match that would support
    arrival (``confirmed`` when ``check`` is "agrees") and a position after the move known within
    ``tolerance_mm`` (FINAL_SIGMAS × √trace of the moved ``Guess``'s covariance)."""
    if (not sol.answerable or sol.l_mm is None or sol.home_heading_deg is None
            or sol.l_mm > FINAL_MAX_MM or sol.l_mm <= tolerance_mm):
        return None
    if not supports(sol, arriving=True, confirmed=check == "agrees")[0]:
        return None
    mine = Guess.of(sol)
    if mine is None:
        return None
    after = mine.moved(sol.home_heading_deg, sol.l_mm)
    if FINAL_SIGMAS * math.sqrt(after.cov[0] + after.cov[2]) > tolerance_mm:
        return None
    return float(sol.l_mm)


def _joint_drivable(sol, tolerance_mm):
    """A joint answer (``joint_answer``) is driven on when it has a direction, lies beyond the
    tolerance (it never arrives: a scan from there decides) and its distance σ is within
    MAX_SIGMA_FRACTION of the distance, as any move asks."""
    s_l = sol.uncertainty.get("l_sigma_mm")
    return (sol.home_heading_deg is not None and sol.l_mm > tolerance_mm and s_l is not None
            and math.isfinite(s_l) and s_l <= MAX_SIGMA_FRACTION * sol.l_mm)


def _disagreement(guess, mine):
    d, sig, dphi, _ = guess.off(mine)
    return ("the answer disagrees with where the last move must have taken the robot (%.0f mm "
            "and %.0f deg apart, %.1f sigma)" % (d, dphi, sig))


def home_to(dev, name, target_scan, mover, tolerance_mm=20.0, max_steps=8, mode=DEFAULT_MODE,
            say=lambda msg: None, first_scan=None, first_rotation=None, explore_moves=EXPLORE_MOVES,
            explore_mm=EXPLORE_MM):
    """Home to the place ``name`` (its ``target_scan``) from wherever the robot is; → HomingRun.

    Arrival needs both an estimated distance within ``tolerance_mm`` and a match that supports it
    (``supports``). A doubtful scan — no answer, or a match that does not support its answer — is
    never driven on: the robot makes an exploratory move (``explore_heading``, ``explore_distance``)
    and scans again, at most ``explore_moves`` times in the run; after that (or with no free
    direction) the loop stops without arriving: "no answer" or "lost", with the reason. A move that
    bumps into an obstacle is reported and the loop goes on from where the robot stopped. After a
    move, the answer driven on predicts the next one (``choose_answer``): an answer that disagrees
    with where the move must have taken the robot is doubtful too.
    ``first_scan``, a scan just taken here (e.g. to locate the robot), is the loop's first scan
    instead of a new one; ``first_rotation`` (a ``rotation.Rotation``: the turn known from
    elsewhere) is given to its solve.
    """
    target_xy = target_scan.true_position_mm()
    turns = getattr(mover, "turns", True)  # a holonomic base drives without turning
    steps = []
    explored = 0
    avoid = None  # the way back of the last exploratory move, in the next scan's frame
    bumped_before = False  # the last move stopped against an obstacle (ahead of the robot now)
    detour = 0  # the side (+1 left, -1 right of the way home) a blocked way is being rounded on
    guess = None  # where the answer driven on last, moved by the moves since, says the robot is
    remembered = []  # tentative answers not driven on, moved by the exploratory moves since
    hint = None  # the last doubtful answer explored on (a ``Guess``), moved by the moves since
    before = None  # the scan before this one and the move since (``Before``), or None
    round_bumps = 0  # steps round an obstacle (``round_legs``) that bumped
    for i in range(1, max_steps + 1):
        if i == 1 and first_scan is not None:
            current = first_scan
        else:
            with progress.stage("step %d" % i):  # its scan's bar: "step 2: scan 25%"
                current = take_scan(dev, raw=True)[0]
        free = solve(target_scan, current, mode=mode, details=False,
                     rotation=first_rotation if i == 1 else None)
        sol, arriving, ok, why, check = choose_answer(target_scan, current, free, guess, mode,
                                                      tolerance_mm, remembered)
        joint = joint_why = None
        if (not ok and guess is None and before is not None and before.moved_mm >= CONFIRM_MIN_TRAVEL_MM
                and weak_step(sol) is None and not arriving):
            # nothing here to drive on, and no answer driven on before: this scan's echoes and the
            # scan before's, laid as one by the move between (``joint_answer``)
            joint, joint_why = joint_answer(target_scan, current, before, free, mode)
            if joint is not None and _joint_drivable(joint, tolerance_mm):
                sol, arriving, ok, why, check = joint, False, True, None, None
            else:
                joint = None
        bumped_before = bool(steps) and steps[-1].bumped
        # where the robot touches what it bumped into: ahead, for a base that turned to drive;
        # else the way it drove (its frame did not turn)
        touching = (None if not bumped_before else contact_heading(
            current, 0.0 if turns else float(steps[-1].turn_deg or 0.0) % 360.0))
        pose = current.true_pose()
        true_vector = scan_truth(target_scan, current)  # in the target scan's frame, as sol's
        truth = None if true_vector is None else true_vector[0]
        # the direction home in the current scan's frame (α + 180° − φ); φ is the rotation of the
        # current frame against the target's (None only when there is no answer)
        rotation = sol.rotation_deg
        step = Step(step=i, answerable=sol.answerable, l_mm=sol.l_mm, alpha_deg=sol.alpha_deg,
                    home_heading_deg=sol.home_heading_deg, uncertainty=dict(sol.uncertainty),
                    rotation_deg=rotation, pose=pose, true_error_mm=truth,
                    true_alpha_deg=None if true_vector is None else true_vector[1],
                    dead_reckoning=check, joint=joint is not None)
        steps.append(step)
        truth_text = "" if truth is None else " (truth: %.0f mm)" % truth
        weak = None if ok or check == "disagrees" else weak_step(sol)
        if (weak is None and not ok and arriving and check != "disagrees"
                and sol.home_heading_deg is not None):
            # within the tolerance, but not sure enough to arrive: the few mm it says, and a new
            # scan from there (an exploratory move would leave the place)
            weak = float(sol.l_mm)
        spent = None
        if (not ok and weak is None and 0 < explore_moves <= explored and i < max_steps
                and check != "disagrees" and not any(s.last_chance for s in steps)):
            # the exploratory moves are spent (none allowed: stop at the first, as asked): a
            # tentative answer the echoes lay clearly is the last chance, once (``last_step``)
            spent = weak = last_step(sol, explore_mm)
            step.last_chance = spent is not None
            if spent is not None:
                step.explore_towards = TOWARDS_TENTATIVE
        if not ok and weak is None:
            step.doubt = why if joint_why is None else "%s; with the scan before: %s" % (why, joint_why)
            what = "no answer" if not sol.answerable else "lost"
            way = None
            if explored < explore_moves and i < max_steps:
                prefer = sol.home_heading_deg if sol.answerable else None
                source = TOWARDS_DOUBTFUL
                distance = explore_distance(sol, explore_mm,
                                            guided=guess is not None and check != "disagrees")
                if not sol.answerable and guess is not None:
                    # where the answer driven on last, moved since, says home is: what the loop
                    # knows best; no farther than it says (the next scan is checked against it:
                    # in go's trials, seed 921 with world seed 296330, sparse-296337-all, 120 mm
                    # moves where it said 57 and 5 mm took a run 114 mm past the place)
                    prefer, distance = guess.home(explore_mm, guided=True)
                    source = TOWARDS_DEAD_RECKONING
                elif not sol.answerable and hint is not None:
                    # no answer here, none driven on: where an earlier scan's doubtful answer,
                    # moved since, says home is (TOWARDS_EARLIER) — an answer's way, not a guess
                    prefer, distance = hint.home(explore_mm)
                    source = TOWARDS_EARLIER
                elif not sol.answerable:
                    # a guess; after an exploratory move not the likeliest rotation's
                    # (AFTER_MOVE_ORDER)
                    prefer, source = guess_heading(target_scan, current, sol, mode,
                                                   AFTER_MOVE_ORDER if explored else GUESS_ORDER)
                way = explore_heading(current, distance, prefer_deg=prefer, avoid_deg=avoid,
                                      touching_deg=touching)
                along = way is not None and prefer is not None and abs(wrap180(way[0] - prefer)) < 1e-6
                if prefer is not None and not along and source in (TOWARDS_DOUBTFUL, TOWARDS_EARLIER):
                    # the way a doubtful answer says is not free for the whole move: along it as
                    # far as the sonar shows it free (``shorter_way``) rather than where the most
                    # room is — that way is an answer's, not guessed (the note after
                    # EXPLORE_AVOID_DEG)
                    way = shorter_way(current, prefer, distance, touching) or way
                    along = way is not None and abs(wrap180(way[0] - prefer)) < 1e-6
                if (source in (TOWARDS_DEAD_RECKONING, TOWARDS_DOUBTFUL, TOWARDS_EARLIER)
                        and prefer is not None and way is not None and not along):
                    # the way dead reckoning or a doubtful answer says is not free: round what
                    # stands in it (the free corridor nearest it) rather than go where the most
                    # room is
                    around = detour_heading(current, prefer, distance, touching_deg=touching)
                    if around is not None:
                        way, source = around, TOWARDS_AROUND
                if way is not None:
                    taken = prefer is not None and abs(wrap180(way[0] - prefer)) < 1e-6
                    taken = taken or source == TOWARDS_AROUND
                    step.explore_towards = source if taken else TOWARDS_ROOM
            elif (i < max_steps and explore_moves > 0 and guess is None and not sol.answerable
                  and not any(s.last_chance for s in steps)):
                # the moves are spent and this scan has no answer: the last chance on a tentative
                # answer remembered since, moved by the moves since (``Guess.last_chance``)
                chance = next((g for g in reversed(remembered) if g.last), None)
                if chance is not None and math.hypot(chance.x_mm, chance.y_mm) <= tolerance_mm:
                    # it says the robot is at the place already, where this scan has no answer:
                    # a move within the tolerance changes nothing the scanner sees (the note
                    # after LAST_MAX_SIGMA_V_FRACTION)
                    chance = None
                if chance is not None:
                    prefer, distance = chance.last_chance(explore_mm)
                    way = shorter_way(current, prefer, distance, touching)
                    if way is not None:
                        step.last_chance, step.explore_towards = True, TOWARDS_TENTATIVE
                        step.remembered_from = chance.step
                        say("step %d: %s (%s)%s: the exploratory moves are spent: the last chance, "
                            "exploring %.0f mm towards %s of step %d, remembered since, then a new "
                            "scan" % (i, what, why, truth_text, way[1], TOWARDS_TENTATIVE, chance.step))
                        step.turn_deg = turn_for(way[0])
                        moved = mover.move(*way)
                        step.moved_mm, step.bumped = moved.moved_mm, moved.bumped
                        before = Before(current, free, way[0], moved.moved_mm, turns)
                        # the remembered answer is driven on: the next scan is checked against it
                        guess = chance.moved(way[0], moved.moved_mm, turns)
                        remembered = []
                        avoid = 180.0
                        continue
            if way is None:
                tried = "" if not explored else "; %d exploratory move(s) did not help" % explored
                if explored < explore_moves and i < max_steps:
                    tried += "; the sonar shows no free direction to explore"
                say("step %d: %s: %s%s%s" % (i, what, why, tried, truth_text))
                return _finish(dev, name, False, "%s: %s%s" % (what, why, tried), steps, target_xy,
                               lost=sol.answerable)
            heading, distance = way
            say("step %d: %s (%s)%s: exploring %.0f mm towards %.0f deg (%s; %d of at most %d), "
                "then a new scan" % (i, what, why, truth_text, distance, heading, step.explore_towards,
                                     explored + 1, explore_moves))
            step.explore = True
            step.turn_deg = turn_for(heading)
            # the answer driven on before still says where the robot is, moved by this move too
            # — unless this scan disagrees with it (one of the two is wrong: the next scan decides
            # alone)
            moved = mover.move(heading, distance)
            step.moved_mm = moved.moved_mm
            step.bumped = moved.bumped
            before = Before(current, free, heading, moved.moved_mm, turns)
            guess = (None if guess is None or check == "disagrees"
                     else guess.moved(heading, moved.moved_mm, turns))
            mine = tentative(sol)
            if mine is not None:
                mine.last, mine.step = last_step(sol, explore_mm) is not None, i
            remembered = [g.moved(heading, moved.moved_mm, turns)
                          for g in remembered + ([mine] if mine is not None else [])]
            # this scan's doubtful answer, else the earlier one, moved by this move (TOWARDS_EARLIER)
            hint = (Guess.of(sol) if sol.home_heading_deg is not None else None) or hint
            hint = None if hint is None else hint.moved(heading, moved.moved_mm, turns)
            explored += 1
            avoid = 180.0  # a robot that turned to drive has the way back behind it
            continue
        avoid = None
        remembered = []
        hint = None
        if sol.home_heading_deg is not None:
            step.turn_deg = turn_for(sol.home_heading_deg)
        if sol.home_heading_deg is None:
            home = "here"
        else:
            home = "turned %+.1f deg; home: turn %.1f deg %s, %s %.0f mm" % (
                turn_for(rotation), abs(step.turn_deg), "left" if step.turn_deg >= 0 else "right",
                "it says" if weak is not None else "drive", sol.l_mm)
        say("step %d: %.0f mm%s from %s%s; %s%s" % (
            i, sol.l_mm, "" if sol.alpha_deg is None else " at %.1f deg" % sol.alpha_deg, name,
            " (this scan and the one before together)" if joint is not None else "", home, truth_text))
        if arriving and ok:
            return _finish(dev, name, True, "within %.0f mm" % tolerance_mm, steps, target_xy)
        mine = Guess.of(sol)
        distance = sol.l_mm
        if weak is not None:
            # too few pairs to drive the whole way on, enough for a short step towards it (or
            # within the tolerance, too uncertain to arrive on: the few mm it says)
            step.doubt = why
            distance = weak
            if spent is not None:
                say("step %d: lost (%s): the exploratory moves are spent: the last chance, "
                    "exploring %.0f mm of the %.0f it says towards %s, then a new scan" % (
                        i, why, distance, sol.l_mm, TOWARDS_TENTATIVE))
            else:
                say("step %d: %s (%s): driving %.0f mm of %.0f, then a new scan" % (
                    i, "not sure enough to arrive" if arriving else "a weak answer", why,
                    distance, sol.l_mm))
        wall = way_blocked_mm(current, sol.home_heading_deg, distance, touching)
        legs = (round_legs(current, sol.home_heading_deg, distance, touching)
                if wall is not None and weak is None and ok and mine is not None
                and round_bumps < ROUND_MAX_BUMPS else None)
        if legs is not None:
            # something stands in the way home: round it in two legs, each free (``round_legs``),
            # the second towards home as the answer, moved by the first, says
            step.doubt = "the way home is blocked %.0f mm ahead" % wall
            (h1, d1), (h2, d2) = legs
            say("step %d: the way home is blocked %.0f mm ahead: round it, %.0f mm towards %.0f deg "
                "and %.0f mm towards home, then a new scan" % (i, wall, d1, h1, d2))
            step.turn_deg = turn_for(h1)
            moved = mover.move(h1, d1)
            step.moved_mm, step.bumped = moved.moved_mm, moved.bumped
            guess = mine.moved(h1, moved.moved_mm, turns)
            if not moved.bumped:
                h2, d2 = guess.way()
                step.second_leg = {"turn_deg": _r(turn_for(h2)), "distance_mm": _r(d2)}
                moved = mover.move(h2, d2)
                step.second_leg["moved_mm"] = _r(moved.moved_mm)
                step.moved_mm += moved.moved_mm
                step.bumped = moved.bumped
                guess = guess.moved(h2, moved.moved_mm, turns)
            if step.bumped:
                round_bumps += 1
                say("step %d: bumped into an obstacle on the way round" % i)
            before = None  # two moves: the joint answer ties one
            continue
        if wall is not None:
            # something stands in the way home: up to it when that is most of the way, else around
            reach = reach_mm(wall)
            side = None
            if reach < BLOCKED_ROUND_SHARE * distance and explored < explore_moves and i < max_steps:
                side = way_around(current, sol.home_heading_deg, distance, wall, explore_mm,
                                  detour, touching)
                if side is not None:
                    detour = 1 if wrap180(side[0] - sol.home_heading_deg) > 0 else -1
            if side is not None:
                step.doubt = "the way home is blocked %.0f mm ahead" % wall
                step.explore_towards = TOWARDS_AROUND
                say("step %d: the way home is blocked %.0f mm ahead: %.0f mm aside towards %.0f deg "
                    "(%d of at most %d exploratory moves), then a new scan" % (
                        i, wall, side[1], side[0], explored + 1, explore_moves))
                step.explore = True
                step.turn_deg = turn_for(side[0])
                moved = mover.move(*side)
                step.moved_mm, step.bumped = moved.moved_mm, moved.bumped
                before = Before(current, free, side[0], moved.moved_mm, turns)
                guess = None if mine is None else mine.moved(side[0], moved.moved_mm, turns)
                explored += 1
                avoid = 180.0
                continue
            if reach <= BLOCKED_STOP_SHARE * distance:
                why = "the way home is blocked %.0f mm ahead and %s" % (
                    wall, "no way around is free" if explored < explore_moves else
                    "%d exploratory move(s) did not get around it" % explored)
                step.doubt = why
                say("step %d: stopped: %s%s" % (i, why, truth_text))
                return _finish(dev, name, False, "blocked: %s" % why, steps, target_xy)
            distance = min(distance, reach)
            say("step %d: the way home is blocked %.0f mm ahead: driving %.0f mm of %.0f" % (
                i, wall, distance, sol.l_mm))
        # (a joint answer never arrives without a scan from where it leads: the last move by dead
        # reckoning is a scan's own answer's)
        last = final_move(sol, check, tolerance_mm) if weak is None and ok and joint is None else None
        if last is not None and distance < last:
            last = None  # driven up to an obstacle: not the whole way
        moved = mover.move(sol.home_heading_deg, distance)
        step.moved_mm = moved.moved_mm
        step.bumped = moved.bumped
        before = Before(current, free, sol.home_heading_deg, moved.moved_mm, turns)
        guess = None if mine is None else mine.moved(sol.home_heading_deg, moved.moved_mm, turns)
        if last is not None and not moved.bumped:
            say("step %d: arrived by dead reckoning: drove the last %.0f mm (within %.0f mm)" % (
                i, moved.moved_mm, tolerance_mm))
            step.final = True
            return _finish(dev, name, True, "within %.0f mm (the last %.0f mm by dead reckoning)"
                           % (tolerance_mm, moved.moved_mm), steps, target_xy)
        if moved.bumped:
            say("step %d: bumped into an obstacle after %.0f mm of %.0f mm" % (
                i, moved.moved_mm, sol.l_mm))
    return _finish(dev, name, False, "step limit (%d) reached" % max_steps, steps, target_xy)


def _finish(dev, name, arrived, reason, steps, target_xy, lost=False):
    run = HomingRun(place=name, arrived=arrived, reason=reason, steps=steps, lost=lost)
    if dev.info.get("board") == "virtual":
        run.final_pose, _ = dev.pose()
        if target_xy is not None:
            run.final_true_distance_mm = math.dist(run.final_pose[:2], target_xy)
    return run
