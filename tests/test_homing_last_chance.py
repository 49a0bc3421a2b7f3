"""The last chance of a run whose exploratory moves are spent (``homing.last_step``): a tentative
answer (the echoes fixed its pose on fewer feature pairs than carry it) of at least
LAST_MIN_PAIRS pairs whose echoes' pose leads the next distinct one by LAST_MIN_LEAD is driven
on for a step bounded by its σ, rather than the run stopping there. Every expected step follows
from the rule's definition (l − σ_v, at least l / 2 and min(l, NEAR_MM), at most
LAST_STEP_MAX_MM; σ_v = √(σ_l² + (l·σ_α)²))."""

import dataclasses
import math

import numpy as np
import pytest

from omnihoming import homing
from omnihoming.method import echofit, rotation
from omnihoming.method.solve import Solution


def _echo_answer(l_mm, used=2, inliers=0.7, alternative=0.5, sigma_l=8.0, sigma_alpha=0.5,
                 n_target=7, alpha=110.0, phi=300.0):
    unc = {"pairs_used": used, "agreement": 0.0, "l_sigma_mm": sigma_l,
           "alpha_sigma_deg": sigma_alpha}
    ans = Solution(mode="robust", l_mm=l_mm, alpha_deg=alpha,
                   home_heading_deg=(alpha + 180.0 - phi) % 360.0, answerable=True, reason=None,
                   uncertainty=unc, n_target=n_target, rotation=rotation.given(phi, 0.5))
    x, y = l_mm * math.cos(math.radians(alpha)), l_mm * math.sin(math.radians(alpha))
    fit = echofit.EchoFit(phi_deg=phi, d_mm=np.array([x, y]), cov=np.eye(3), inliers=inliers)
    evidence = {"echo_inliers": inliers}
    if alternative is not None:
        evidence["echo_alternative_inliers"] = alternative
    ans.rotation = dataclasses.replace(rotation.given(phi, 0.5), echo=fit, evidence=evidence)
    return ans


def test_a_clear_tentative_answer_of_two_pairs_is_the_last_chance():
    assert (homing.LAST_MIN_PAIRS, homing.LAST_MIN_LEAD, homing.LAST_STEP_MAX_MM) == (2, 0.05, 1500.0)
    ans = _echo_answer(834.0)
    # remembered, not driven on, as any tentative answer (two pairs are below ECHO_MIN_PAIRS = 3)
    assert not homing.supports(ans)[0] and homing.weak_step(ans) is None
    assert homing.tentative(ans) is not None
    # 834 mm, σ_l 8, σ_α 0.5°: σ_v = √(8² + (834 · 0.0087266)²) = √(64 + 52.97) = 10.82 mm
    across = 834.0 * math.radians(0.5)
    assert homing.last_step(ans) == pytest.approx(834.0 - math.hypot(8.0, across))
    # no alternative pose at all: the lead is the share laid (0.7)
    assert homing.last_step(_echo_answer(834.0, alternative=None)) == pytest.approx(834.0 - math.hypot(8.0, across))
    # 2400 mm: l − σ_v is capped at LAST_STEP_MAX_MM
    assert homing.last_step(_echo_answer(2400.0)) == 1500.0
    # near the place (250 mm ≤ NEAR_MM): the whole of it
    assert homing.last_step(_echo_answer(250.0, sigma_l=30.0)) == pytest.approx(250.0)
    # a wide σ: 800 mm, σ_l 390 (under half of l, as a tentative answer asks), σ_α 30°: σ_v 563,
    # l − σ_v = 237 < l / 2: l / 2
    assert homing.last_step(_echo_answer(800.0, sigma_l=390.0, sigma_alpha=30.0)) == pytest.approx(400.0)


def test_what_is_not_the_last_chance():
    # one pair or none (100 right, 7 wrong and 10 right, 6 wrong on go's captures)
    assert homing.last_step(_echo_answer(834.0, used=1)) is None
    assert homing.last_step(_echo_answer(834.0, used=0)) is None
    # the echoes lay another pose about as well: a lead of 0.04 < 0.05; 0.06 is enough
    assert homing.last_step(_echo_answer(834.0, inliers=0.56, alternative=0.52)) is None
    assert homing.last_step(_echo_answer(834.0, inliers=0.61, alternative=0.55)) is not None
    # not tentative: three pairs (carried, driven the whole way), a place of 16 features or more,
    # σ_l over half the distance
    assert homing.last_step(_echo_answer(834.0, used=3)) is None
    assert homing.last_step(_echo_answer(834.0, n_target=16)) is None
    assert homing.last_step(_echo_answer(834.0, sigma_l=420.0)) is None
