"""The inverted pendulum's CoM path: it carries the planned ZMP, and it rests where the ZMP does."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.control.lipm import lipm_com_path, lipm_zmp


def test_the_com_path_needs_exactly_the_planned_zmp():
    """A smooth weight shift to one foot and back: the ZMP that the computed CoM path needs
    (its acceleration through the pendulum) is the planned one, to the grid's accuracy, and the
    CoM moves less far than the ZMP does (it never has to stand over the foot)."""
    dt, z = 0.005, 0.7
    t = np.arange(0.0, 3.0, dt)
    s = np.clip((t - 1.0) / 0.25, 0.0, 1.0) - np.clip((t - 1.6) / 0.25, 0.0, 1.0)
    zmp = np.column_stack([np.zeros_like(t), -0.11 * (3 * s**2 - 2 * s**3)])
    com = lipm_com_path(zmp, dt, z)
    acc = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0)
    need = lipm_zmp(com, acc, z)
    assert np.abs(need - zmp)[5:-5].max() < 2e-3
    assert 0.03 < -com[:, 1].min() < 0.11
    # At rest where the ZMP rests (before the shift's anticipation, after its settling).
    assert abs(com[0, 1]) < 2e-3 and abs(com[-1, 1]) < 2e-3


def test_constant_zmp_is_a_standing_com():
    zmp = np.tile([0.2, -0.1], (50, 1))
    np.testing.assert_allclose(lipm_com_path(zmp, 0.01, 0.7), zmp, atol=1e-12)


def test_bad_inputs_raise():
    with pytest.raises(ValueError):
        lipm_com_path(np.zeros((10, 3)), 0.01, 0.7)
    with pytest.raises(ValueError):
        lipm_com_path(np.zeros((10, 2)), 0.0, 0.7)
