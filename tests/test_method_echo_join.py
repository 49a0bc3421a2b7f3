"""Where the echoes fix the pose, the feature pairs' robust answer at that pose joins the echoes'
C − T when the two agree (``solve._joined``, ``echo_join_pairs``): the line sensor's bearings and
the sonar's ranges are independent readings of one homing vector, so their mean weighted by
information is better than either (docs/ROTATION.md, "One vector from both readings"). Each
real case is a development room (rooms 400000 onwards and 345000 onwards, used before); "before"
is the rule switched off (``echo_join_pairs`` 0)."""

import math

import numpy as np

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import error_and_sigma
from omnihoming.method.config import DEFAULT
from omnihoming.method.echofit import EchoFit
from omnihoming.method.solve import _joined, solve


def _echo(d_mm, sigma_mm, disagreement_mm=None):
    """An echoes' pose at φ 0 whose C − T has covariance σ²·I (``d_cov`` applies
    ``echo_sigma_scale``, so the fit's own is divided by its square)."""
    cov = np.zeros((3, 3))
    cov[1:, 1:] = np.eye(2) * (sigma_mm / DEFAULT.echo_sigma_scale) ** 2
    return EchoFit(phi_deg=0.0, d_mm=np.array(d_mm, float), cov=cov, inliers=0.8,
                   disagreement_mm=None if disagreement_mm is None else np.array(disagreement_mm, float))


def _pairs(l_mm, sigma_mm, used=4):
    """The pairs' robust answer along α = 0 with σ sigma_mm along and across (σ_α = σ / l)."""
    return {"answerable": True, "l_mm": l_mm, "alpha_deg": 0.0, "l_sigma_mm": sigma_mm,
            "alpha_sigma_deg": math.degrees(sigma_mm / l_mm), "pairs_used": used}


def test_two_agreeing_readings_join_as_their_information_weighted_mean():
    # Pairs at (1000, 0) ± 10 mm, echoes at (1010, 0) ± 10 mm (0.7σ of the two apart): equal
    # information, so the mean is (1005, 0) and its covariance half of either, σ = 10/√2 = 7.07
    # mm along and across.
    got = _joined(_pairs(1000.0, 10.0), _echo((1010.0, 0.0), 10.0), DEFAULT)
    assert got["joined"] is True
    assert abs(got["l_mm"] - 1005.0) < 1e-9
    assert abs(got["alpha_deg"] % 360.0) < 1e-9
    assert abs(got["l_sigma_mm"] - 10.0 / math.sqrt(2.0)) < 1e-9
    assert abs(math.radians(got["alpha_sigma_deg"]) * 1005.0 - 10.0 / math.sqrt(2.0)) < 1e-9


def test_the_better_known_reading_weighs_more():
    # Pairs ± 20 mm (information 1/400), echoes ± 10 mm (1/100): weights 1/5 and 4/5, so the
    # mean of 1000 and 1010 is 1000·0.2 + 1010·0.8 = 1008; σ² = 1/(1/400 + 1/100) = 80.
    got = _joined(_pairs(1000.0, 20.0), _echo((1010.0, 0.0), 10.0), DEFAULT)
    assert abs(got["l_mm"] - 1008.0) < 1e-9
    assert abs(got["l_sigma_mm"] - math.sqrt(80.0)) < 1e-9


def test_the_echoes_stand_alone_where_the_readings_do_not_join():
    echo = _echo((1010.0, 0.0), 10.0)
    alone = {"l_mm": 1010.0, "l_sigma_mm": 10.0}
    cases = {
        # fewer pairs than echo_join_pairs (2)
        "one pair": (_pairs(1000.0, 10.0, used=1), echo, DEFAULT),
        # 100 mm apart against a combined σ of √200 = 14.1 mm: 7.1σ, beyond echo_conflict_sigmas
        "conflict": (_pairs(1110.0, 10.0), echo, DEFAULT),
        # switched off
        "off": (_pairs(1000.0, 10.0), echo, DEFAULT.replace(echo_join_pairs=0)),
        # the pairs gave no answer
        "no answer": ({"answerable": False, "alpha_deg": None, "pairs_used": 0}, echo, DEFAULT),
    }
    for name, (feat, e, cfg) in cases.items():
        got = _joined(feat, e, cfg)
        assert got["joined"] is False, name
        assert abs(got["l_mm"] - alone["l_mm"]) < 1e-9, name
        assert abs(got["l_sigma_mm"] - alone["l_sigma_mm"]) < 1e-9, name
    # the echoes' fit met a disagreement of its own (σ widened by it, 30 mm across here): one of
    # two readings is wrong and nothing says which, so the pairs do not pull the answer
    wide = _echo((1010.0, 0.0), 10.0, disagreement_mm=(0.0, 30.0))
    got = _joined(_pairs(1000.0, 10.0), wide, DEFAULT)
    assert got["joined"] is False and abs(got["l_mm"] - 1010.0) < 1e-9


def _joined_nearer(room, k, kind):
    """A pair the echoes fix: with the rule the pairs join and the answer is nearer the truth,
    within 2σ_v, its σ_v smaller than the echoes' alone."""
    sp = changed.room_changed_pairs(room, [k], kind, "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=DEFAULT.replace(echo_join_pairs=0))
    after = solve(sp.target, sp.current, "robust")
    assert before.rotation.echo is not None and after.rotation.echo is not None
    assert before.uncertainty["pairs_joined_echoes"] is False
    assert after.uncertainty["pairs_joined_echoes"] is True
    assert after.uncertainty["pairs_used"] >= DEFAULT.echo_join_pairs
    e0, s0 = error_and_sigma(before, sp)
    e1, s1 = error_and_sigma(after, sp)
    assert e1 < e0 and s1 < s0 and e1 <= 2.0 * s1
    return e0, e1


def test_light_changed_the_pairs_at_the_echoes_pose_bring_the_answer_nearer():
    # Room 402004 pair 0 (one side's light changed): the echoes fix the pose and read C − T
    # 20.6 mm off (σ_v 16 mm); the 6 pairs matched there agree with them within 3σ, and the
    # two joined are 6.3 mm off (σ_v 8 mm).
    e0, e1 = _joined_nearer(402004, 0, "light")
    assert e0 > 15.0 and e1 < 10.0


def test_everything_changed_the_pairs_at_the_echoes_pose_bring_the_answer_nearer():
    # Room 348007 pair 2 (people, a moved box and other light): echoes 13.3 mm off alone, 6.0
    # mm joined by the 13 pairs at their pose.
    e0, e1 = _joined_nearer(348007, 2, "all")
    assert e0 > 10.0 and e1 < 8.0
