"""Foot-floor friction: the horizontal push on both standing feet at which they start to
slide, Drake vs MuJoCo (and vs Coulomb's mu M g / 2)."""

from __future__ import annotations

import pytest

from hb_drake.config import load_config
from rigs.parity.scenarios import foot_slide

pytestmark = pytest.mark.slow  # a push sweep in both engines

GAP_REL = 0.10  # the parity bound: within 10 %
# Onset = feet faster than 5 cm/s while the push ramps at 100 N/s: the detection lags the true
# Coulomb limit by the time to accelerate, ~8 N (6 %) in both engines alike.
VS_COULOMB_REL = 0.12
# MuJoCo's soft friction creeps below the limit (elliptic cone, impratio 10): measured 0.65 mm/s
# (Drake, SAP: 0.005 mm/s), 2026-12-24; 6.6 mm/s at impratio 1, ~19 mm/s with the pyramidal cone.
CREEP_MPS = 0.002


def test_slide_onset_agrees():
    r = foot_slide(load_config())
    print(r)
    assert r.gap_rel < GAP_REL
    for f in (r.slide_force_drake_N, r.slide_force_mujoco_N):
        assert abs(f - r.coulomb_force_N) / r.coulomb_force_N < VS_COULOMB_REL
    assert r.creep_mujoco_mps < CREEP_MPS and r.creep_drake_mps < CREEP_MPS
