"""A fit of the features' own at an echoes' pose's turn with C − T elsewhere and more pairs than
the pose holds (``rotation._same_turn_reading``): a second reading of where the robot stands at
that turn, whose difference joins σ."""

import numpy as np
import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, error_and_sigma
from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve

OFF = DEFAULT.replace(echo_same_turn_pairs=0.0)


@pytest.mark.slow
def test_a_same_turn_fit_of_more_pairs_widens_the_echoes_sigma():
    # Room 1183013 pair 2 (everything changed, an evaluation room; fresh rooms 1180000 onwards,
    # after a verdict): the echoes' pose at the right turn (0.07° off) on 2.975 pairs, 876 mm
    # said, 307 mm off with σ_v 7 mm — people and a moved box took the truth's echoes, the fit
    # lays 0.58 of them, the truth 0.42 —, while the features' own fit at that turn holds 5.76
    # pairs 311 mm away, at the truth. With that difference in σ: 307 mm off with σ_v 311 mm.
    sp = changed.room_changed_pairs(1183013, [2], "all", "evaluation")[0]
    before = solve(sp.target, sp.current, "robust", cfg=OFF)
    assert before.answerable and before.rotation.echo is not None
    assert confident_wrong(*error_and_sigma(before, sp))
    assert "echo_same_turn_mm" not in before.rotation.evidence
    sol = solve(sp.target, sp.current, "robust")
    err, sig = error_and_sigma(sol, sp)
    assert sol.answerable and not confident_wrong(err, sig) and err <= 2.0 * sig
    assert sol.rotation.evidence["echo_same_turn_mm"] > DEFAULT.echo_distinct_mm
    assert sol.rotation.evidence["echo_same_turn_pairs"] > sol.rotation.evidence["echo_feature_pairs"]
    assert sol.l_mm == pytest.approx(before.l_mm, abs=1.0)  # (the pairs no longer join it)


def _fit(support, d, phi=100.0):
    return (phi, {"support": support, "d_mm": np.asarray(d, float)})


def _read(monkeypatch, fits, pairs, cfg=DEFAULT, lined=0.2, edges=0.1):
    """``_same_turn_reading`` of an echoes' pose at 101° and C − T (800, 0) on ``pairs`` pairs
    whose edges line up ``edges``, the features' fits ``fits`` lining up ``lined``: → (the
    figures, the pose's disagreement)."""
    monkeypatch.setattr(rotation, "_edge_check", lambda *a: np.array([lined]))
    echo = rotation.echofit.EchoFit(101.0, np.array([800.0, 0.0]), np.eye(3), 0.6)
    figures = {}
    sc = type("Scans", (), {"tgt": None, "cur": None})()
    rotation._same_turn_reading(sc, echo, fits, pairs, edges, figures, cfg)
    return figures, echo.disagreement_mm


def test_only_a_distinct_fit_of_the_same_turn_with_more_pairs_and_edges_joins(monkeypatch):
    # the features' fit 1° from the echoes' turn, 500 mm from their C − T on 5 pairs against
    # the pose's 2, lining up more edges: its difference joins σ; of another turn, within
    # echo_distinct_mm, on fewer than echo_same_turn_pairs or no more than the pose's own,
    # lining up fewer edges than the pose (1259012/1's twin: 3.7 pairs 494 mm away lining up
    # fewer), or off: nothing
    figures, spread = _read(monkeypatch, [_fit(5.0, (300.0, 0.0))], 2.0)
    assert figures["echo_same_turn_mm"] == pytest.approx(500.0)
    assert figures["echo_same_turn_pairs"] == 5.0 and figures["echo_same_turn_edges"] == 0.2
    assert np.allclose(spread, (500.0, 0.0))
    for fits, pairs, cfg, lined in (
            ([_fit(5.0, (300.0, 0.0), phi=101.0 + 2 * DEFAULT.rot_distinct_deg)], 2.0, DEFAULT, 0.2),
            ([_fit(5.0, (800.0 - DEFAULT.echo_distinct_mm, 0.0))], 2.0, DEFAULT, 0.2),
            ([_fit(DEFAULT.echo_same_turn_pairs - 0.1, (300.0, 0.0))], 1.0, DEFAULT, 0.2),
            ([_fit(5.0, (300.0, 0.0))], 5.0, DEFAULT, 0.2),
            ([_fit(5.0, (300.0, 0.0))], 2.0, DEFAULT, 0.05),
            ([_fit(5.0, (300.0, 0.0))], 2.0, OFF, 0.2), ([], 2.0, DEFAULT, 0.2)):
        figures, spread = _read(monkeypatch, fits, pairs, cfg, lined)
        assert "echo_same_turn_mm" not in figures and spread is None
