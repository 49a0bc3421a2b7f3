"""Why ``go``'s trials miss: every step and scan of ``tools/go_trials.py changed`` kept, and the
misses sorted by what would have got home.

    .venv/bin/python tools/go_misses.py capture run.json                  # seed 1, 4 starts x 15 worlds
    .venv/bin/python tools/go_misses.py capture s11.json --seed 11 --world-seed 70300
    .venv/bin/python tools/go_misses.py classify run.json s11.json        # the misses of both, by class
    .venv/bin/python tools/go_misses.py classify run.json --json --workers 2
    .venv/bin/python tools/go_misses.py classify run.json --diagnose    # each scan of a miss diagnosed
    .venv/bin/python tools/go_misses.py compare before.json after.json  # runs whose outcome changed
    .venv/bin/python tools/go_misses.py joint run.json s11.json --workers 2  # two-scan answers replayed

``capture OUT``: the trials ``tools/go_trials.py changed`` runs (``go_trials.run``: the shipped
changed worlds and ``--generated`` generated ones, ``--trials`` starts in each, the same seeds,
the same loop), written to ``OUT`` as go_trials' ``--json`` summary with one more key, ``runs``:
for each trial, in ``trials_detail``'s order, what ``homing.home_to`` returned
(``HomingRun.as_dict()``: every step's answer, true pose, move and doubt), the scan of every step
(``scan_docs``, omniscan/1 documents, the first one the scan ``go``'s first check took) and the
place's scan (``target``) -- or None for a trial whose first check refused (not near). The scans
are the boards' own, so every step can be solved again exactly (``homing solve``).

``classify CAPTURE...``: for every trial that did not get home (``go_trials.outcome``, within the
capture's ``within_mm`` in at most ``max_scans`` scans), a class --

* ``never answered``, split by the exploratory moves' directions against the true way home from
  where each was made (within 90° of it or farther: ``<=90`` / ``>90`` for the first and second);
* ``had a right answer``: some scan's answer lay within ``--right-mm`` (default 50 mm) of the
  truth, with the fewest pairs such an answer had -- answers the loop did not drive home on;
* ``answers all wrong``: it had answers, none within ``--right-mm``;
* ``blocked``, ``not near``, ``late``, ``false arrival``, ``step limit``: go_trials' outcomes --

the worlds that lose trials (a room where nothing answers loses every start far out), and two tables of where the loop looks when nothing answers. ``first scans``: every trial's first
scan with no answer, solved again as ``home_to`` solves it, and the directions it could explore
in against the true way home (the scan's frame): the loop's own choice (``likely_heading``, else
``middle_heading``, else ``echo_heading``: ``homing.GUESS_ORDER``, as ``home_to`` takes them), each of the three alone,
and the freest direction (``explore_heading`` with no preference). ``second moves``: the trials
whose first two scans had no answer: the second exploratory move made, the second scan's own
choice (``homing.AFTER_MOVE_ORDER``: the middle, else the echoes' best pose) with the way back allowed (``home_to`` keeps a move EXPLORE_AVOID_DEG off the way the last
one came), whether that choice lay within it, and the way back itself. A direction "within 30°"
points home; "> 90°" leads away. Both tables count directions, not arrivals: whether a move that
way then answers needs the scan from there.

Then the exploratory moves made after the run had driven on an answer: the way explored against
the way that answer, moved by the robot's moves since (the true poses standing in for dead
reckoning), says home lies. With ``--diagnose`` every scan of a never-answered miss is diagnosed
as ``tools/changed_failures.py`` diagnoses a failing pair (``diagnose``: its class, and whether
an honest answer could be built from it -- the features with the true φ given, or the echoes
laid from the true pose): a run none of whose scans holds one can only be helped by where it goes.

``compare A B``: two captures of the same trials (the same seeds, another loop): every trial
whose outcome or class changed, with each step of both runs side by side (answer, its true
distance, pairs, the move and what it went towards), and the arrivals of each.

``joint CAPTURE...``: the loop's evidence from two scans (``homing.joint_pose``,
``JointPose.accepted``, ``joint_answer``) replayed on every scan where ``home_to`` would try it --
the scan before it was an exploratory move of at least CONFIRM_MIN_TRAVEL_MM, no answer had been
driven on before, and the scan alone gives nothing to act on (``choose_answer`` refuses it with no
guess, not arriving, no ``weak_step``) -- with what it says against the truth: accepted right
(within ``--right-mm``), accepted wrong (beyond 100 mm: a step the loop would drive on a
confident wrong answer when its σ is small), and the refusals by reason. The replay uses the
installed ``homing``: run it on the loop whose rule is to be checked.

Captures written by other scripts in the same form (a go_trials summary plus ``runs``) classify
the same. ``--workers`` processes for the re-solving (default 1). Exit status 0; 2 on bad input
(a file that is not a capture, bad numbers).
"""

import argparse
import json
import math
import os
import re
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import go_trials  # noqa: E402  (tools/go_trials.py: the trials themselves)

from omnihoming import homing  # noqa: E402
from omnihoming.method.geometry import wrap180  # noqa: E402
from omnihoming.method.solve import solve  # noqa: E402
from omnihoming.report import scan_truth  # noqa: E402
from omnihoming.scanfile import parse_scan, scan_to_doc  # noqa: E402

RIGHT_MM = 50.0
#: The directions' limits of the tables, degrees off the true way home.
TOWARDS_DEG, AWAY_DEG = 30.0, 90.0


class BadCapture(ValueError):
    pass


# --- capture ------------------------------------------------------------------------------------

@contextmanager
def _kept(runs):
    """While inside: every ``home_to`` of go_trials keeps its HomingRun, its scans and the place's
    scan in ``runs`` (the first scan is go_trials' own ``take_scan``; the loop's later ones are
    ``homing``'s)."""
    scans = []
    real_first, real_loop, real_home_to = go_trials.take_scan, homing.take_scan, go_trials.home_to

    def first(dev, **kw):  # the place's scan, or a trial's first: a new list either way
        got = real_first(dev, **kw)
        scans[:] = [scan_to_doc(got[0])]
        return got

    def later(dev, **kw):
        got = real_loop(dev, **kw)
        scans.append(scan_to_doc(got[0]))
        return got

    def kept_home_to(dev, name, target_scan, mover, **kw):
        run = real_home_to(dev, name, target_scan, mover, **kw)
        d = run.as_dict()
        d["scan_docs"] = list(scans[-len(run.steps):]) if run.steps else []
        d["target"] = scan_to_doc(target_scan)
        runs.append(d)
        return run

    go_trials.take_scan, homing.take_scan, go_trials.home_to = first, later, kept_home_to
    try:
        yield
    finally:
        go_trials.take_scan, homing.take_scan, go_trials.home_to = real_first, real_loop, real_home_to


def capture(trials=None, seed=1, generated=10, world_seed=go_trials.GENERATED_SEED,
            explore=go_trials.EXPLORE_MOVES, explore_mm=go_trials.EXPLORE_MM, scans=4, say=print):
    """go_trials' ``changed`` summary with ``runs`` (the module docstring)."""
    runs = []
    with _kept(runs):
        summary = go_trials.run("changed", trials, seed, scans=scans, generated=generated,
                                explore=explore, explore_mm=explore_mm, world_seed=world_seed,
                                say=say)
    # a trial's run is the one that started where it started (a trial not near has none)
    by_start = {}
    for r in runs:
        p = r["steps"][0].get("pose") if r["steps"] else None
        if p is not None:
            by_start[(round(p["x_mm"]), round(p["y_mm"]))] = r
    summary["runs"] = [None if row.get("not_near") else by_start.get(tuple(row["start"][:2]))
                       for row in summary["trials_detail"]]
    return summary


# --- compare and joint ------------------------------------------------------------------------------

def _step_text(s):
    if s is None:
        return "-"
    return "%s, %s pairs, truth %s mm; %s" % (
        "no answer" if not s["answerable"] else "says %.0f mm" % s["l_mm"],
        s["uncertainty"].get("pairs_used"), s.get("true_distance_mm"),
        "stays" if not s["moved_mm"] else "%s %.0f mm at %s°%s" % (
            "explored" if s["explore"] else "drove", s["moved_mm"], s["turn_deg"],
            "" if not s.get("explore_towards") else " towards " + s["explore_towards"]))


def compare(a, b):
    """The trials whose outcome or class differs between captures ``a`` and ``b`` (dicts as
    ``load_capture`` gives) of the same trials: [{"trial", "world", "start_mm", "a", "b",
    "steps": [(a's, b's)]}], and the arrivals of each."""
    if len(a["trials_detail"]) != len(b["trials_detail"]):
        raise BadCapture("the captures hold %d and %d trials: not the same trials"
                         % (len(a["trials_detail"]), len(b["trials_detail"])))
    out = []
    home = [0, 0]
    for i, (ta, tb, ra, rb) in enumerate(zip(a["trials_detail"], b["trials_detail"], a["runs"],
                                             b["runs"])):
        if ta["start"] != tb["start"]:
            raise BadCapture("trial %d starts at %s in one and %s in the other: not the same trials"
                             % (i + 1, ta["start"], tb["start"]))
        got = [miss_class(ta, ra, a["within_mm"], a["max_scans"]),
               miss_class(tb, rb, b["within_mm"], b["max_scans"])]
        home[0] += got[0][0] == "home"
        home[1] += got[1][0] == "home"
        if got[0] == got[1]:
            continue
        sa, sb = (ra or {}).get("steps", []), (rb or {}).get("steps", [])
        out.append({"trial": i + 1, "world": ta["world"], "start_mm": ta["start_mm"],
                    "a": got[0][1] or "home", "b": got[1][1] or "home",
                    "steps": [(_step_text(sa[k] if k < len(sa) else None),
                               _step_text(sb[k] if k < len(sb) else None))
                              for k in range(max(len(sa), len(sb)))]})
    return {"home": home, "trials": len(a["trials_detail"]), "changed": out}


def format_compare(got):
    lines = ["%d trials: home %d in the first capture, %d in the second; %d changed" % (
        got["trials"], got["home"][0], got["home"][1], len(got["changed"]))]
    for c in got["changed"]:
        lines.append("- #%d %s (%d mm): %s -> %s" % (c["trial"], c["world"], c["start_mm"], c["a"],
                                                    c["b"]))
        for k, (x, y) in enumerate(c["steps"]):
            lines.append("    scan %d: %s\n            %s" % (k + 1, x, y))
    return "\n".join(lines)


def _joint_job(job):
    """``homing.joint_pose`` of one scan and the scan before it, against the truth (a worker's call)."""
    target_doc, before_doc, doc, heading, moved = job
    target = parse_scan(target_doc, path="target")
    s1, s2 = parse_scan(before_doc, path="scan before"), parse_scan(doc, path="scan")
    sol2 = solve(target, s2, mode=homing.DEFAULT_MODE, details=False)
    _sol, arriving, ok, _why, _check = homing.choose_answer(target, s2, sol2, None,
                                                            homing.DEFAULT_MODE, 20.0)
    if ok or arriving or homing.weak_step(sol2) is not None:
        return None  # the scan alone gives the loop something to act on
    sol1 = solve(target, s1, mode=homing.DEFAULT_MODE, details=False)
    before = homing.Before(s1, sol1, heading, moved, True)
    got = homing.joint_pose(target, s2, before, sol2)
    if got is None:
        return {"accepted": False, "why": "no joint pose"}
    accepted, why = got.accepted()
    out = {"accepted": bool(accepted), "why": why, "share": _r(got.fit.inliers, 3),
           "lead": _r(got.lead, 3), "edges": [_r(e, 3) for e in got.edges]}
    if accepted:
        ans, why = homing.joint_answer(target, s2, before, sol2)
        if ans is None:
            out.update(accepted=False, why=why)
            return out
        step = {"answerable": True, "l_mm": ans.l_mm, "alpha_deg": ans.alpha_deg}
        truth = scan_truth(target, s2)
        step["true_distance_mm"], step["true_alpha_deg"] = truth
        out.update(l_mm=_r(ans.l_mm, 1), error_mm=_r(answer_error_mm(step), 1),
                   l_sigma_mm=_r(ans.uncertainty.get("l_sigma_mm"), 1))
    return out


def joint(captures, workers=1, right_mm=RIGHT_MM):
    """The two-scan evidence replayed where the loop would try it (the module docstring):
    {"scans": n tried, "accepted", "right", "wrong", "refused": {reason: n}, "cases": [...]}."""
    jobs, where = [], []
    for cap in captures:
        for i, (row, run) in enumerate(zip(cap["trials_detail"], cap["runs"])):
            if run is None:
                continue
            st, docs = run["steps"], run.get("scan_docs") or []
            for k in range(min(len(st), len(docs)) - 1):
                s = st[k]
                driven = any(not p["explore"] and p["moved_mm"] for p in st[:k + 1])
                if (not s["explore"] or s["turn_deg"] is None or driven
                        or (s["moved_mm"] or 0.0) < homing.CONFIRM_MIN_TRAVEL_MM):
                    continue
                jobs.append((run["target"], docs[k], docs[k + 1], s["turn_deg"], s["moved_mm"]))
                where.append({"world": row["world"], "trial": i + 1, "scan": k + 2,
                              "outcome": miss_class(row, run, cap["within_mm"], cap["max_scans"])[0]})
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            got = list(ex.map(_joint_job, jobs, chunksize=1))
    else:
        got = [_joint_job(j) for j in jobs]
    cases = [dict(w, **g) for w, g in zip(where, got) if g is not None]
    acc = [c for c in cases if c["accepted"]]
    # the reasons' words, their figures left out ("lay at best 44 %" and "… 49 %" are one reason)
    refused = Counter(re.sub(r"[\d.]+", "N", (c["why"] or "").split(" (")[0])
                      for c in cases if not c["accepted"])
    return {"scans": len(cases), "accepted": len(acc),
            "right": sum(1 for c in acc if c["error_mm"] is not None and c["error_mm"] <= right_mm),
            "wrong": sum(1 for c in acc if c["error_mm"] is not None and c["error_mm"] > 100.0),
            "refused": dict(refused.most_common()), "cases": acc}


def format_joint(got):
    lines = ["Two-scan evidence where the loop would try it: %d scans, %d accepted: %d right, %d wrong"
             " (> 100 mm)" % (got["scans"], got["accepted"], got["right"], got["wrong"])]
    for c in got["cases"]:
        lines.append("- %s #%d scan %d (%s): says %s mm, %s mm off, σ_l %s; share %s, lead %s,"
                     " edges %s" % (c["world"], c["trial"], c["scan"], c["outcome"], c["l_mm"],
                                    c["error_mm"], c["l_sigma_mm"], c["share"], c["lead"],
                                    "/".join(str(e) for e in c["edges"])))
    lines += ["Refused: " + "; ".join("%s %d" % kv for kv in got["refused"].items())]
    return "\n".join(lines)


# --- classify -----------------------------------------------------------------------------------

def load_capture(path):
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise BadCapture("%s: cannot be read as JSON (%s)" % (path, exc))
    if not isinstance(d, dict) or "trials_detail" not in d or "runs" not in d:
        raise BadCapture("%s: not a capture (a go_trials summary with 'runs'; write one with"
                         " 'tools/go_misses.py capture')" % path)
    if len(d["runs"]) != len(d["trials_detail"]):
        raise BadCapture("%s: %d runs for %d trials" % (path, len(d["runs"]), len(d["trials_detail"])))
    return d


def _home_way(step, target_xy):
    """The true way home from where ``step``'s scan was taken, in that scan's frame (degrees)."""
    p = step["pose"]
    return (math.degrees(math.atan2(target_xy[1] - p["y_mm"], target_xy[0] - p["x_mm"]))
            - p["heading_deg"]) % 360.0


def _off(way, home):
    return None if way is None else abs(wrap180(way - home))


def answer_error_mm(step):
    """The distance between a step's answer and the truth (both C − T in the target's frame)."""
    if not step["answerable"] or step.get("true_distance_mm") is None:
        return None
    if step.get("true_alpha_deg") is None:  # at the place itself
        return step["l_mm"]
    t = math.radians(step["true_alpha_deg"])
    a = math.radians(step["alpha_deg"]) if step["alpha_deg"] is not None else t
    return math.hypot(step["l_mm"] * math.cos(a) - step["true_distance_mm"] * math.cos(t),
                      step["l_mm"] * math.sin(a) - step["true_distance_mm"] * math.sin(t))


def miss_class(row, run, within, max_scans, right_mm=RIGHT_MM):
    """(go_trials' outcome, the class of the module docstring or None for a trial that got home)."""
    got = go_trials.outcome(row, within, max_scans)
    if got == "home":
        return got, None
    if run is None or got in ("blocked", "not near", "late", "false arrival"):
        return got, got
    target_xy = _target_xy(run)
    errs = [(answer_error_mm(s), s["uncertainty"].get("pairs_used")) for s in run["steps"]]
    errs = [(e, n) for e, n in errs if e is not None]
    if not errs:
        offs = [_off(s["turn_deg"] % 360.0, _home_way(s, target_xy)) for s in run["steps"]
                if s["explore"] and s["turn_deg"] is not None]
        ways = "/".join("<=90" if o <= AWAY_DEG else ">90" for o in offs[:2]) or "none"
        return got, "never answered; exploratory moves %s off the way home" % ways
    right = [n for e, n in errs if e <= right_mm]
    if right:
        return got, "had a right answer (fewest pairs: %s), not driven home" % min(
            (n for n in right if n is not None), default="?")
    return got, "answers all wrong (> %.0f mm)" % right_mm


def _target_xy(run):
    pose = run["target"].get("meta", {}).get("pose") or {}
    if "x_mm" not in pose:
        raise BadCapture("a run's place scan carries no true pose (meta.pose): not a virtual board's")
    return float(pose["x_mm"]), float(pose["y_mm"])


def _scan_ways(job):
    """The directions a scan with no answer could explore in (a worker's call)."""
    target_doc, doc, back = job
    target, current = parse_scan(target_doc, path="target"), parse_scan(doc, path="scan")
    sol = solve(target, current, mode=homing.DEFAULT_MODE, details=False)
    if sol.answerable:
        return None
    likely = homing.likely_heading(target, current, sol, homing.DEFAULT_MODE)
    echo = homing.echo_heading(target, current, sol)
    middle = homing.middle_heading(current)
    ways = {homing.TOWARDS_ROTATION: likely, homing.TOWARDS_ECHOES: echo, homing.TOWARDS_MIDDLE: middle}
    order = homing.GUESS_ORDER if back is None else homing.AFTER_MOVE_ORDER  # as home_to takes them
    chain = next((ways[k] for k in order if ways[k] is not None), None)
    free = homing.explore_heading(current, homing.EXPLORE_MM)
    out = {"loop's choice": chain, "likely": likely, "echoes": echo, "middle": middle,
           "freest": None if free is None else free[0]}
    if back is not None:
        out["within the way back"] = (chain is not None
                                      and abs(wrap180(chain - back)) < homing.EXPLORE_AVOID_DEG)
    return out


def _after_driven(steps, home_way, got_home):
    """The exploratory moves a run made after it had driven on an answer: the way explored and the
    way home that answer gives from there (its home, moved by the robot's moves since: the true
    poses stand in for dead reckoning), both against the true way home."""
    out, home_xy = [], None
    for s, way in zip(steps, home_way):
        p = s["pose"]
        if s["explore"] and home_xy is not None and s["turn_deg"] is not None:
            kept = (math.degrees(math.atan2(home_xy[1] - p["y_mm"], home_xy[0] - p["x_mm"]))
                    - p["heading_deg"]) % 360.0
            out.append({"home": got_home, "scan": s["step"], "answered": s["answerable"],
                        "made_off": _r(_off(s["turn_deg"] % 360.0, way)),
                        "driven_answer_off": _r(_off(kept, way))})
        if (s["answerable"] and not s["explore"] and s["moved_mm"]
                and s["home_heading_deg"] is not None):
            a = math.radians(p["heading_deg"] + s["home_heading_deg"])
            home_xy = (p["x_mm"] + s["l_mm"] * math.cos(a), p["y_mm"] + s["l_mm"] * math.sin(a))
    return out


def _diagnosed(job):
    """``tools/changed_failures.diagnose`` of one scan of a run against its place's scan."""
    from changed_failures import diagnose
    from omnihoming.method.geometry import truth_from_places

    target_doc, doc = job
    target, current = parse_scan(target_doc, path="target"), parse_scan(doc, path="scan")
    x, y, heading = current.true_pose()
    l_mm, alpha = truth_from_places(target.true_position_mm(), (x, y))
    got = diagnose(target, current, l_mm, alpha, heading)
    return {"class": got["class"], "honest": got["honest"]}


def classify(captures, workers=1, right_mm=RIGHT_MM, diagnose_scans=False):
    """{"trials", "home", "classes": {class: n}, "misses": [...], "first_scans": table rows,
    "second_moves", "after_driven": figures} over the captures (dicts as ``load_capture``
    gives); with ``diagnose_scans`` each scan of a never-answered miss diagnosed too (its
    ``diagnosis``)."""
    misses, classes_, n, home = [], Counter(), 0, 0
    worlds = {}  # world -> [trials, home]
    first_jobs, second_jobs, after, diag_jobs = [], [], [], []
    for cap in captures:
        within, max_scans = cap.get("within_mm", 50.0), cap.get("max_scans", 4)
        for i, (row, run) in enumerate(zip(cap["trials_detail"], cap["runs"])):
            n += 1
            got, cls = miss_class(row, run, within, max_scans, right_mm)
            w = worlds.setdefault(row["world"], [0, 0])
            w[0] += 1
            if cls is None:
                home += 1
                w[1] += 1
            else:
                classes_[cls] += 1
            if run is None or not run.get("scan_docs"):
                if cls is not None:
                    misses.append({"trial": i, "world": row["world"], "start_mm": row["start_mm"],
                                   "outcome": got, "class": cls, "steps": []})
                continue
            target_xy = _target_xy(run)
            steps = run["steps"]
            if cls is not None:
                misses.append({
                    "trial": i, "world": row["world"], "start_mm": row["start_mm"], "outcome": got,
                    "class": cls, "reason": row.get("reason"),
                    "steps": [{"scan": s["step"], "from_home_mm": s.get("true_distance_mm"),
                               "answer_error_mm": _r(answer_error_mm(s)),
                               "pairs": s["uncertainty"].get("pairs_used"),
                               "explore": s["explore"], "moved_mm": s["moved_mm"],
                               "move_off_home_deg": _r(_off(None if s["turn_deg"] is None
                                                            else s["turn_deg"] % 360.0,
                                                            _home_way(s, target_xy)))}
                              for s in steps]})
            home_way = [_home_way(s, target_xy) for s in steps]
            after.extend(_after_driven(steps, home_way, cls is None))
            if diagnose_scans and cls is not None and cls.startswith("never answered"):
                diag_jobs.extend(((run["target"], doc), (len(misses) - 1, k))
                                 for k, doc in enumerate(run["scan_docs"]))
            if not steps[0]["answerable"]:
                first_jobs.append(((run["target"], run["scan_docs"][0], None), home_way[0],
                                   cls is None))
            if (len(steps) >= 2 and len(run["scan_docs"]) >= 2 and not steps[0]["answerable"]
                    and steps[0]["explore"] and not steps[1]["answerable"]):
                made = None if steps[1]["turn_deg"] is None else steps[1]["turn_deg"] % 360.0
                second_jobs.append(((run["target"], run["scan_docs"][1], 180.0), home_way[1],
                                    cls is None, made))
    jobs = [j[0] for j in first_jobs] + [j[0] for j in second_jobs]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            ways = list(ex.map(_scan_ways, jobs, chunksize=2))
            diags = list(ex.map(_diagnosed, [j for j, _ in diag_jobs], chunksize=2))
    else:
        ways = [_scan_ways(j) for j in jobs]
        diags = [_diagnosed(j) for j, _ in diag_jobs]
    for got, (_j, (m, k)) in zip(diags, diag_jobs):
        misses[m]["steps"][k]["diagnosis"] = got
    first_ways, second_ways = ways[:len(first_jobs)], ways[len(first_jobs):]
    rules = ("loop's choice", "likely", "echoes", "middle", "freest")
    first = []
    for rule in rules:
        offs = [_off(w[rule], way) for w, (_j, way, _h) in zip(first_ways, first_jobs)
                if w is not None]
        offs = [o for o in offs if o is not None]
        first.append({"rule": rule, "scans": sum(1 for w in first_ways if w is not None),
                      "has_one": len(offs), "towards": sum(o <= TOWARDS_DEG for o in offs),
                      "within_60": sum(o <= 60.0 for o in offs), "away": sum(o > AWAY_DEG for o in offs)})
    second = []
    for w, (_j, way, got_home, made) in zip(second_ways, second_jobs):
        if w is None:
            continue
        second.append({"home": got_home, "made_off": _r(_off(made, way)),
                       "own_off": _r(_off(w["loop's choice"], way)),
                       "own_within_way_back": w["within the way back"],
                       "way_back_off": _r(_off(180.0, way))})
    return {"trials": n, "home": home, "classes": dict(classes_.most_common()), "misses": misses,
            "first_scans": first, "second_moves": second, "after_driven": after,
            "worlds": {k: {"trials": t, "home": h} for k, (t, h) in sorted(worlds.items())}}


def _r(v, nd=1):
    return None if v is None else round(float(v), nd)


def format_report(got):
    lines = ["%d trials, %d home; the misses by class:" % (got["trials"], got["home"]),
             "| class | trials |", "|---|---|"]
    lines += ["| %s | %d |" % kv for kv in got["classes"].items()]
    losing = sorted(((v["trials"] - v["home"], k, v) for k, v in got["worlds"].items()
                     if v["trials"] > v["home"]), key=lambda x: (-x[0], x[1]))
    lines += ["", "The worlds that lose trials: " + ("; ".join(
        "%s %d of %d" % (k, m, v["trials"]) for m, k, v in losing) or "none")]
    lines += ["", "First scans with no answer (%d): where each rule would explore, against the true"
              " way home" % (got["first_scans"][0]["scans"] if got["first_scans"] else 0),
              "| rule | has a direction | within %.0f° | within 60° | more than %.0f° off |"
              % (TOWARDS_DEG, AWAY_DEG), "|---|---|---|---|---|"]
    lines += ["| %(rule)s | %(has_one)d | %(towards)d | %(within_60)d | %(away)d |" % r
              for r in got["first_scans"]]
    sec = got["second_moves"]
    lines += ["", "Second moves (first two scans with no answer: %d trials)" % len(sec),
              "| trials | the move made: within %.0f° / more than %.0f° off | the second scan's own"
              " choice: within / more than | of which within the way back (within / all) | the way"
              " back: within %.0f° / 90° |" % (TOWARDS_DEG, AWAY_DEG, TOWARDS_DEG),
              "|---|---|---|---|---|"]
    for name, rows in (("missed", [s for s in sec if not s["home"]]),
                       ("home", [s for s in sec if s["home"]])):
        def cnt(key, test):
            return sum(1 for s in rows if s[key] is not None and test(s[key]))
        lines.append("| %s: %d | %d / %d | %d / %d | %d / %d | %d / %d |" % (
            name, len(rows), cnt("made_off", lambda o: o <= TOWARDS_DEG),
            cnt("made_off", lambda o: o > AWAY_DEG), cnt("own_off", lambda o: o <= TOWARDS_DEG),
            cnt("own_off", lambda o: o > AWAY_DEG),
            sum(1 for s in rows if s["own_within_way_back"] and s["own_off"] is not None
                and s["own_off"] <= TOWARDS_DEG),
            sum(1 for s in rows if s["own_within_way_back"]),
            cnt("way_back_off", lambda o: o <= TOWARDS_DEG),
            cnt("way_back_off", lambda o: o <= AWAY_DEG)))
    aft = got["after_driven"]
    lines += ["", "Exploratory moves after an answer was driven on: %d (%d in runs that missed)"
              % (len(aft), sum(1 for a in aft if not a["home"])),
              "| run | scan | the move made, off the way home | the driven answer's way home, off it |",
              "|---|---|---|---|"]
    lines += ["| %s | %d | %s° | %s° |" % ("home" if a["home"] else "missed", a["scan"], a["made_off"],
                                           a["driven_answer_off"]) for a in aft]
    diagnosed = [(m, [s.get("diagnosis") for s in m["steps"]]) for m in got["misses"]
                 if any(s.get("diagnosis") for s in m["steps"])]
    if diagnosed:
        honest = Counter(d["honest"] for _m, ds in diagnosed for d in ds if d)
        lines += ["", "Never-answered misses diagnosed scan by scan (tools/changed_failures.diagnose):"
                  " %d runs; an honest answer in some scan in %d (from the echoes alone in %d);"
                  " scans by what an honest answer could be built from: %s" % (
                      len(diagnosed),
                      sum(1 for _m, ds in diagnosed if any(d and d["honest"] != "none" for d in ds)),
                      sum(1 for _m, ds in diagnosed if any(d and "echoes" in d["honest"] for d in ds)),
                      ", ".join("%s %d" % kv for kv in honest.most_common()))]
    lines += ["", "The misses (scan: metres from home, answer's error mm / pairs, the move's angle"
              " off the way home):"]
    for m in got["misses"]:
        trace = "; ".join("%d: %.2f m, %s%s" % (
            s["scan"], (s["from_home_mm"] or 0.0) / 1000.0,
            ("no answer" + ("" if not s.get("diagnosis") else " (honest: %s)"
                            % s["diagnosis"]["honest"])) if s["answer_error_mm"] is None
            else "%.0f mm / %s" % (s["answer_error_mm"], s["pairs"]),
            "" if s["move_off_home_deg"] is None or not s["moved_mm"] else ", %s %.0f mm %.0f°" % (
                "explored" if s["explore"] else "drove", s["moved_mm"], s["move_off_home_deg"]))
            for s in m["steps"])
        lines.append("- %s #%d (%d mm): %s — %s" % (m["world"], m["trial"], m["start_mm"],
                                                     m["class"], trace))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="see the module docstring (tools/go_misses.py)")
    sub = p.add_subparsers(dest="what", required=True)
    c = sub.add_parser("capture", help="run go_trials' changed trials, keeping every step and scan")
    c.add_argument("out", help="the capture file to write (JSON)")
    c.add_argument("--trials", type=int, default=4, help="starts per world (default 4)")
    c.add_argument("--generated", type=int, default=10,
                   help="generated changed worlds besides the shipped ones (default 10)")
    c.add_argument("--seed", type=int, default=1, help="go_trials' --seed (default 1)")
    c.add_argument("--world-seed", type=int, default=go_trials.GENERATED_SEED,
                   help="go_trials' --world-seed (default %d)" % go_trials.GENERATED_SEED)
    c.add_argument("--explore", type=int, default=go_trials.EXPLORE_MOVES,
                   help="exploratory moves a run may make (default %d)" % go_trials.EXPLORE_MOVES)
    c.add_argument("--explore-mm", type=float, default=go_trials.EXPLORE_MM,
                   help="length of an exploratory move (default %g)" % go_trials.EXPLORE_MM)
    c.add_argument("--scans", type=int, default=4, help="count arrivals in this many scans (default 4)")
    k = sub.add_parser("classify", help="the misses of captures, by class, and where the loop looked")
    k.add_argument("captures", nargs="+", help="capture files (this tool's, or go_trials summaries"
                   " with 'runs')")
    k.add_argument("--right-mm", type=float, default=RIGHT_MM,
                   help="an answer this near the truth is right (default %g)" % RIGHT_MM)
    k.add_argument("--workers", type=int, default=1, help="processes for re-solving (default 1)")
    k.add_argument("--diagnose", action="store_true",
                   help="diagnose every scan of the never-answered misses (tools/changed_failures)")
    k.add_argument("--json", action="store_true", help="print everything as JSON")
    m = sub.add_parser("compare", help="the trials whose outcome changed between two captures")
    m.add_argument("first")
    m.add_argument("second")
    m.add_argument("--json", action="store_true", help="print everything as JSON")
    j = sub.add_parser("joint", help="the loop's two-scan evidence replayed on captured scans")
    j.add_argument("captures", nargs="+", help="capture files")
    j.add_argument("--right-mm", type=float, default=RIGHT_MM,
                   help="an answer this near the truth is right (default %g)" % RIGHT_MM)
    j.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    j.add_argument("--json", action="store_true", help="print everything as JSON")
    args = p.parse_args(argv)
    if args.what == "capture":
        if args.trials < 1 or args.generated < 0 or args.explore < 0 or args.explore_mm <= 0 \
                or args.scans < 1:
            print("error: --trials and --scans must be at least 1, --generated and --explore 0 or"
                  " more, --explore-mm above 0", file=sys.stderr)
            return 2
        out = Path(args.out)
        if not out.parent.is_dir():
            print("error: %s: no such directory" % out.parent, file=sys.stderr)
            return 2
        summary = capture(args.trials, args.seed, args.generated, args.world_seed, args.explore,
                          args.explore_mm, args.scans,
                          say=lambda m: print(m, file=sys.stderr, flush=True))
        out.write_text(json.dumps(summary))
        print("%s: %d/%d home within %.0f mm in <= %d scans; %d runs kept" % (
            out, summary["arrived_within_mm_in_scans"], summary["trials"], summary["within_mm"],
            summary["max_scans"], sum(r is not None for r in summary["runs"])))
        return 0
    if args.what != "compare" and (args.workers < 1 or args.right_mm <= 0):
        print("error: --workers must be at least 1 and --right-mm above 0", file=sys.stderr)
        return 2
    try:
        if args.what == "compare":
            got, text = compare(load_capture(args.first), load_capture(args.second)), format_compare
        elif args.what == "joint":
            got = joint([load_capture(f) for f in args.captures], args.workers, args.right_mm)
            text = format_joint
        else:
            got = classify([load_capture(f) for f in args.captures], args.workers, args.right_mm,
                           args.diagnose)
            text = format_report
    except BadCapture as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    except (KeyError, TypeError, IndexError, AttributeError) as exc:
        print("error: a capture's trials or runs are not as go_trials and home_to write them"
              " (%s: %s)" % (type(exc).__name__, exc), file=sys.stderr)
        return 2
    print(json.dumps(got) if args.json else text(got))
    return 0


if __name__ == "__main__":
    sys.exit(main())
