"""The G1 standing under PD (the striker's stance gains, both engines) for 5 s, then the
scripted forehand (2 s): joint trajectories and base position, Drake vs MuJoCo."""

from __future__ import annotations

import pytest

from hb_drake.config import load_config
from rigs.parity.scenarios import stance_swing

pytestmark = pytest.mark.slow  # seconds of whole-robot simulation in both engines

JOINT_RMS_RAD = 0.05  # the parity bound on the joint-angle RMS gap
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


def test_stance_then_forehand_with_feedforward_agree_and_track_better():
    """The same swing with the inverse-dynamics feedforward in both engines (Drake: actuation
    input; MuJoCo: folded into the position control): the engines still agree, and each tracks
    the targets better than with PD alone (measured 1 s stance: RMS 0.0100 -> 0.0092 rad in
    Drake, 0.0095 -> 0.0086 in MuJoCo; engine gap 0.0008 rad)."""
    cfg = load_config()
    pd = stance_swing(cfg, stance_s=1.0)
    ff = stance_swing(cfg, stance_s=1.0, feedforward=True)
    assert not ff.fell and ff.feedforward
    assert ff.joint_rms_rad < JOINT_RMS_RAD and ff.worst_joint_rms_rad < JOINT_RMS_RAD
    assert ff.base_max_gap_m < BASE_GAP_M
    assert ff.tracking_rms_drake_rad < 0.97 * pd.tracking_rms_drake_rad
    assert ff.tracking_rms_mujoco_rad < 0.97 * pd.tracking_rms_mujoco_rad


def test_table_gains_fall_alike_in_both_engines():
    """Reported difference: with the table's own 10 Hz gains the PD-only stance falls in both
    engines (measured 1.25 / 1.25 s); until the fall they agree (2 mrad over the first second),
    through it they drift apart (base 1.1 cm apart at 2.5 s with SAP; with MuJoCo's impratio 1
    it was 1.8 cm, and 4.3 cm with Drake's lagged approximation)."""
    from rigs.parity.scenarios import table_gain_stance

    r = table_gain_stance(load_config())
    assert r.fall_time_drake_s < 2.0 and r.fall_time_mujoco_s < 2.0  # both fall
    assert abs(r.fall_time_drake_s - r.fall_time_mujoco_s) < 0.1
    assert r.joint_rms_first_s_rad < 0.01
