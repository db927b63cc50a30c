"""Free shuttle flight, 1.5 s, at several speeds and k: the same launch in Drake (plant +
ShuttleAerodynamics), in MuJoCo (xfrc_applied drag per step) and in the training env's analytic
shuttle (training.env.shuttle_flight) flies the same path, the step law
(hb_drake.physics.flight), to rounding."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.config import load_config
from hb_drake.models.string_bed import default_string_bed_params
from rigs.parity.scenarios import free_flight
from training.env.shuttle_flight import NetGeometry, RacketSamples, ShuttleBatch

pytestmark = pytest.mark.slow  # full flights in both engines

SAME_PATH_M = 1e-9  # the engines and the env agree with the law to rounding over 1.5 s


def _env_path(config, p0, v0, k, n_steps):
    """The env's shuttle flown from (p0, v0), one sample per physics step, racket far away."""
    dt = config.sim.time_step_s
    batch = ShuttleBatch(1, default_string_bed_params(config),
                         NetGeometry(bottom_m=0.0, top_m=0.0, half_width_m=-1.0),
                         (8.0, 0.0, 1.0))  # fmt: skip
    batch.launch(np.arange(1), np.asarray(p0)[None], np.asarray(v0)[None], np.array([k]))
    far = RacketSamples(np.full((1, 2, 3), [-50.0, 0.0, 10.0]),
                        np.tile([1.0, 0.0, 0.0, 0.0], (1, 2, 1)), np.zeros((1, 2, 3)),
                        np.zeros((1, 2, 3)))  # fmt: skip
    path = [batch.p_m[0].copy()]
    for i in range(n_steps):
        batch.physics_step(far, 0, np.array([i * dt]), dt)
        path.append(batch.p_m[0].copy())
    return np.array(path)


@pytest.mark.parametrize("speed_mps,k_per_m,elevation_deg",
                         [(8.0, 0.15, 75.0), (18.0, 0.22, 50.0), (30.0, 0.30, 50.0)])
def test_same_launch_same_path_in_drake_mujoco_and_the_env(speed_mps, k_per_m, elevation_deg):
    cfg = load_config()
    r = free_flight(cfg, speed_mps, k_per_m, elevation_deg=elevation_deg)
    p_env = _env_path(cfg, r.p_drake_m[0], r.v0_C_mps, k_per_m, len(r.p_drake_m) - 1)
    print(r, f"env vs drake {np.abs(p_env - r.p_drake_m).max():.3g} m")
    assert len(r.p_drake_m) == 1501
    assert r.max_drake_vs_law_m < SAME_PATH_M
    assert r.max_mujoco_vs_law_m < SAME_PATH_M
    assert r.max_engine_gap_m < SAME_PATH_M
    assert np.linalg.norm(p_env - r.p_drake_m, axis=1).max() < SAME_PATH_M
    assert np.linalg.norm(p_env - r.p_mujoco_m, axis=1).max() < SAME_PATH_M
