"""The joint fit's settling steps (``rotation._gauss_newton_many`` with ``newton``): Newton's matrix
of the biweighted objective, checked against the objective's own derivatives, and the fixed point
it settles to — the one reweighting reaches — in fewer steps."""

import dataclasses

import numpy as np
import pytest

from omnihoming.evaluation import scenes
from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.match import match
from omnihoming.method.solve import as_arrays


def _problem(seed=3, n=14):
    """Pairs P = r_c·u(θ_c) + d₀ with noise, a few of them far off (outliers), and each pair's
    information (l00, l01, l11) of a random positive definite 2 × 2."""
    rng = np.random.default_rng(seed)
    rc = rng.uniform(500.0, 3000.0, n)
    tc = rng.uniform(-np.pi, np.pi, n)
    d0 = np.array([120.0, -80.0])
    p = np.stack([rc * np.cos(tc + 0.01), rc * np.sin(tc + 0.01)]) + d0[:, None]
    p += rng.normal(0.0, 15.0, (2, n))
    p[:, :3] += rng.normal(0.0, 60.0, (2, 3))  # pairs near the cut-off: weights well inside (0, 1)
    a = rng.uniform(10.0, 40.0, n) ** 2
    b = rng.uniform(10.0, 40.0, n) ** 2
    r = rng.uniform(-0.5, 0.5, n) * np.sqrt(a * b)
    det = a * b - r * r
    info = np.stack([b / det, -r / det, a / det])
    return p, rc, tc, info


def _objective(x, p, rc, tc, info, c):
    """½ Σ ρ(s), s = eᵀΛe, ρ(s) = −c²/3·(1 − s/c²)³ below c² (ρ' = (1 − s/c²)², the biweight)."""
    a = tc + x[0]
    ex = p[0] - rc * np.cos(a) - x[1]
    ey = p[1] - rc * np.sin(a) - x[2]
    s = info[0] * ex * ex + 2.0 * info[1] * ex * ey + info[2] * ey * ey
    t = np.clip(1.0 - s / (c * c), 0.0, None)
    return 0.5 * np.sum(-(c * c) / 3.0 * t ** 3)


def _step(x, p, rc, tc, info, c):
    n = len(rc)
    work = np.zeros((5, 1, n))
    work[:3, 0] = info
    pxy = p[:, None, :].copy()
    dphi = np.array([[x[0]]])
    d = np.array([[x[1], x[2]]])
    (step,) = rotation._gauss_newton_many(pxy, rc[None, :], tc[None, :], dphi, d, work, c, [n],
                                          [True], newton=True)
    return step


def test_newtons_matrix_is_the_objectives_second_derivative():
    p, rc, tc, info = _problem()
    c = 4.0
    x = np.array([0.004, 110.0, -70.0])
    N, g, w, H = _step(x, p, rc, tc, info, c)
    # several pairs weigh well inside (0, 1): there the weights' change with the pose matters
    assert ((w > 0.05) & (w < 0.95)).sum() >= 3
    # central differences of the objective (steps small against its scales: 1e-6 rad, 1e-3 mm)
    h = np.array([1e-6, 1e-3, 1e-3])
    f = lambda y: _objective(y, p, rc, tc, info, c)
    grad = np.array([(f(x + h[k] * np.eye(3)[k]) - f(x - h[k] * np.eye(3)[k])) / (2 * h[k])
                     for k in range(3)])
    # the step's right side is minus the gradient
    np.testing.assert_allclose(g, -grad, rtol=1e-5, atol=1e-9 * np.abs(grad).max())
    hess = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            ei, ej = h[i] * np.eye(3)[i], h[j] * np.eye(3)[j]
            hess[i, j] = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej) + f(x - ei - ej)) / (
                4 * h[i] * h[j])
    # H leaves out the residual's own curvature in φ, ∂²e/∂φ² = r_c·u(a) (e is linear in d):
    # the objective's H00 also holds Σ w·(Λe)·r_c·u(a)
    a = tc + x[0]
    e = np.stack([p[0] - rc * np.cos(a) - x[1], p[1] - rc * np.sin(a) - x[2]])
    m = np.stack([info[0] * e[0] + info[1] * e[1], info[1] * e[0] + info[2] * e[1]])
    curv = float(np.sum(w * (m[0] * rc * np.cos(a) + m[1] * rc * np.sin(a))))
    want = hess.copy()
    want[0, 0] -= curv
    np.testing.assert_allclose(np.array(H), want, rtol=2e-4, atol=1e-6 * np.abs(want).max())
    # and reweighting's matrix is not it (the weights' change is what Newton's adds)
    assert np.abs(np.array(N) - want).max() > 1e-2 * np.abs(want).max()


@pytest.mark.slow
def test_the_settling_fit_reaches_reweightings_fixed_point_in_fewer_steps(monkeypatch):
    # the default world's experiment, the robot turned by 90°: its pairs matched at 90°, fitted
    sp = scenes.default_world_pair(noise_seed=1)
    pose = (sp.current.meta["pose"]["x_mm"], sp.current.meta["pose"]["y_mm"])
    cur = scenes.scan_at(sp.world, pose, sp.current.meta["noise_seed"], heading_deg=90.0)
    tgt, cur = as_arrays(sp.target), as_arrays(cur)
    sc = rotation._Scans(tgt, cur, rotation._feature_inputs(tgt, DEFAULT),
                         rotation._feature_inputs(cur, DEFAULT))
    # as the shortcut fits its answer: a screening fit stopped at rot_decisive_screen_tol_rad,
    # then matched again at its φ and settled from there (``_decide``, warm)
    first = rotation._fit_jobs(sc, [rotation._matched(sc, 90.0, DEFAULT)], DEFAULT,
                               tol=DEFAULT.rot_decisive_screen_tol_rad)[0]
    job = rotation._matched(sc, first[0], DEFAULT, first[1]["d_mm"])
    warm = [first[1]["d_mm"]]
    # the settling phase's steps: one information at the step's φ each (``_Information``)
    calls = []
    real = rotation._Information.__call__

    def counted(self, a_rad, out=None):
        calls.append(1)
        return real(self, a_rad, out)

    monkeypatch.setattr(rotation._Information, "__call__", counted)

    def settle(cfg):
        del calls[:]
        got = rotation._fit_jobs(sc, [job], cfg, settle=True, warm=warm)[0]
        assert got is not None
        return got, len(calls)

    newton, n_newton = settle(DEFAULT)
    plain, n_plain = settle(dataclasses.replace(DEFAULT, rot_settle_newton=False))
    # both run to a hundred thousand times finer a tolerance: the fixed point itself, the same
    fine = dict(rot_settle_tol_rad=1e-10, rot_settle_newton_tol_rad=1e-10, robust_iters=500)
    exact, _ = settle(dataclasses.replace(DEFAULT, rot_settle_newton=False, **fine))
    exact_newton, _ = settle(dataclasses.replace(DEFAULT, **fine))
    assert len(job[1]) >= 14  # a pose of many pairs, as the shortcut answers
    assert abs(exact_newton[0] - exact[0]) < 1e-7
    np.testing.assert_allclose(exact_newton[1]["d_mm"], exact[1]["d_mm"], atol=1e-5)
    # stopped (a Newton step under rot_settle_newton_tol_rad, a step under rot_settle_tol_rad,
    # 5.7e-4°, for reweighting): within a tenth of the latter, nearer than reweighting
    # stops, and in fewer settling steps
    assert abs(newton[0] - exact[0]) < 6e-5 < abs(plain[0] - exact[0])
    np.testing.assert_allclose(newton[1]["d_mm"], exact[1]["d_mm"], atol=1e-3)
    assert 0 < n_newton < n_plain


@pytest.mark.parametrize("corr", [DEFAULT.robust_range_corr, 0.0])
def test_the_fits_per_feature_terms_give_each_pairs_information_bit_for_bit(corr):
    # ``_fit_terms`` (taken once per estimate) taken for each pair, then ``_Information.of``: the
    # same numbers as ``_information`` (fusion.pair_covariances inverted) computed per pair, and P
    # as the fit took it per pair (r̃_t·u(θ_t))
    cfg = dataclasses.replace(DEFAULT, robust_range_corr=corr)
    sp = scenes.default_world_pair(noise_seed=1)
    tgt, cur = as_arrays(sp.target), as_arrays(sp.current)
    ft, fc = rotation._both_inputs(tgt, cur, cfg)
    ic, it = match(cur, tgt, cfg)
    assert len(ic) >= 10
    terms_t, terms_c = rotation._fit_terms(ft, fc, cfg)
    tp, cq = terms_t[:, it], terms_c[:, ic]
    a = np.radians(fc[2][ic] + 37.0)
    got = rotation._Information.of(tp, cq, cfg)(a)
    sig = (ft[1][it], fc[1][ic], ft[3][it], fc[3][ic])
    want = rotation._information(ft[0][it], fc[0][ic], ft[2][it], a, sig, cfg)
    assert [g.tolist() for g in got] == [w.tolist() for w in want]
    ttr = np.radians(ft[2][it])
    assert tp[0].tolist() == (ft[0][it] * np.cos(ttr)).tolist()
    assert tp[1].tolist() == (ft[0][it] * np.sin(ttr)).tolist()
    assert cq[0].tolist() == fc[0][ic].tolist() and cq[1].tolist() == fc[2][ic].tolist()
