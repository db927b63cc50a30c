"""Plane-crossing prediction against the step law's own crossing (its path is straight within a
step)."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.physics.flight import LAW_STEP_S, law_flight
from hb_drake.physics.plane_crossing import predict_plane_crossing


def _reference(p0, v0, k, x_plane):
    """(time, position) where the law's path first passes x_plane toward -x."""
    p, _ = law_flight(p0, v0, k, 3000)
    n = int(np.flatnonzero(p[:, 0] <= x_plane)[0])
    f = (p[n - 1, 0] - x_plane) / (p[n - 1, 0] - p[n, 0])
    return (n - 1 + f) * LAW_STEP_S, p[n - 1] + f * (p[n] - p[n - 1])


@pytest.mark.parametrize("k", [0.15, 0.3])
def test_crossing_matches_the_law(k):
    p0, v0 = np.array([4.0, 0.5, 1.3]), np.array([-16.0, -0.4, 9.0])
    c = predict_plane_crossing(p0, v0, k, -1.5)
    t_ref, p_ref = _reference(p0, v0, k, -1.5)
    assert c.found and p_ref[2] > 0.5
    assert abs(c.dt_s - t_ref) < 3e-5 and np.linalg.norm(c.p_C_m - p_ref) < 2e-4
    assert c.p_C_m[0] == pytest.approx(-1.5, abs=1e-9)


def test_not_found_cases_and_bad_input():
    p0 = np.array([4.0, 0.0, 1.3])
    assert not predict_plane_crossing(p0, [-3.0, 0, 1.0], 0.2, -2.5).found   # floor first
    assert not predict_plane_crossing(p0, [5.0, 0, 5.0], 0.2, -2.5).found    # moving away
    assert not predict_plane_crossing([-3.0, 0, 1.3], [-5.0, 0, 3.0], 0.2, -2.5).found  # past
    assert not predict_plane_crossing(p0, [-16.0, 0, 9.0], 0.2, -2.5, horizon_s=0.2).found
    with pytest.raises(ValueError, match="non-finite"):
        predict_plane_crossing([np.nan, 0, 1], [-5.0, 0, 0], 0.2, -2.5)
    with pytest.raises(ValueError, match="k must be >= 0"):
        predict_plane_crossing(p0, [-5.0, 0, 0], -0.2, -2.5)
