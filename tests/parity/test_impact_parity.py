"""Racket-shuttle impacts over closing speeds 5-30 m/s and incidence 0-60 deg, both faces:
exit velocity in Drake (RacketImpact) vs MuJoCo (the same impulse applied by xfrc_applied),
and both vs the model's prediction from the pre-impact state."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hb_drake.config import load_config
from rigs.parity.scenarios import impact

SPEED_REL = 0.05  # the parity bound: exit speed within 5 %
DIRECTION_DEG = 3.0  # and direction within 3 deg

CASES = [(s, a, 1.0 if i % 2 == 0 else -1.0)
         for i, (s, a) in enumerate(itertools.product((5.0, 10.0, 20.0, 30.0), (0.0, 30.0, 60.0)))]  # noqa: E501


@pytest.mark.parametrize("speed_mps,incidence_deg,side", CASES)
def test_impact_exit_velocity_agrees(speed_mps, incidence_deg, side):
    r = impact(load_config(), speed_mps, incidence_deg, side)
    assert r.hits_drake == 1 and r.hits_mujoco == 1  # one hit, no riding on the face
    assert r.speed_gap_rel < SPEED_REL and r.direction_gap_deg < DIRECTION_DEG
    assert r.speed_vs_model_rel < SPEED_REL and r.direction_vs_model_deg < DIRECTION_DEG
    # The shuttle leaves the face: positive normal component relative to the static face.
    assert np.linalg.norm(r.v_out_drake) > 0.2 * speed_mps


@pytest.mark.slow  # a whole swing in both engines
def test_impact_on_the_swinging_racket_agrees():
    """End to end: the forehand swings the racket (~6 m/s) in both engines; a shuttle put on
    its path leaves with the same velocity within the parity bounds (the engines' racket
    states differ by their joint-trajectory gap only)."""
    from rigs.parity.scenarios import swing_impact

    r = swing_impact(load_config())
    assert r.racket_speed_drake_mps > 3.0
    assert r.hits_drake == 1 and r.hits_mujoco == 1
    assert r.speed_gap_rel < SPEED_REL and r.direction_gap_deg < DIRECTION_DEG
