"""The bench's sparse-room timing pair (``bench.core.SPARSE_TIMING``) is what ``rotation_sparse_ms``
says it times: a sparse room's pair whose features fix no rotation, so that the range profiles'
whole registration and the echoes' fits from every start run."""

from omnihoming.bench import core
from omnihoming.method import echofit, ranges
from omnihoming.method.solve import estimate_rotation


def test_the_sparse_timing_pair_runs_the_whole_registration_and_every_echo_fit(monkeypatch):
    sp = core._sparse_pair()
    assert sp.current.meta["change"] == "unchanged"
    assert len(sp.target.features) < 16 and len(sp.current.features) < 16  # a sparse room
    regs, laid_from = [], []
    real_reg, real_fit = ranges.register, echofit.fit

    def reg(*a, **k):
        regs.append(k.get("near_deg"))
        return real_reg(*a, **k)

    def fit(tc, cc, phi, d, cfg):
        laid_from.append(phi)  # one echoes' fit per start (the registration's poses, the features')
        return real_fit(tc, cc, phi, d, cfg)

    monkeypatch.setattr(ranges, "register", reg)
    monkeypatch.setattr(echofit, "fit", fit)
    rot = estimate_rotation(sp.target, sp.current)
    assert None in regs  # the registration over every φ, not only the check near a fixed one
    assert len(set(laid_from)) >= 2  # the echoes laid from several starts
    assert "echo_alternative_inliers" in rot.evidence
