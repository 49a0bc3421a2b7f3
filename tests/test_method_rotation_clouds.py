"""Within one estimate each scan's echo cloud is made once (``rotation._clouds``): the echoes'
pose, their refinement and their check of the features' pose read the same clouds, and the answer
is the one that making them anew at every read gives."""

from omnihoming.evaluation import changed
from omnihoming.method import echofit, rotation
from omnihoming.method.config import DEFAULT
from omnihoming.method.solve import estimate_rotation

# (the wider search where the echoes would refuse and the two checks that yield to the net share
# and the light off: with them room 153012 pair 1 is answered by the echoes' own pose, 30 mm off
# with σ_v 207 mm, and the check of the features' pose that makes the third read does not run)
_CFG = DEFAULT.replace(echo_wide_phis=0, echo_joint_bare_net=0.0, echo_joint_support=False)


def _estimate_counting(monkeypatch, sp):
    """The estimate of ``sp`` and the scans whose cloud it made, in order."""
    made, real = [], echofit.cloud

    def cloud(scan, cfg):
        made.append(scan)
        return real(scan, cfg)

    monkeypatch.setattr(echofit, "cloud", cloud)
    return estimate_rotation(sp.target, sp.current, _CFG), made


def test_an_estimate_that_reads_the_echoes_twice_makes_each_scans_cloud_once(monkeypatch):
    # Room 153012 pair 1 (everything changed; the echoes' tests' development room): the features
    # fix a pose on 3.5 pairs, so the range profiles' whole registration and the echoes' fits run
    # (``_echo_pose``), they leave the pose undecided so the registration poses' next
    # translations are fitted too (``_more_translations``), and then the echoes are laid from the
    # features' pose (the check that refutes it): three reads of both clouds.
    sp = changed.room_changed_pairs(153012, [1], "all", "evaluation")[0]
    rot, made = _estimate_counting(monkeypatch, sp)
    assert [id(s) for s in made] == [id(sp.target), id(sp.current)]
    assert rot.evidence["echo_more_starts"] > 0  # the second read happened
    assert "echo_left_deg" in rot.evidence  # and the third
    # made anew at every read, the clouds give the same answer, figure for figure
    monkeypatch.setattr(rotation, "_clouds", lambda sc, t, c, cfg: (echofit.cloud(t, cfg),
                                                                     echofit.cloud(c, cfg)))
    again, made_again = _estimate_counting(monkeypatch, sp)
    assert len(made_again) == 6
    assert (again.fixed, again.phi_deg, again.sigma_deg, again.reason) == (
        rot.fixed, rot.phi_deg, rot.sigma_deg, rot.reason)
    assert again.evidence == rot.evidence
