"""The G1 standing under PD (the striker's stance gains, both engines) for 5 s, then the
scripted forehand (2 s): joint trajectories and base position, Drake vs MuJoCo."""

from __future__ import annotations

from hb_drake.config import load_config
from hb_drake.parity.scenarios import stance_swing

JOINT_RMS_RAD = 0.05  # issue 7.3
BASE_GAP_M = 0.02


def test_stance_then_forehand_agree():
    r = stance_swing(load_config())
    print(r)
    assert not r.fell
    assert r.joint_rms_rad < JOINT_RMS_RAD
    assert r.worst_joint_rms_rad < JOINT_RMS_RAD
    assert r.base_max_gap_m < BASE_GAP_M
    # The swing is not trivial: the arm lags its targets (so the comparison has something to see).
    assert r.tracking_rms_drake_rad > 1e-3
