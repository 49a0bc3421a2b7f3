"""Why the method fails where it fails on changed worlds: every unanswered pair and every answer off
by more than a limit, diagnosed and sorted into classes.

    .venv/bin/python tools/changed_failures.py --base 160000 --pairs 60 --workers 2 --json > f.json
    .venv/bin/python tools/changed_failures.py --scans /tmp/go-fails    # go_scans.py --dump's cases
    .venv/bin/python tools/changed_failures.py --classes f.json g.json  # the classes of saved runs
    .venv/bin/python tools/changed_failures.py --base 300000 --pairs 60 --twins  # and their twins
    .venv/bin/python tools/changed_failures.py --base 385000 --fail-mm 100 --twin-failures  # twins' own
    .venv/bin/python tools/changed_failures.py --base 570000 --fail-mm 100 --answers a.jsonl  # and every answer
    .venv/bin/python tools/changed_failures.py --contrast a.jsonl b.jsonl  # wrong ones against the rights
    .venv/bin/python tools/changed_failures.py --base 1315000 --baselines 1500:2000 --answers a.jsonl
    .venv/bin/python tools/changed_failures.py --bands a.jsonl b.jsonl  # the figures by baseline band

``--base ROOM``: the project's changed-world sets moved to the rooms from ROOM on
(``evaluation.changed.rebased``; ``--pairs`` each), rendered and evaluated exactly as ``python -m
omnihoming.evaluation.changed --base ROOM --pairs N`` does (``changed.table_jobs``,
``evaluate_twins``, ``assemble_table``: the JSON's ``table`` is that command's table), and every
changed pair that fails -- no answer, or a position error above ``--fail-mm`` (default 40 mm) --
diagnosed. ``--scans DIR``: the cases ``tools/go_scans.py --dump DIR`` wrote (each directory's
``target.json``, ``current.json`` and the truth in ``case.json``), diagnosed the same way. The
rooms kept for the next held-out verdict, ``changed.VERDICT_ROOMS``, are refused.

A diagnosis (``diagnose``), all against the truth (the target at heading 0, so C − T is the current
place less the target's, and φ the current heading):

* the answer as given (robust, the rotation estimated): answered, its error, σ_v
  (``evaluate.position_sigma_mm``), confident wrong (``evaluate.confident_wrong``), φ's error;
* what refused, or what answered: the rotation's reason sorted into a class (``reason_class``), the
  support of the chosen and the alternative rotation, the choice's evidence figures, and the
  echoes' figures (``echo_inliers``, their alternative's, the feature pairs at the echoes' pose,
  edges predicted against chance);
* the true rotation given (``estimate_rotation(prior=(φ_true, 0))``, what ``solve --rotation``
  does): the pairs that match then (``pairs_matched``, ``pairs_used``), the robust answer's error
  and σ_v -- whether the features would answer, and honestly, had φ been known;
* the echoes laid from the true pose (``echofit.fit`` from (φ_true, C − T true)): the share of the
  echoes laid (``inliers``), where the fit ends (φ and C − T errors), σ_v of its C − T, whether it
  slides (``echofit.slides``); and the same laid from the pose the method chose, when it chose one
  (``echo_from_chosen``: where it ends against the truth, how far it moved, whether it is a
  distinct explanation, ``echofit.distinct``);
* the poses the estimate weighed and what the truth would have scored (``poses``): the
  registration's poses laid by the echoes, each with its φ and C − T errors, the share laid, the
  net share (``echofit.net_share``) and the edges at it against chance; the same at the true
  pose, as it stands and fitted from it; the features' fitted hypotheses (``rotation.candidates``:
  φ's error, support, pose and edge check); and whether the truth is among either (``truth_among``:
  an echoes' pose within ``rot_distinct_deg`` and ``echo_distinct_mm`` of it;
  ``truth_among_features``: a features' fit within ``rot_distinct_deg`` on ``rot_min_pairs`` or
  more) -- an unanswered pair whose truth is among neither had no start there;
* ``honest``: what an honest answer could have been built from: "features, given φ" (the given-φ
  answer within ``--fail-mm`` and within 2 σ_v), "echoes" (the echoes from the truth end within
  ``--fail-mm`` of it, lay at least ``echo_min_inliers`` and do not slide), both, or "none".

``--twins`` (with ``--base``): each failing pair's unchanged twin (the same places, the current
scan of the room as it was) diagnosed too: its class in short (``twin``: answered, by the
features or the echoes, or its refusal's class) and what the change took away (``took``, twin
against changed: the current scan's features, the pairs used with φ given, the share of the echoes
laid from the truth). The classes table then says how their twins fared.

``--twin-failures`` (with ``--base``): the unchanged twins that fail on their own -- the
evaluation's unchanged column has confident wrong answers too -- diagnosed as the changed pairs
are, each failure marked with its ``side`` ("changed" or "twin").

Every diagnosis of an answer also says which way the pose was fixed (``answered_by``, from the
markers the rotation leaves among its figures: the features alone, or with the echoes' reading of
C − T; the echoes refining the features' pose (or, on many pairs, giving only C − T at the
features' φ), following it to a nearby rotation, or fixing their own pose -- "with pairs" where
the features hold ``rot_min_pairs`` or more there (the bar below which the rotation counts a pose
as resting on the echoes alone, not ``echo_confirm_pairs``, which confirms one), else "no pair";
corroborated by the features' best, or a tie the edges broke; and, where the echoes alone do not
fix it, the rule that took it: pooled with the features, a far lead, a net lead or confirmed of
two; each "after the features' pose was refused" where the echoes' search ran only because a
later check refused the features' own pose) and what the answer rests on at
the pose it claims (``at_claim``: the features' edges there against chance,
``rotation.edges_at``, and the share of the echoes laid there, ``echofit.laid``): the figures
that tell a class of wrong answers from the right answers of the same way.

``--answers FILE`` (with ``--base``): every scan's answer, changed pairs and twins alike, one JSON
line each (``answer_record``): answered or its reason, error, σ_v, confident wrong, which way the
pose was fixed, the rotation's figures and what the answer rests on at its claim -- the right
answers a wrong one is told apart from. At the end of the run, and for saved files with
``--contrast FILE ...``, each way's confident wrong answers beside that way's right ones
(``contrast``): for each telling figure the rights' lowest, tenth percentile, median and highest,
and the wrong ones' own values, and how many rights lie at or beyond the wrong ones' worst -- a
floor that would set the wrong ones apart, and what it would cost.

``--baselines LO:HI`` (with ``--base``): the pairs' baselines drawn in [LO, HI] mm
(``changed.rebased``; default ``worlds.random_scene``'s 300–1500 mm). With ``--answers``, and for
saved files with ``--bands FILE ...``, the figures by the true baseline's band (``bands``: 0.3–1.0,
1.0–1.5, 1.5–2.0 m, ``BANDS_MM``), changed pairs and twins apart: the scans, the unanswered, the
confident wrong, the share of the answers within 2 σ_v and the median error.

The class (``failure_class``) of an unanswered pair is its refusal's class; of a wrong answer, "φ
wrong" (more than ``rot_distinct_deg`` off) or "position wrong, φ right", each split by what
answered (the features, or the echoes). ``--classes`` (and the end of every run) counts the
classes, with how many an honest answer was available for and the median of the figures that tell
them apart. Exit status 0, 2 on bad input.
"""

import argparse
import json
import math
import os
import statistics
import sys
from collections import Counter, defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from omnihoming.errors import BadInput
from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, pair_rotation, position_sigma_mm
from omnihoming.method import echofit
from omnihoming.method import rotation as rotation_mod
from omnihoming.method.config import DEFAULT
from omnihoming.method.geometry import errors_vs_truth, wrap180
from omnihoming.method.solve import as_arrays, estimate_rotation, solve
from omnihoming.scanfile import load_scan

HELD_OUT = changed.VERDICT_ROOMS  # never generated here
FAIL_MM = 40.0

#: (words the rotation's reason holds, class); the first that matches names it. An echoes'
#: refusal follows the features' after "; " and is classed on its own (``reason_class``).
_FEATURE_REASONS = (
    ("the light names the half turn", "echoes' pose of few pairs: the half turn reads the light better"),
    ("lays onto each other against each other", "echoes' pose of few pairs: the light reads it opposite"),
    ("from the place's reflection", "near echoes' pose of few pairs: the room alike half-turned"),
    ("nothing else names that pose", "near echoes' pose of few pairs: nothing but the echoes names it"),
    ("read it contrary", "near few-pair pose: the light reads it contrary"),
    ("read it plainly contrary", "far few-pair pose: the light reads it plainly contrary"),
    ("half a turn away", "near few-pair pose: the half turn explains as well"),
    ("from itself turned", "echoes' pose of few pairs: the outline turned explains as well"),
    ("too few to confirm it", "echoes' pose of few pairs: edges under the bar"),
    ("its pairs may be chance matches", "echoes' net lead: edges under the bar"),
    ("no feature of the current scan matches", "no feature alike"),
    ("too few matched pairs to fix", "too few pairs matched"),
    ("consistent matched pair(s): too few", "under 1.5 consistent pairs"),
    ("keeps", "evidence below the bar"),
    ("moves only", "pose check below the bar"),
    ("two rotations explain", "two rotations alike"),
    ("from so near they would lay", "near pose: echoes lay under the near share"),
    ("the features' edges line up only", "near echoes' pose: edges under the near bar"),
    ("too few pairs to tell which is right", "few-pair pose: echoes prefer another rotation"),
    ("lays only", "few-pair pose: echoes lay under 30 %"),
    ("is not where the range", "few-pair pose: echoes leave it"),
    ("fit the room elsewhere", "few-pair pose: echoes fit the room elsewhere"),
    ("fixes the rotation only to", "few-pair pose: a loose turn"),
)
_ECHO_REASONS = (
    ("lay at best", "echoes lay under 50 %"),
    ("fit two poses about equally", "echoes: two poses alike"),
    ("is not one the features support", "echoes: features' evidence against"),
    ("is contradicted by the features", "echoes: features' best contradicts"),
    ("is not one the features confirm", "echoes: edge rule"),
    ("slid along a wall", "echoes slide"),
    ("moves more of the edges into place", "echoes alone: runner-up's edges ahead"),
    ("nor does the features' best explanation name it", "echoes alone: lead under the bar"),
    ("but the next lines up more", "echoes: runner-up of another turn lines up more edges"),
    ("through surfaces the target saw", "echoes: read through the target's walls"),
)


#: How an echoes' refusal begins (``rotation._echo_refused``'s words); the features' reason before
#: it may hold "; " itself ("two rotations explain ...; 43 % and 35 % of the range profiles agree").
_ECHO_OPENERS = ("; the range profiles", "; no feature pair confirms")


def reason_class(reason):
    """(features' class, echoes' class or None) of a rotation's reason."""
    if not reason:
        return None, None
    cut = min((i for i in (reason.find(o) for o in _ECHO_OPENERS) if i >= 0), default=-1)
    head, tail = (reason, "") if cut < 0 else (reason[:cut], reason[cut + 2:])
    feat = next((c for words, c in _FEATURE_REASONS if words in head), "other: " + head[:60])
    echo = (next((c for words, c in _ECHO_REASONS if words in tail), "other echoes: " + tail[:60])
            if tail else None)
    return feat, echo


def _figs(ev, keys):
    out = {}
    for k in keys:
        v = ev.get(k)
        out[k] = round(float(v), 3) if isinstance(v, (int, float)) and v is not None else v
    return out


EVIDENCE_KEYS = ("evidence", "alternative_evidence", "pose_agreement", "edges_agreement",
                 "chosen_deg", "echo_inliers", "echo_alternative_inliers", "echo_deg", "echo_alternative_deg",
                 "echo_feature_pairs", "echo_edges_agreement", "echo_edges_chance", "echo_evidence",
                 "echo_best_other_evidence", "echo_left_deg", "echo_slides", "range_spread_deg",
                 "near_spread_deg", "features_rotation_deg", "echo_corroborated", "echo_near_edges",
                 "echo_near_edges_chance", "echo_pooled", "echo_far_lead", "echo_net_lead",
                 "echo_confirmed_of_two", "echo_pooled_edges", "echo_far_edges", "echo_net",
                 "echo_sector_mm")


def answered_by(rot, cfg=DEFAULT):
    """Which way a fixed rotation's pose was fixed, from the markers ``rotation.estimate`` leaves
    among its figures (None when it fixed none)."""
    ev = rot.evidence
    if not rot.fixed:
        return None
    if rot.echo is None:
        return "features" + (" + echoes' reading" if ev.get("echo_reading_mm") is not None else "")
    if ev.get("echo_followed_from_deg") is not None:
        return "echoes followed"
    if "echo_evidence" not in ev:  # (``_echo_refined``: no registration's poses weighed)
        feat = ev.get("features_rotation_deg")
        if feat is not None and rot.phi_deg is not None and abs(wrap180(rot.phi_deg - feat)) < 1e-9:
            return "echoes' C − T at the features' φ"  # (a pose of echo_refine_pairs or more)
        return "echoes refined"
    # (``rotation._echoes_after_refusal``: the echoes' search after a features' pose was refused)
    late = ", after the features' pose was refused" if ev.get("echo_after_refusal") else ""
    if ev.get("echo_corroborated"):
        return "echoes' pose, corroborated" + late
    if ev.get("echo_edges_tiebreak"):
        return "echoes' pose, edges broke a tie" + late
    pairs = ev.get("echo_feature_pairs") or 0.0
    held = "with pairs" if pairs >= cfg.rot_min_pairs else "no pair"
    rule = next((name for key, name in _ECHO_RULES if ev.get(key)), None)
    return "echoes' pose, %s" % (held if rule is None else "%s, %s" % (rule, held)) + late


#: The rules that take an echoes' pose the echoes alone do not fix (``rotation._echo_pose``'s
#: markers: under ``echo_min_inliers``, or about as many laid as another pose), each the words
#: ``answered_by`` names it by: the wrong answers of one rule are told from its own right ones.
_ECHO_RULES = (("echo_pooled", "pooled with the features"), ("echo_far_lead", "far lead"),
               ("echo_net_lead", "net lead"), ("echo_confirmed_of_two", "confirmed of two"))


def at_claim(target, current, rot, cfg=DEFAULT):
    """What the pose a fixed rotation claims rests on: the features' edges there against chance
    and the share of the echoes laid there (None without a claimed C − T)."""
    if not rot.fixed or rot.translation_mm is None:
        return None
    d = np.asarray(rot.translation_mm, float)
    edges, chance = rotation_mod.edges_at(as_arrays(target), as_arrays(current), rot.phi_deg, d, cfg)
    tc, cc = echofit.cloud(target, cfg), echofit.cloud(current, cfg)
    return {"claim_mm": round(float(np.hypot(*d)), 1), "edges": round(edges, 4),
            "edges_chance": round(chance, 4),
            "edges_x_chance": None if chance <= 0 else round(edges / chance, 2),
            "echoes_laid": (None if tc is None or cc is None
                            else round(float(echofit.laid(tc, cc, rot.phi_deg, d, cfg)), 3))}


def _answer(target, current, rot, t_l, t_a, mode="robust", cfg=DEFAULT):
    sol = solve(target, current, mode, cfg=cfg, rotation=rot, details=False)
    unc = sol.uncertainty
    out = {"answerable": bool(sol.answerable), "reason": sol.reason,
           "pairs_matched": unc.get("pairs_matched"), "pairs_used": unc.get("pairs_used")}
    if sol.answerable:
        alpha = sol.alpha_deg if sol.alpha_deg is not None else t_a
        _, _, err = errors_vs_truth(sol.l_mm, alpha, t_l, t_a)
        sig = position_sigma_mm(sol.l_mm, unc.get("l_sigma_mm"), unc.get("alpha_sigma_deg"))
        out.update(err_mm=round(err, 1), sigma_v_mm=None if sig is None else round(sig, 1),
                   confident_wrong=confident_wrong(err, sig),
                   within_2sigma=None if sig is None else bool(err <= 2.0 * sig))
    return out


def diagnose(target, current, t_l, t_a, t_phi, fail_mm=FAIL_MM, cfg=DEFAULT):
    """The diagnosis of one pair (module docstring): a dict."""
    d_true = np.array([t_l * math.cos(math.radians(t_a)), t_l * math.sin(math.radians(t_a))])
    rot = estimate_rotation(target, current, cfg)
    got = _answer(target, current, rot, t_l, t_a, cfg=cfg)
    feat_cls, echo_cls = reason_class(rot.reason)
    out = {"answer": got,
           "rotation": {"fixed": rot.fixed, "phi_err_deg": None if rot.phi_deg is None
                        else round(abs(wrap180(rot.phi_deg - t_phi)), 2),
                        "sigma_deg": None if rot.sigma_deg is None else round(rot.sigma_deg, 2),
                        "support": round(float(rot.support), 2),
                        "alternative_support": round(float(rot.alternative_support), 2),
                        "alternative_err_deg": None if rot.alternative_deg is None
                        else round(abs(wrap180(rot.alternative_deg - t_phi)), 2),
                        "echo": rot.echo is not None, "reason": rot.reason,
                        "answered_by": answered_by(rot, cfg),
                        "class": feat_cls, "echo_class": echo_cls,
                        "evidence": _figs(rot.evidence, EVIDENCE_KEYS)}}
    out["at_claim"] = at_claim(target, current, rot, cfg) if got["answerable"] else None
    chosen = rot.evidence.get("chosen_deg")
    out["rotation"]["chosen_err_deg"] = (None if chosen is None
                                         else round(abs(wrap180(chosen - t_phi)), 2))
    told = estimate_rotation(target, current, cfg, prior=(t_phi, 0.0))
    out["given_phi"] = _answer(target, current, told, t_l, t_a, cfg=cfg)
    out["given_phi"]["support"] = round(float(told.support), 2)
    tc, cc = echofit.cloud(target, cfg), echofit.cloud(current, cfg)
    echo = None
    if tc is not None and cc is not None:
        f = echofit.fit(tc, cc, t_phi, d_true, cfg)
        if f is not None:
            cov = f.d_cov(cfg)
            echo = {"inliers": round(f.inliers, 3),
                    "phi_err_deg": round(abs(wrap180(f.phi_deg - t_phi)), 2),
                    "d_err_mm": round(float(np.hypot(*(f.d_mm - d_true))), 1),
                    "sigma_mm": round(math.sqrt(max(float(np.trace(cov)), 0.0)), 1),
                    "slides": bool(echofit.slides(tc, cc, f, cfg))}
        if rot.fixed and rot.translation_mm is not None:
            g = echofit.fit(tc, cc, rot.phi_deg, rot.translation_mm, cfg)
            out["echo_at_chosen_inliers"] = None if g is None else round(g.inliers, 3)
            if g is not None:
                start = echofit.EchoFit(rot.phi_deg, np.asarray(rot.translation_mm, float), g.cov,
                                        g.inliers)
                out["echo_from_chosen"] = {
                    "inliers": round(g.inliers, 3),
                    "phi_err_deg": round(abs(wrap180(g.phi_deg - t_phi)), 2),
                    "d_err_mm": round(float(np.hypot(*(g.d_mm - d_true))), 1),
                    "moved_mm": round(float(np.hypot(*(g.d_mm - start.d_mm))), 1),
                    "distinct": bool(echofit.distinct(g, start, cfg)),
                    "slides": bool(echofit.slides(tc, cc, g, cfg))}
    out["echo_from_truth"] = echo
    out["poses"] = poses(target, current, rot, t_phi, d_true, cfg)
    honest = []
    gp = out["given_phi"]
    if gp["answerable"] and gp["err_mm"] <= fail_mm and gp.get("within_2sigma"):
        honest.append("features, given φ")
    if (echo is not None and echo["d_err_mm"] <= fail_mm
            and echo["phi_err_deg"] <= cfg.rot_distinct_deg
            and echo["inliers"] >= cfg.echo_min_inliers and not echo["slides"]):
        honest.append("echoes")
    out["honest"] = " and ".join(honest) or "none"
    out["class"] = failure_class(out, cfg)
    return out


def _pose_row(target, current, tc, cc, phi, d, t_phi, d_true, cfg, inliers=None, net=None):
    edges, chance = rotation_mod.edges_at(as_arrays(target), as_arrays(current), phi, d, cfg)
    d = np.asarray(d, float)
    return {"phi_deg": round(float(phi) % 360.0, 2), "phi_err_deg": round(abs(wrap180(phi - t_phi)), 2),
            "d_err_mm": round(float(np.hypot(*(d - d_true))), 1),
            "laid": round(float(echofit.laid(tc, cc, phi, d, cfg) if inliers is None else inliers), 3),
            "net": None if net is None else round(float(net), 3),
            "edges_x_chance": None if chance <= 0 else round(edges / chance, 2)}


def poses(target, current, rot, t_phi, d_true, cfg=DEFAULT):
    """The poses the estimate weighed and what the truth would have scored (None without echoes):
    ``echoes``, the registration's poses laid by the echoes (``rot.range_poses`` where the
    estimate fitted them, else ``rotation.echo_poses``), the most laid first, each with its φ and
    C − T errors, the share laid, the net share (``echofit.net_share``) and the edges at it
    against chance (``rotation.edges_at``); ``truth``, the same at the true pose as it stands and
    fitted from it (``fit_laid``, ``fit_net``); ``truth_among``, whether one of the poses is the
    truth's explanation (φ within ``rot_distinct_deg``, C − T within ``echo_distinct_mm``);
    ``features``, the features' fitted hypotheses (``rotation.candidates``: φ error, support, pose
    and edge check, whether the registration proposed it), and ``truth_among_features``, whether
    one of them holds φ within ``rot_distinct_deg`` on ``rot_min_pairs`` or more."""
    tc, cc = echofit.cloud(target, cfg), echofit.cloud(current, cfg)
    if tc is None or cc is None:
        return None
    fitted = rot.range_poses if rot.range_poses is not None else rotation_mod.echo_poses(target, current, cfg)
    rows = [_pose_row(target, current, tc, cc, f.phi_deg, f.d_mm, t_phi, d_true, cfg, f.inliers,
                      echofit.net_share(tc, cc, f, cfg)) for f in fitted]
    truth = _pose_row(target, current, tc, cc, t_phi, d_true, t_phi, d_true, cfg)
    truth["net"] = round(truth["laid"] - echofit.seen_through(tc, cc, t_phi, d_true, cfg), 3)
    f = echofit.fit(tc, cc, t_phi, d_true, cfg)
    truth["fit_laid"] = None if f is None else round(f.inliers, 3)
    truth["fit_net"] = None if f is None else round(echofit.net_share(tc, cc, f, cfg), 3)
    feats = [{"phi_err_deg": round(abs(wrap180(phi - t_phi)), 2), "support": round(float(s), 2),
              "pose": round(p, 3), "edges": round(e, 3), "from_ranges": bool(r)}
             for phi, s, p, e, r in rotation_mod.candidates(as_arrays(target), as_arrays(current), cfg,
                                                            target, current)]
    return {"echoes": rows, "truth": truth,
            "truth_among": any(r["phi_err_deg"] <= cfg.rot_distinct_deg
                               and r["d_err_mm"] <= cfg.echo_distinct_mm for r in rows),
            "features": sorted(feats, key=lambda r: -r["support"]),
            "truth_among_features": any(r["phi_err_deg"] <= cfg.rot_distinct_deg
                                        and r["support"] >= cfg.rot_min_pairs for r in feats)}


def failure_class(dg, cfg=DEFAULT):
    """The class of one diagnosis (module docstring)."""
    a, r = dg["answer"], dg["rotation"]
    if not a["answerable"]:
        if r["fixed"]:
            return "rotation fixed, solve refused: " + (a["reason"] or "?")[:50]
        return ("unanswered: " + (r["class"] or "?")
                + (" / " + r["echo_class"] if r["echo_class"] else ""))
    by = "echoes" if r["echo"] else "features"
    if r["phi_err_deg"] is not None and r["phi_err_deg"] > cfg.rot_distinct_deg:
        return "wrong: φ wrong (%s)" % by
    return "wrong: position wrong, φ right (%s)" % by


# --- every answer, and the wrong ones against the rights of their way ---------------------------

def answer_record(sp, rot, err, sig, cfg=DEFAULT):
    """One scan's answer as ``--answers`` writes it: ``err`` the position error (inf: no
    answer) and ``sig`` its σ_v (nan: none), as ``evaluate`` scores them; the rotation ``rot``
    the one it answered with. Which way the pose was fixed (``answered_by``), the rotation's
    figures (``EVIDENCE_KEYS``), the support and the best distinct alternative's, φ's error, and
    what the answer rests on at its claim (``at_claim``)."""
    answered = math.isfinite(err)
    sigma = sig if sig is not None and math.isfinite(sig) else None
    out = {"answered": answered, "err_mm": round(err, 1) if answered else None,
           "sigma_v_mm": None if sigma is None or not answered else round(sigma, 1),
           "confident_wrong": bool(answered and confident_wrong(err, sigma)),
           "truth_l_mm": round(sp.truth_l_mm, 1), "answered_by": answered_by(rot, cfg),
           "support": round(float(rot.support), 2),
           "alternative_support": round(float(rot.alternative_support), 2),
           "phi_err_deg": None if rot.phi_deg is None
           else round(abs(wrap180(rot.phi_deg - sp.truth_rotation_deg)), 2),
           "reason": None if answered else rot.reason,
           "evidence": _figs(rot.evidence, EVIDENCE_KEYS)}
    chosen = rot.evidence.get("chosen_deg")
    out["chosen_err_deg"] = None if chosen is None else round(abs(wrap180(chosen - sp.truth_rotation_deg)), 2)
    out["at_claim"] = at_claim(sp.target, sp.current, rot, cfg) if answered else None
    return out


def _lead(ev, key, alt):
    a, b = ev.get(key), ev.get(alt)
    return None if a is None else a - (b or 0.0)


#: The figures ``contrast`` weighs, each read off an ``answer_record`` (None where it has none),
#: and which way a wrong answer lies against the rights ("low": under them, as a floor would
#: catch it; "high": over them).
CONTRAST_FIGURES = (
    ("support", "low", lambda a: a["support"]),
    ("echoes laid at the claim", "low", lambda a: (a["at_claim"] or {}).get("echoes_laid")),
    ("edges x chance at the claim", "low", lambda a: (a["at_claim"] or {}).get("edges_x_chance")),
    ("pairs lead", "low", lambda a: (None if a.get("alternative_support") is None
                                     else a["support"] - a["alternative_support"])),
    ("evidence lead", "low", lambda a: _lead(a["evidence"], "evidence", "alternative_evidence")),
    ("echoes' lead", "low", lambda a: _lead(a["evidence"], "echo_inliers", "echo_alternative_inliers")),
    ("claim mm", "high", lambda a: (a["at_claim"] or {}).get("claim_mm")),
    ("sector move mm", "high", lambda a: a["evidence"].get("echo_sector_mm")),
)


def contrast(answers, fail_mm=FAIL_MM):
    """{way: {"rights", "wrong", figures}} over ``answer_record``s: for each way a pose was fixed
    (``answered_by``) that has a confident wrong answer, the answers of that way that are right
    (within ``fail_mm``) and each of the telling figures (``CONTRAST_FIGURES``): the rights' lowest,
    tenth percentile, median and highest, the wrong ones' values, and how many rights lie at or
    beyond the wrong ones' worst (at or under the highest wrong one for a "low" figure, at or over
    the lowest for a "high" one) -- what a floor setting every wrong one apart would cost."""
    ways = defaultdict(list)
    for a in answers:
        if a["answered"]:
            ways[a["answered_by"]].append(a)
    out = {}
    for way, got in sorted(ways.items(), key=lambda kv: str(kv[0])):
        wrong = [a for a in got if a["confident_wrong"]]
        if not wrong:
            continue
        rights = [a for a in got if not a["confident_wrong"] and a["err_mm"] <= fail_mm]
        figs = {}
        for name, side, read in CONTRAST_FIGURES:
            rv = sorted(v for v in (read(a) for a in rights) if v is not None)
            wv = [read(a) for a in wrong]
            known = [v for v in wv if v is not None]
            if not known:
                continue
            worst = max(known) if side == "low" else min(known)
            beyond = sum(1 for v in rv if (v <= worst if side == "low" else v >= worst))
            figs[name] = {"wrong": [None if v is None else round(v, 3) for v in wv],
                          "rights_min": round(rv[0], 3) if rv else None,
                          "rights_p10": round(rv[int(0.1 * (len(rv) - 1))], 3) if rv else None,
                          "rights_median": round(statistics.median(rv), 3) if rv else None,
                          "rights_max": round(rv[-1], 3) if rv else None,
                          "rights_beyond_worst": beyond, "side": side}
        out[str(way)] = {"rights": len(rights), "wrong": len(wrong), "figures": figs,
                         "wrong_answers": ["%s/%s %s" % (a.get("room"), a.get("pair"), a.get("side"))
                                           for a in wrong]}
    return out


#: The baseline bands ``bands`` counts in: (name, from mm): the standard sets' near and far part
#: (``random_scene``'s 300–1500 mm) and the far band ``go`` starts in too (each up to the next).
BANDS_MM = (("0.3–1.0 m", 0.0), ("1.0–1.5 m", 1000.0), ("1.5–2.0 m", 1500.0))


def _band(l_mm):
    return [name for name, lo in BANDS_MM if l_mm >= lo][-1]


def bands(answers):
    """{side: {band: figures}} over ``answer_record``s: per side (changed, twin) and band of the
    true baseline (``BANDS_MM``) the scans, the unanswered, the confident wrong, the share of the
    answers within 2 σ_v (of those with a σ) and the median error (no answer counts as an
    infinite error, as ``evaluate.summarise`` counts it; None when it is one)."""
    groups = defaultdict(list)
    for a in answers:
        groups[(a.get("side") or "changed", _band(a["truth_l_mm"]))].append(a)
    out = defaultdict(dict)
    for (side, band), got in sorted(groups.items()):
        errs = sorted(a["err_mm"] if a["answered"] else math.inf for a in got)
        med = statistics.median(errs)
        sig = [a for a in got if a["answered"] and a["sigma_v_mm"] is not None]
        out[side][band] = {
            "scans": len(got), "unanswered": sum(1 for a in got if not a["answered"]),
            "confident_wrong": sum(1 for a in got if a["confident_wrong"]),
            "within_2sigma": (None if not sig else
                              round(sum(1 for a in sig if a["err_mm"] <= 2 * a["sigma_v_mm"]) / len(sig), 3)),
            "median_mm": None if math.isinf(med) else round(med, 1),
            "confident_wrong_answers": ["%s/%s" % (a.get("room"), a.get("pair")) for a in got
                                        if a["confident_wrong"]]}
    return dict(out)


def format_bands(got):
    lines = ["| side | baseline | scans | unanswered | conf. wrong | ≤2σ | median mm |",
             "|---|---|---|---|---|---|---|"]
    for side, rows in got.items():
        for band, f in rows.items():
            w2 = f["within_2sigma"]
            lines.append("| %s | %s | %d | %d (%.1f %%) | %d%s | %s | %s |" % (
                side, band, f["scans"], f["unanswered"], 100.0 * f["unanswered"] / f["scans"],
                f["confident_wrong"], "".join(" " + w for w in f["confident_wrong_answers"]),
                "—" if w2 is None else "%.0f %%" % (100 * w2),
                "—" if f["median_mm"] is None else "%.1f" % f["median_mm"]))
    return "\n".join(lines)


def format_contrast(con):
    lines = ["| way | figure | wrong | rights: min, p10, median, max | rights at or beyond the wrong |",
             "|---|---|---|---|---|"]
    for way, c in con.items():
        head = "%s (%d wrong: %s; %d right)" % (way, c["wrong"], ", ".join(c["wrong_answers"]), c["rights"])
        for name, f in c["figures"].items():
            lines.append("| %s | %s | %s | %s, %s, %s, %s | %d (%s) |" % (
                head, name, ", ".join("-" if v is None else str(v) for v in f["wrong"]),
                f["rights_min"], f["rights_p10"], f["rights_median"], f["rights_max"],
                f["rights_beyond_worst"], "under" if f["side"] == "low" else "over"))
            head = ""
    return "\n".join(lines)


# --- the changed-world sets ---------------------------------------------------------------------

def _brief(dg):
    """What a twin's diagnosis says in short: how it answered or refused, and what it matched."""
    a, r = dg["answer"], dg["rotation"]
    return {"class": dg["class"] if not a["answerable"] or a.get("err_mm", 0) > FAIL_MM else
            "answered (%s)" % ("echoes" if r["echo"] else "features"),
            "answerable": a["answerable"], "err_mm": a.get("err_mm"),
            "support": r["support"], "echo_inliers": r["evidence"].get("echo_inliers"),
            "given_phi_pairs_used": dg["given_phi"].get("pairs_used"),
            "echo_truth_inliers": (dg["echo_from_truth"] or {}).get("inliers"),
            "honest": dg["honest"]}


def took(sp, twin, dg, tdg):
    """What the change took away between the twin and the changed pair: the current scan's features,
    the feature pairs used with φ given, the share of the echoes laid from the truth."""
    def n(scan):
        f = getattr(scan, "features", None)
        return None if f is None else len(f)
    return {"features": [n(twin.current), n(sp.current)],
            "given_phi_pairs_used": [tdg["given_phi"].get("pairs_used"),
                                     dg["given_phi"].get("pairs_used")],
            "echo_truth_inliers": [(tdg["echo_from_truth"] or {}).get("inliers"),
                                   (dg["echo_from_truth"] or {}).get("inliers")]}


def _job(args):
    """One table job (``changed.table_jobs``' tuple) with the failing changed pairs diagnosed:
    (changed errs, twin errs, [diagnosis])."""
    (room, ks, kind, rooms, mode, cfg, baselines), fail_mm, set_name = args[:3]
    with_twins = len(args) > 3 and args[3]
    twin_failures = len(args) > 4 and args[4]
    with_answers = len(args) > 5 and args[5]
    both = changed.room_changed_pairs(room, ks, kind, rooms, unchanged=True, baselines=baselines)
    ch, tw = changed.evaluate_twins(both, mode, cfg)
    out, answers = [], []
    for i, (sp, twin) in enumerate(both):
        if with_answers:
            for side, p, e in (("changed", sp, ch), ("twin", twin, tw)):
                a = answer_record(p, pair_rotation(p, cfg or DEFAULT), e[mode]["pos"][i],
                                  e[mode]["pos_sigma"][i], cfg or DEFAULT)
                a.update(side=side, set=set_name, room=room, pair=ks[i], kind=kind, rooms=rooms)
                answers.append(a)
        t_err = tw[mode]["pos"][i]
        if twin_failures and not (math.isfinite(t_err) and t_err <= fail_mm):
            tdg = diagnose(twin.target, twin.current, twin.truth_l_mm, twin.truth_alpha_deg,
                           twin.truth_rotation_deg, fail_mm, cfg)
            tdg.update(side="twin", set=set_name, room=room, pair=ks[i], kind=kind, rooms=rooms,
                       changed_err_mm=(None if not math.isfinite(ch[mode]["pos"][i])
                                       else round(ch[mode]["pos"][i], 1)))
            out.append(tdg)
        err = ch[mode]["pos"][i]
        if math.isfinite(err) and err <= fail_mm:
            continue
        dg = diagnose(sp.target, sp.current, sp.truth_l_mm, sp.truth_alpha_deg,
                      sp.truth_rotation_deg, fail_mm, cfg)
        dg.update(side="changed", set=set_name, room=room, pair=ks[i], kind=kind, rooms=rooms,
                  twin_err_mm=(None if not math.isfinite(tw[mode]["pos"][i])
                               else round(tw[mode]["pos"][i], 1)),
                  changes=[c.get("change") for c in (sp.changes or ())])
        if with_twins:
            tdg = diagnose(twin.target, twin.current, twin.truth_l_mm, twin.truth_alpha_deg,
                           twin.truth_rotation_deg, fail_mm, cfg)
            dg["twin"] = _brief(tdg)
            dg["took"] = took(sp, twin, dg, tdg)
        out.append(dg)
    return ch, tw, out, answers


def run_base(base, pairs, workers=1, fail_mm=FAIL_MM, mode="robust", twins=False,
             twin_failures=False, answers=False, baselines=None):
    """The changed sets from room ``base`` on, their failures diagnosed (module docstring); with
    ``answers`` every scan's ``answer_record`` too (``"answers"``); ``baselines``: (lo, hi) mm
    the pairs' baselines are drawn in (None: ``random_scene``'s)."""
    chosen, jobs, owner = changed.table_jobs(mode, changed.rebased(base, pairs, baselines))
    args = [(j, fail_mm, o, twins, twin_failures, answers) for j, o in zip(jobs, owner)]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            results = list(ex.map(_job, args, chunksize=4))
    else:
        results = [_job(a) for a in args]
    table = changed.assemble_table(chosen, owner, [(c, t) for c, t, _, _ in results], mode)
    got = {"base": base, "pairs": pairs, "baselines_mm": baselines, "mode": mode, "fail_mm": fail_mm,
           "table": table,
           "failures": [d for _, _, ds, _ in results for d in ds]}
    if answers:
        got["answers"] = [a for _, _, _, got_a in results for a in got_a]
    return got


def run_scans(folder, fail_mm=FAIL_MM):
    out = []
    for d in sorted(Path(folder).iterdir()):
        if not (d / "case.json").exists():
            continue
        case = json.loads((d / "case.json").read_text())
        t = case["truth"]
        dg = diagnose(load_scan(str(d / "target.json")), load_scan(str(d / "current.json")),
                      t["l_mm"], t["alpha_deg"], t["rotation_deg"], fail_mm)
        dg.update(case=d.name, world=case.get("world"), room=case.get("room"),
                  band=case.get("band"), go=case.get("go"))
        out.append(dg)
    return {"scans": str(folder), "fail_mm": fail_mm, "failures": out}


def _med(values):
    v = [x for x in values if x is not None]
    return None if not v else round(statistics.median(v), 2)


def _among(dg):
    """Where the truth was among the poses the estimate weighed (``poses``): "echoes", "features",
    "both", "neither", or "not known" (a scan without range profiles, or a run saved before)."""
    po = dg.get("poses")
    if not po:
        return "not known"
    return {(True, True): "both", (True, False): "echoes", (False, True): "features",
            (False, False): "neither"}[(bool(po["truth_among"]), bool(po["truth_among_features"]))]


def classes(failures):
    """{class: {"n", "honest": Counter, "sets": Counter, medians of the telling figures}}, the
    biggest first."""
    groups = defaultdict(list)
    for d in failures:
        groups[d["class"]].append(d)
    out = {}
    for cls, ds in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        ev = [d["rotation"]["evidence"] for d in ds]
        out[cls] = {
            "n": len(ds),
            "honest": dict(Counter(d["honest"] for d in ds)),
            "where": dict(Counter((d.get("set") or "%s %s" % (d.get("room"), d.get("band")))
                                  + (" (twin)" if d.get("side") == "twin" else "") for d in ds)),
            "support_med": _med([d["rotation"]["support"] for d in ds]),
            "alt_support_med": _med([d["rotation"]["alternative_support"] for d in ds]),
            "evidence_med": _med([e.get("evidence") for e in ev]),
            "alt_evidence_med": _med([e.get("alternative_evidence") for e in ev]),
            "chosen_err_deg_med": _med([d["rotation"].get("chosen_err_deg") for d in ds]),
            "echo_inliers_med": _med([e.get("echo_inliers") for e in ev]),
            "echo_alt_inliers_med": _med([e.get("echo_alternative_inliers") for e in ev]),
            "given_phi_answered": sum(1 for d in ds if d["given_phi"]["answerable"]),
            "given_phi_pairs_used_med": _med([d["given_phi"].get("pairs_used") for d in ds]),
            "given_phi_err_med": _med([d["given_phi"].get("err_mm") for d in ds]),
            "echo_truth_inliers_med": _med([(d["echo_from_truth"] or {}).get("inliers") for d in ds]),
            "echo_truth_err_med": _med([(d["echo_from_truth"] or {}).get("d_err_mm") for d in ds]),
            "echo_truth_slides": sum(1 for d in ds if (d["echo_from_truth"] or {}).get("slides")),
            "truth_among": dict(Counter(_among(d) for d in ds)),
            "answer_err_med": _med([d["answer"].get("err_mm") for d in ds]),
            "confident_wrong": sum(1 for d in ds if d["answer"].get("confident_wrong")),
        }
        if any("twin" in d for d in ds):
            out[cls]["twins"] = dict(Counter(d["twin"]["class"] for d in ds if "twin" in d))
    return out


def format_classes(cls):
    lines = ["| class | n | honest answer available | truth among the poses weighed | support (alt) "
             "| given φ: answered, pairs, err mm | echoes from truth: laid, err mm, slides | conf. wrong |",
             "|---|---|---|---|---|---|---|---|"]
    for name, c in cls.items():
        lines.append("| %s | %d | %s | %s | %s (%s) | %d, %s, %s | %s, %s, %d | %d |" % (
            name, c["n"], ", ".join("%s %d" % kv for kv in sorted(c["honest"].items())),
            ", ".join("%s %d" % kv for kv in sorted(c.get("truth_among", {}).items())),
            c["support_med"], c["alt_support_med"], c["given_phi_answered"], c["given_phi_pairs_used_med"],
            c["given_phi_err_med"], c["echo_truth_inliers_med"], c["echo_truth_err_med"],
            c["echo_truth_slides"], c["confident_wrong"]))
    twins = [(name, c["twins"]) for name, c in cls.items() if "twins" in c]
    if twins:
        lines += ["", "| class | the unchanged twins of its pairs |", "|---|---|"]
        lines += ["| %s | %s |" % (name, ", ".join("%s %d" % kv for kv in sorted(t.items(), key=lambda kv: -kv[1])))
                  for name, t in twins]
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="see the module docstring (tools/changed_failures.py)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--base", type=int, metavar="ROOM", help="the changed sets from room ROOM on")
    g.add_argument("--scans", metavar="DIR", help="the cases tools/go_scans.py --dump wrote")
    g.add_argument("--classes", nargs="+", metavar="JSON",
                   help="count the classes of saved --json runs")
    g.add_argument("--contrast", nargs="+", metavar="JSONL",
                   help="each way's confident wrong answers against its right ones, from saved"
                        " --answers files")
    g.add_argument("--bands", nargs="+", metavar="JSONL",
                   help="the figures by baseline band (0.3-1.0, 1.0-1.5, 1.5-2.0 m), from saved"
                        " --answers files")
    p.add_argument("--pairs", type=int, default=60, help="--base: pairs per set (default 60)")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument("--fail-mm", type=float, default=FAIL_MM,
                   help="an answer off by more fails (default 40)")
    p.add_argument("--twins", action="store_true",
                   help="--base: diagnose each failing pair's unchanged twin too (its class, and"
                        " what the change took away: features, pairs with φ given, echoes laid)")
    p.add_argument("--twin-failures", action="store_true",
                   help="--base: diagnose the unchanged twins that fail on their own too")
    p.add_argument("--answers", metavar="FILE",
                   help="--base: write every scan's answer (changed pairs and twins), one JSON line"
                        " each, and end with each way's wrong answers against its right ones")
    p.add_argument("--baselines", metavar="LO:HI",
                   help="--base: the pairs' baselines drawn in [LO, HI] mm (default 300:1500)")
    p.add_argument("--json", action="store_true", help="print everything as JSON")
    args = p.parse_args(argv)
    for flag, on in (("--twins", args.twins), ("--twin-failures", args.twin_failures),
                     ("--answers", args.answers), ("--baselines", args.baselines)):
        if on and args.base is None:
            why = {"--answers": "the answers are the changed sets' runs",
                   "--baselines": "the bounds are the rendered sets' own"}.get(
                       flag, "the twins are rendered with the changed sets")
            print("error: %s needs --base (%s)" % (flag, why), file=sys.stderr)
            return 2
    try:
        baselines = changed.baseline_bounds(args.baselines)
    except BadInput as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    if args.contrast or args.bands:
        answers = []
        for f in args.contrast or args.bands:
            try:
                answers.extend(json.loads(line) for line in Path(f).read_text().splitlines() if line.strip())
            except (OSError, ValueError) as exc:
                print("error: %s: not a saved --answers file (%s)" % (f, exc), file=sys.stderr)
                return 2
        if any(not isinstance(a, dict) or "answered_by" not in a for a in answers):
            print("error: %s: not a saved --answers file (a line without answered_by)"
                  % " ".join(args.contrast or args.bands), file=sys.stderr)
            return 2
        if args.bands:
            got = bands(answers)
            print(json.dumps({"bands": got}) if args.json else format_bands(got))
            return 0
        con = contrast(answers, args.fail_mm)
        print(json.dumps({"contrast": con}) if args.json else (
            format_contrast(con) if con else "no confident wrong answer in %d answers" % len(answers)))
        return 0
    if args.answers:
        try:
            Path(args.answers).write_text("")
        except OSError as exc:
            print("error: --answers %s: cannot write (%s)" % (args.answers, exc), file=sys.stderr)
            return 2
    if args.classes:
        fails = []
        for f in args.classes:
            try:
                fails.extend(json.loads(Path(f).read_text())["failures"])
            except (OSError, ValueError, KeyError) as exc:
                print("error: %s: not a saved run (%s)" % (f, exc), file=sys.stderr)
                return 2
        got = {"failures": fails}
    elif args.scans:
        if not os.path.isdir(args.scans):
            print("error: %s: not a directory" % args.scans, file=sys.stderr)
            return 2
        got = run_scans(args.scans, args.fail_mm)
    else:
        last = args.base + 4000 + 5 * args.pairs
        if args.base < HELD_OUT[1] and last >= HELD_OUT[0]:
            print("error: rooms %d-%d are kept for the next held-out check"
                  % (HELD_OUT[0], HELD_OUT[1] - 1), file=sys.stderr)
            return 2
        if args.pairs < 1 or args.workers < 1:
            print("error: --pairs and --workers must be at least 1", file=sys.stderr)
            return 2
        got = run_base(args.base, args.pairs, args.workers, args.fail_mm, twins=args.twins,
                       twin_failures=args.twin_failures, answers=bool(args.answers),
                       baselines=baselines)
    if args.answers:
        answers = got.pop("answers")
        Path(args.answers).write_text("".join(json.dumps(a) + "\n" for a in answers))
        got["contrast"] = contrast(answers, args.fail_mm)
        got["bands"] = bands(answers)
    got["classes"] = classes(got["failures"])
    if args.json:
        print(json.dumps(got))
        return 0
    if "table" in got:
        print(changed.format_table(got["table"]))
    print(format_classes(got["classes"]))
    if "bands" in got:
        print()
        print(format_bands(got["bands"]))
    if "contrast" in got:
        print()
        print(format_contrast(got["contrast"]) if got["contrast"] else "no confident wrong answer")
    return 0


if __name__ == "__main__":
    sys.exit(main())
