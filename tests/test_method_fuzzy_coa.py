"""Centre of area from cuts (layer-cake form) and its circular version for bearings."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from omnihoming.method import fuzzy

LEVELS = np.linspace(0.0, 1.0, 21)


@pytest.mark.parametrize("m,a,b", [(10.0, 2.0, 5.0), (3000.0, 40.0, 10.0), (0.0, 1.0, 1.0)])
def test_triangle_coa_is_its_centroid(m, a, b):
    # Centroid of the triangle with vertices m − a, m, m + b: (3m − a + b)/3 = m + (b − a)/3.
    lo, hi = fuzzy.tri_cut([[m, a, b]], LEVELS)
    assert_allclose(fuzzy.coa(LEVELS, lo, hi), [m + (b - a) / 3.0], rtol=1e-12, atol=1e-12)


def test_coa_is_exact_even_with_two_levels_for_a_triangle():
    # The cut ends of a triangle are linear in h, which the integration takes exactly.
    lo, hi = fuzzy.tri_cut([[10.0, 2.0, 5.0]], [0.0, 1.0])
    assert_allclose(fuzzy.coa([1.0, 0.0], lo[:, ::-1], hi[:, ::-1]), [11.0], rtol=1e-12)


def test_coa_of_a_nonlinear_number_matches_direct_integration():
    # μ = 1 − (x−5)² left of 5 and 1 − ((x−5)/2)² right of it: L(h) = 5 − √(1−h), R(h) = 5 + 2√(1−h).
    h = np.linspace(0.0, 1.0, 2001)
    L = 5 - np.sqrt(1 - h)
    R = 5 + 2 * np.sqrt(1 - h)
    # Direct centroid ∫xμ/∫μ: left half ∫_{-1}^{0} t(1−t²)dt = −1/4; right ∫_0^2 t(1 − t²/4)dt = 2 − 1 = 1;
    # mass: left 2/3, right 4/3 ⇒ centroid 5 + (−1/4 + 1)/2 = 5.375.  The cut ends are not linear
    # in h, so 2001 levels leave a small discretisation error (√ near h = 1; 1.2e-6 measured).
    assert_allclose(fuzzy.coa(h, L[None], R[None]), [5.375], atol=1e-5)


def test_crisp_coa_is_the_core_value():
    assert_allclose(fuzzy.coa(LEVELS, np.full((1, 21), 7.5), np.full((1, 21), 7.5)), [7.5])


def test_symmetric_bearing_coa_is_its_centre_across_the_wrap():
    # A symmetric triangle in angle has its circular centre at m, whatever its width; cuts given
    # unwrapped around −1° (i.e. 359°).
    lo, hi = fuzzy.tri_cut([[-1.0, 20.0, 20.0], [0.5, 3.0, 3.0]], LEVELS)
    d = np.ones(lo.shape, dtype=bool)
    assert_allclose(fuzzy.coa_angle(LEVELS, lo, hi, d), [359.0, 0.5], atol=1e-9)


def circular_centroid_of_triangle(m, a, b):
    """arg ∫μ(x)e^{ix}dx of the triangle (m, a, b) (radians in, degrees out), derived by hand:

    with I(s) = ∫₀ˢ (1 − t/s)·e^{it} dt = i − (e^{is} − 1)/s (integrate t·e^{it} by parts),
    the right flank gives I(b), the left flank (t → −t) conj(I(a)); centre = m + arg(I(b) + conj(I(a))).
    """
    def I(s):  # noqa: E743
        return 1j - (np.exp(1j * s) - 1) / s
    return m + np.degrees(np.angle(I(np.radians(b)) + np.conj(I(np.radians(a)))))


@pytest.mark.parametrize("m,a,b", [(100.0, 1.0, 3.0), (100.0, 10.0, 30.0), (355.0, 40.0, 5.0)])
def test_asymmetric_bearing_coa_matches_the_closed_form(m, a, b):
    lo, hi = fuzzy.tri_cut([[m, a, b]], LEVELS)
    d = np.ones(lo.shape, dtype=bool)
    expected = circular_centroid_of_triangle(m, a, b) % 360.0
    assert_allclose(fuzzy.coa_angle(LEVELS, lo, hi, d), [expected], atol=1e-9)
    # and it differs from the linear centroid m + (b − a)/3 once the spread is wide
    if b - a > 10:
        assert abs(expected - (m + (b - a) / 3.0)) > 1e-3


def test_bearing_coa_ignores_undefined_levels_and_is_nan_without_any():
    lo, hi = fuzzy.tri_cut([[50.0, 4.0, 4.0]], LEVELS)
    d = np.zeros(lo.shape, dtype=bool)
    assert np.isnan(fuzzy.coa_angle(LEVELS, lo, hi, d)[0])
    # only the upper half defined (as when the lower cuts contain l = 0): still centred on 50°
    d[:, 10:] = True
    lo2, hi2 = np.where(d, lo, -130.0), np.where(d, hi, 230.0)
    assert_allclose(fuzzy.coa_angle(LEVELS, lo2, hi2, d), [50.0], atol=1e-9)


def test_crisp_bearing_coa_is_the_core_value_in_0_360():
    lo = np.full((1, 21), -30.0)
    assert_allclose(fuzzy.coa_angle(LEVELS, lo, lo, np.ones((1, 21), bool)), [330.0])


def test_coa_does_not_depend_on_the_order_of_the_levels():
    lo, hi = fuzzy.tri_cut([[10.0, 2.0, 5.0], [40.0, 3.0, 1.0]], LEVELS)
    perm = np.random.default_rng(4).permutation(len(LEVELS))
    d = np.ones(lo.shape, dtype=bool)
    assert_allclose(fuzzy.coa(LEVELS[perm], lo[:, perm], hi[:, perm]), fuzzy.coa(LEVELS, lo, hi), rtol=1e-12)
    assert_allclose(fuzzy.coa_angle(LEVELS[perm], lo[:, perm], hi[:, perm], d[:, perm]),
                    fuzzy.coa_angle(LEVELS, lo, hi, d), atol=1e-12)
