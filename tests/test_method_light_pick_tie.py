"""A pose the light took under the bar between two positions of one turn (``rotation._light_pick_tie``):
their difference joins σ, as where the edges chose between two such positions."""

import numpy as np
import pytest

from omnihoming.evaluation import changed
from omnihoming.evaluation.evaluate import confident_wrong, error_and_sigma
from omnihoming.method import rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import solve

OFF = DEFAULT.replace(echo_light_pick_tie=False)


@pytest.mark.slow
@pytest.mark.parametrize("twin", [False, True])
def test_a_light_pick_between_two_positions_of_one_turn_says_so_in_its_sigma(twin):
    # Room 1159005 pair 2 and its twin (sparse, everything changed; fresh development rooms
    # 1155000 onwards): the echoes' best poses lay under half of them (0.42 and 0.41), the light
    # took one (0.76 and 0.94) over a runner-up of the same turn 1.1 m away (0.38 and 0.36 laid):
    # the turn 0.6° and 3.8° off, the place 537 and 529 mm off with σ_v 9 and 41 mm. With the
    # runner-up's difference in σ: 483 and 459 mm off with σ_v 970 and 981 mm.
    pair = changed.room_changed_pairs(1159005, [2], "all", "sparse", unchanged=True)[0]
    sp = pair[1] if twin else pair[0]
    before = solve(sp.target, sp.current, "robust", cfg=OFF)
    assert before.answerable and before.rotation.evidence.get("echo_light_under_bar")
    assert confident_wrong(*error_and_sigma(before, sp))
    sol = solve(sp.target, sp.current, "robust")
    err, sig = error_and_sigma(sol, sp)
    assert sol.answerable and not confident_wrong(err, sig) and err <= 2.0 * sig
    assert sol.rotation.evidence["echo_tie_spread_mm"] > 1000.0


def _fit(phi, d):
    return rotation.echofit.EchoFit(phi, np.asarray(d, float), np.eye(3), 0.4)


def test_only_a_runner_up_of_the_same_turn_joins():
    # the runner-up 1.8° away (within rot_distinct_deg) at another C − T: its distance is kept;
    # one of another turn, none, or off: nothing
    figures = {}
    rotation._light_pick_tie(_fit(99.1, (800.0, 0.0)), _fit(97.3, (0.0, 600.0)), figures, DEFAULT)
    assert figures["echo_tie_spread_mm"] == pytest.approx(1000.0)
    for alt, cfg in ((_fit(99.1 + 2 * DEFAULT.rot_distinct_deg, (0.0, 600.0)), DEFAULT), (None, DEFAULT),
                     (_fit(97.3, (0.0, 600.0)), OFF)):
        figures = {}
        rotation._light_pick_tie(_fit(99.1, (800.0, 0.0)), alt, figures, cfg)
        assert "echo_tie_spread_mm" not in figures
