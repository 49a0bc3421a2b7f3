"""tools/changed_failures.py names a refusal by the words of the rotation's reason: the words it
looks for must be words the rotation writes (a reworded reason would otherwise fall silently into
"other …"); and its ``--twins`` brief of each failing pair's unchanged twin says what answered
or refused, and what the change took away, twin first."""

import ast
import json
import importlib.util
from pathlib import Path
from types import SimpleNamespace

import pytest

import omnihoming.method.rotation as rotation

REPO = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("changed_failures",
                                              REPO / "tools" / "changed_failures.py")
changed_failures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(changed_failures)


def _texts():
    # the parser joins adjacent string literals, so a reason split over lines is one constant
    tree = ast.parse(Path(rotation.__file__).read_text())
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_every_class_is_named_by_words_the_rotation_writes():
    texts = _texts()
    words = ([w for w, _ in changed_failures._FEATURE_REASONS]
             + [w for w, _ in changed_failures._ECHO_REASONS]
             + [o[2:] for o in changed_failures._ECHO_OPENERS])
    missing = [w for w in words if not any(w in t for t in texts)]
    assert not missing, missing


def test_an_echoes_refusal_after_a_reason_that_holds_a_semicolon():
    # "two rotations explain …" holds "; " of its own (rotation._result); the echoes' refusal
    # follows it (rotation._echo_refused)
    head = ("two rotations explain the scans about equally well (28.3° with 4.8 consistent pairs,"
            " 23.2° with 5.0; 43 % and 35 % of the range profiles agree): the scans cannot fix"
            " the rotation")
    assert changed_failures.reason_class(head) == ("two rotations alike", None)
    tail = "the range profiles lay at best 40 % of the echoes onto each other (3.0°)"
    assert changed_failures.reason_class(head + "; " + tail) == ("two rotations alike",
                                                                  "echoes lay under 50 %")



def _reasons():
    """The rotation's reason templates (rotation.py's source): (the features' — assigned to a
    ``.reason`` or passed to ``unfixed`` —, the echoes' — passed to ``_echo_refused``), each the
    format string before its ``%`` arguments."""
    feature, echo = [], []
    for n in ast.walk(ast.parse(Path(rotation.__file__).read_text())):
        if isinstance(n, ast.Assign) and any(isinstance(t, ast.Attribute) and t.attr == "reason"
                                             for t in n.targets):
            v = n.value.left if isinstance(n.value, ast.BinOp) else n.value
            if isinstance(v, ast.Constant) and isinstance(v.value, str) and v.value != "%s; %s":
                feature.append(v.value)  # ("%s; %s" joins the two kinds: rotation._echo_refused)
        if (isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
                and n.func.id in ("unfixed", "_echo_refused", "_unfixed_near")):
            for a in n.args:
                v = a.left if isinstance(a, ast.BinOp) else a
                if isinstance(v, ast.Constant) and isinstance(v.value, str):
                    (echo if n.func.id == "_echo_refused" else feature).append(v.value)
    return feature, echo


def _first_class(text, table):
    return next((c for words, c in table if words in text), None)


def test_every_reason_the_rotation_writes_has_a_class_of_its_own():
    # a new refusal would otherwise be counted as "other …", or — where it shares an older one's
    # words — inside the older one's class (the tool takes the first class whose words it holds)
    feature, echo = _reasons()
    assert len(feature) >= 8 and len(echo) >= 6  # the parse found the reasons (10 and 8 today)
    for texts, table in ((feature, changed_failures._FEATURE_REASONS),
                         (echo, changed_failures._ECHO_REASONS)):
        classes = {t: _first_class(t, table) for t in texts}
        assert None not in classes.values(), [t for t, c in classes.items() if c is None]
        shared = [(c, [t[-80:] for t in texts if classes[t] == c]) for c in set(classes.values())
                  if sum(1 for t in texts if classes[t] == c) > 1]
        assert not shared, shared

# --- --twins: each failing pair's unchanged twin, in short ------------------------------------
# The diagnoses are written by hand in the form ``diagnose`` returns ("answer", "rotation",
# "given_phi", "echo_from_truth", "honest", "class"), so each expected value is read off the
# dict itself.
def _diag(answerable, err_mm=None, echo=False, cls="unanswered: evidence below the bar",
          pairs_used=2, truth_inliers=0.75):
    return {"answer": {"answerable": answerable, "err_mm": err_mm},
            "rotation": {"echo": echo, "support": 3.0, "evidence": {"echo_inliers": 0.7}},
            "given_phi": {"pairs_used": pairs_used},
            "echo_from_truth": None if truth_inliers is None else {"inliers": truth_inliers},
            "honest": "echoes", "class": cls}


def test_a_twin_that_answered_is_named_by_what_answered():
    assert changed_failures._brief(_diag(True, 5.0, echo=True))["class"] == "answered (echoes)"
    assert changed_failures._brief(_diag(True, 5.0, echo=False))["class"] == "answered (features)"


def test_a_twin_that_refused_or_answered_wrong_keeps_its_class():
    refused = _diag(False, cls="unanswered: two rotations alike")
    assert changed_failures._brief(refused)["class"] == "unanswered: two rotations alike"
    # an answer beyond FAIL_MM (40 mm) is a failure of the twin too, not "answered"
    wrong = _diag(True, changed_failures.FAIL_MM + 1.0, echo=True, cls="wrong: φ wrong (echoes)")
    assert changed_failures._brief(wrong)["class"] == "wrong: φ wrong (echoes)"


def test_took_reads_twin_then_changed():
    twin = SimpleNamespace(current=SimpleNamespace(features=[1] * 10))
    sp = SimpleNamespace(current=SimpleNamespace(features=[1] * 18))
    got = changed_failures.took(sp, twin, _diag(False, pairs_used=1, truth_inliers=0.49),
                                _diag(True, 5.0, pairs_used=2, truth_inliers=0.92))
    assert got == {"features": [10, 18], "given_phi_pairs_used": [2, 1],
                   "echo_truth_inliers": [0.92, 0.49]}


def test_twins_need_a_base(capsys):
    assert changed_failures.main(["--scans", ".", "--twins"]) == 2
    assert "--twins needs --base" in capsys.readouterr().err


# --- which way the pose was fixed: the markers rotation.estimate leaves among its figures ------
def _rot(echo=False, phi=10.0, **evidence):
    return rotation.Rotation(phi_deg=phi, sigma_deg=0.2, fixed=True, support=4.0,
                             evidence=evidence, echo=object() if echo else None)


def test_answered_by_names_each_way_the_rotation_fixes_a_pose():
    by = changed_failures.answered_by
    assert by(rotation.unfixed("too few matched pairs to fix the rotation")) is None
    assert by(_rot()) == "features"
    # rotation._echo_reading keeps the echoes' reading of C − T beside the features' answer
    assert by(_rot(echo_reading_mm=12.0)) == "features + echoes' reading"
    # rotation._echoes_follow marks the features' φ it followed from
    assert by(_rot(echo=True, echo_followed_from_deg=3.0, echo_evidence=5.0)) == "echoes followed"
    # rotation._echo_refined weighs no registration's pose (no echo_evidence): the echoes' φ for
    # a pose of few pairs, the features' own φ (kept exactly) for one of echo_refine_pairs or more
    assert by(_rot(echo=True, phi=12.5, features_rotation_deg=10.0)) == "echoes refined"
    assert by(_rot(echo=True, phi=10.0, features_rotation_deg=10.0)) == "echoes' C − T at the features' φ"
    # rotation._echo_pose: echo_evidence always; corroborated, a tie the edges broke, or the pairs
    # the features hold at it against rot_min_pairs
    assert by(_rot(echo=True, echo_evidence=5.0, echo_corroborated=True)) == "echoes' pose, corroborated"
    assert by(_rot(echo=True, echo_evidence=5.0, echo_edges_tiebreak=True)) == "echoes' pose, edges broke a tie"
    bar = changed_failures.DEFAULT.rot_min_pairs
    assert by(_rot(echo=True, echo_evidence=5.0, echo_feature_pairs=bar)) == "echoes' pose, with pairs"
    assert by(_rot(echo=True, echo_evidence=5.0, echo_feature_pairs=bar - 0.1)) == "echoes' pose, no pair"
    # the rules that take a pose the echoes alone do not fix (rotation._echo_pose's markers), with
    # the pairs at it as above: a far lead with none is 764006/1's way (223 mm off, σ_v 10 mm)
    assert by(_rot(echo=True, echo_evidence=5.0, echo_far_lead=True)) == "echoes' pose, far lead, no pair"
    assert (by(_rot(echo=True, echo_evidence=5.0, echo_pooled=True, echo_feature_pairs=bar))
            == "echoes' pose, pooled with the features, with pairs")
    assert by(_rot(echo=True, echo_evidence=5.0, echo_net_lead=True)) == "echoes' pose, net lead, no pair"
    assert (by(_rot(echo=True, echo_evidence=5.0, echo_confirmed_of_two=True))
            == "echoes' pose, confirmed of two, no pair")
    # rotation._echoes_after_refusal: the search that ran only because the features' pose was
    # refused (734000/0's way, 2.4 mm off), its rule and pairs named as any echoes' pose's
    assert (by(_rot(echo=True, echo_evidence=5.0, echo_after_refusal=True, echo_feature_pairs=bar))
            == "echoes' pose, with pairs, after the features' pose was refused")


def test_answered_by_reads_markers_the_rotation_writes():
    # the figures' names it reads are names rotation.py writes (a renamed marker would make every
    # answer "features" silently)
    texts = set(_texts())
    for key in ("echo_reading_mm", "echo_followed_from_deg", "echo_evidence", "features_rotation_deg",
                "echo_corroborated", "echo_edges_tiebreak", "echo_feature_pairs", "echo_after_refusal",
                *(k for k, _name in changed_failures._ECHO_RULES)):
        assert key in texts, key


def test_every_figure_kept_is_one_the_rotation_writes():
    # the records keep the rotation's figures by name (EVIDENCE_KEYS, and the contrast's sector
    # move among them): a name rotation.py no longer writes would read None in every record
    texts = set(_texts())
    for key in changed_failures.EVIDENCE_KEYS:
        assert key in texts, key


def test_twin_failures_need_a_base(capsys):
    assert changed_failures.main(["--scans", ".", "--twin-failures"]) == 2
    assert "--twin-failures needs --base" in capsys.readouterr().err


def test_answers_need_a_base(capsys):
    assert changed_failures.main(["--scans", ".", "--answers", "a.jsonl"]) == 2
    assert "--answers needs --base" in capsys.readouterr().err


def test_baselines_need_a_base_and_bounds_in_order(capsys):
    assert changed_failures.main(["--scans", ".", "--baselines", "1500:2000"]) == 2
    assert "--baselines needs --base" in capsys.readouterr().err
    assert changed_failures.main(["--base", "1315000", "--baselines", "2000:1500"]) == 2
    assert "0 < LO <= HI" in capsys.readouterr().err


def test_bands_count_each_side_by_the_true_baseline(tmp_path, capsys):
    # changed: 800 mm right, 1200 mm confident wrong (400 > max(100, 3 * 20)), 1700 mm unanswered
    # and 1900 mm wide but honest (300 <= 2 * 200); twin: 1700 mm right
    a = [dict(_answer("features", 10.0, 10.0, 0.5), truth_l_mm=800.0),
         dict(_answer("features", 400.0, 20.0, 0.5), truth_l_mm=1200.0, room=7, pair=3),
         {"answered": False, "answered_by": None, "err_mm": None, "sigma_v_mm": None,
          "confident_wrong": False, "truth_l_mm": 1700.0, "side": "changed"},
         dict(_answer("features", 300.0, 200.0, 0.5), truth_l_mm=1900.0),
         dict(_answer("features", 5.0, 5.0, 0.5), truth_l_mm=1700.0, side="twin")]
    got = changed_failures.bands(a)
    ch = got["changed"]
    assert list(ch) == ["0.3–1.0 m", "1.0–1.5 m", "1.5–2.0 m"]
    assert ch["1.0–1.5 m"]["confident_wrong"] == 1
    assert ch["1.0–1.5 m"]["confident_wrong_answers"] == ["7/3"]
    far = ch["1.5–2.0 m"]
    assert (far["scans"], far["unanswered"], far["within_2sigma"]) == (2, 1, 1.0)
    assert far["median_mm"] is None          # of 300 and no answer (infinite): infinite
    assert got["twin"]["1.5–2.0 m"]["median_mm"] == 5.0
    f = tmp_path / "a.jsonl"
    f.write_text("".join(json.dumps(x) + "\n" for x in a))
    assert changed_failures.main(["--bands", str(f)]) == 0
    assert "| changed | 1.5–2.0 m | 2 | 1 (50.0 %) | 0 | 100 % | — |" in capsys.readouterr().out


# --- --answers: every scan's answer, and the wrong ones against the rights of their way -------
@pytest.mark.slow  # renders and solves ten scene pairs: 2.8 s
def test_every_answer_is_the_tables_answer():
    # one pair a set on the held-out test's rooms (990000 onwards, docs/CHANGED-WORLDS.md): the
    # records are those of the table the same run prints -- each set's one changed pair and its
    # twin, answered where the table counts no unanswered, its error the set's median (one pair),
    # confident wrong as the table counts it
    got = changed_failures.run_base(990000, 1, answers=True)
    answers = got["answers"]
    assert len(answers) == 10
    for name, row in got["table"].items():
        if name == "all changed sets":
            continue
        for side, key in (("changed", "changed"), ("twin", "unchanged")):
            mine = [a for a in answers if a["set"] == name and a["side"] == side]
            assert len(mine) == 1
            a, fig = mine[0], row[key]
            assert a["answered"] == (fig["unanswered"] == 0)
            assert a["confident_wrong"] == (fig["confident_wrong"] == 1)
            if a["answered"]:
                assert abs(a["err_mm"] - fig["pos_err_median_mm"]) <= 0.05
                assert a["at_claim"]["claim_mm"] > 0 and a["answered_by"] is not None
            else:
                assert a["reason"]


def _answer(way, err, sig, laid, support=5.0, wrong=None):
    return {"answered": True, "answered_by": way, "err_mm": err, "sigma_v_mm": sig,
            "confident_wrong": err > max(100.0, 3 * sig) if wrong is None else wrong,
            "support": support, "evidence": {"evidence": 8.0, "alternative_evidence": 5.0},
            "at_claim": {"echoes_laid": laid, "edges_x_chance": 4.0, "claim_mm": 1200.0},
            "room": 1, "pair": 0, "side": "changed"}


def test_contrast_counts_the_rights_a_floor_under_the_wrong_would_take():
    way = "features + echoes' reading"
    answers = [_answer(way, 2500.0, 50.0, 0.22),  # wrong: 2500 > max(100, 150)
               _answer(way, 10.0, 20.0, 0.21), _answer(way, 20.0, 20.0, 0.30),
               _answer(way, 5.0, 10.0, 0.60), _answer(way, 35.0, 30.0, 0.22),
               _answer(way, 90.0, 40.0, 0.10),  # beyond fail_mm, not wrong: neither side
               _answer("features", 5.0, 5.0, 0.05)]  # a way with no wrong answer: not listed
    con = changed_failures.contrast(answers, fail_mm=40.0)
    assert list(con) == [way]
    c = con[way]
    assert c["wrong"] == 1 and c["rights"] == 4
    laid = c["figures"]["echoes laid at the claim"]
    assert laid["wrong"] == [0.22]
    # rights laid 0.21, 0.22, 0.30, 0.60: two at or under the wrong one's 0.22
    assert laid["rights_beyond_worst"] == 2
    assert (laid["rights_min"], laid["rights_median"], laid["rights_max"]) == (0.21, 0.26, 0.6)
    # the claim is a "high" figure: every right one (1200 mm) at or over the wrong one's
    assert c["figures"]["claim mm"]["rights_beyond_worst"] == 4


def test_contrast_refuses_a_file_that_is_not_answers(tmp_path, capsys):
    f = tmp_path / "x.jsonl"
    f.write_text('{"failures": []}\n')
    assert changed_failures.main(["--contrast", str(f)]) == 2
    assert "not a saved --answers file" in capsys.readouterr().err
    f.write_text(json.dumps(_answer("features", 5.0, 5.0, 0.5)) + "\n")
    assert changed_failures.main(["--contrast", str(f)]) == 0
    assert "no confident wrong answer in 1 answers" in capsys.readouterr().out


# --- the poses the estimate weighed, and what the truth would have scored ----------------------
@pytest.mark.slow  # renders and diagnoses one scene pair: about a second
def test_poses_score_the_truth_and_find_it_among_the_poses_weighed():
    # the furniture set's first pair on the held-out test's rooms (990000 onwards): a room with
    # features and echoes, answered right (within 40 mm), so the echoes' and the features' poses
    # both hold the truth's explanation
    import math
    from omnihoming.evaluation import changed
    from omnihoming.method.config import DEFAULT
    s = changed.named_set("furniture")
    room, ks = changed.room_jobs(1, 990000 + s.seed - changed.CHANGED_SEED, s.rooms)[0]
    sp, _twin = changed.room_changed_pairs(room, ks[:1], s.kind, s.rooms, unchanged=True)[0]
    dg = changed_failures.diagnose(sp.target, sp.current, sp.truth_l_mm, sp.truth_alpha_deg,
                                   sp.truth_rotation_deg)
    assert dg["answer"]["answerable"] and dg["answer"]["err_mm"] <= 40.0
    po = dg["poses"]
    # the truth scored at itself: no error by construction, a share laid in [0, 1], the net share
    # (laid less read through) no more than the share laid
    t = po["truth"]
    assert t["phi_err_deg"] == 0.0 and t["d_err_mm"] == 0.0
    assert 0.0 <= t["net"] <= t["laid"] <= 1.0 and t["fit_net"] <= t["fit_laid"]
    # the echoes' poses the most laid first, the features' the most support first, and truth_among
    # what the rows say
    laid = [r["laid"] for r in po["echoes"]]
    assert laid == sorted(laid, reverse=True) and all(r["net"] <= r["laid"] for r in po["echoes"])
    sup = [r["support"] for r in po["features"]]
    assert sup == sorted(sup, reverse=True)
    assert po["truth_among"] == any(r["phi_err_deg"] <= DEFAULT.rot_distinct_deg
                                    and r["d_err_mm"] <= DEFAULT.echo_distinct_mm for r in po["echoes"])
    assert po["truth_among"] and po["truth_among_features"]
    assert changed_failures._among(dg) == "both"
    assert math.isfinite(t["edges_x_chance"])


def test_among_names_where_the_truth_was():
    def dg(e, f):
        return {"poses": {"truth_among": e, "truth_among_features": f}}
    assert [changed_failures._among(dg(e, f)) for e, f in
            ((True, True), (True, False), (False, True), (False, False))] == [
        "both", "echoes", "features", "neither"]
    assert changed_failures._among({"poses": None}) == "not known"
    assert changed_failures._among({}) == "not known"
