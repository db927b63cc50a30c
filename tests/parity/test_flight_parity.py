"""Free shuttle flight, 1.5 s, at several speeds and k: Drake (plant + ShuttleAerodynamics) vs
MuJoCo (xfrc_applied drag per step), and both vs the analytic RK4 flight model."""

from __future__ import annotations

import pytest

from hb_drake.config import load_config
from rigs.parity.scenarios import free_flight

pytestmark = pytest.mark.slow  # full flights in both engines

PARITY_BOUND_M = 0.005  # the engines' trajectories within 5 mm of each other
# Both engines integrate semi-implicit Euler at 1 kHz; hb_drake.physics.drag.propagate is RK4.
# Their gap is the Euler step's O(dt) error, growing with speed: measured 1.2 / 2.5 / 4.5 cm
# after 1.5 s at 8 / 18 / 30 m/s (2026-12-14). It is what an analytic (RK4) flight, e.g. the
# estimator's prediction or an analytic training env, differs from either engine by.
EULER_VS_RK4_BOUND_M = 0.06


@pytest.mark.parametrize("speed_mps,k_per_m,elevation_deg",
                         [(8.0, 0.15, 75.0), (18.0, 0.22, 50.0), (30.0, 0.30, 50.0)])
def test_free_flight_engines_agree(speed_mps, k_per_m, elevation_deg):
    r = free_flight(load_config(), speed_mps, k_per_m, elevation_deg=elevation_deg)
    print(r)
    assert r.max_engine_gap_m < PARITY_BOUND_M
    assert r.max_drake_vs_rk4_m < EULER_VS_RK4_BOUND_M
    assert r.max_mujoco_vs_rk4_m < EULER_VS_RK4_BOUND_M
