"""The CoM path whose ZMP stays in the support polygons: the pendulum's physics, the polygons, the
push before a weight shift, and no path where the time is too short."""

from __future__ import annotations

import numpy as np
import pytest

from hb_drake.control.lipm import GRAVITY_MPS2
from hb_drake.control.zmp_com_plan import com_path_in_support, support_halfplanes, zmp_operator

DT_S, Z_C_M = 0.01, 0.65
# Two soles 5 cm wide and 17 cm long, centres 0.2 m apart (y = +-0.1 m): the G1's soles.
LEFT = np.array([[-0.05, 0.075], [0.12, 0.075], [0.12, 0.125], [-0.05, 0.125]])
RIGHT = LEFT - [0.0, 0.2]


def _shift_onto_right(t_shift_s: float, t_single_s: float, margin_m: float = 0.01):
    """Polygons and the wanted ZMP of a shift from the middle onto the right sole, a single
    support on it, and the shift back, each leg of it ``t_shift_s``."""
    n_a, n_s = int(round(t_shift_s / DT_S)), int(round(t_single_s / DT_S))
    both = support_halfplanes(np.vstack([LEFT, RIGHT]), margin_m)
    right = support_halfplanes(RIGHT, margin_m)
    y_r = RIGHT[:, 1].mean()
    ramp = np.linspace(0.0, y_r, n_a)
    y = np.concatenate([ramp, np.full(n_s, y_r), ramp[::-1]])
    x = np.full(len(y), 0.035)
    polys = [both] * n_a + [right] * n_s + [both] * n_a
    return np.column_stack([x, y]), polys, slice(n_a, n_a + n_s)


def test_support_halfplanes_contain_the_shrunk_hull():
    A, b = support_halfplanes(RIGHT, 0.01)
    assert np.all(A @ RIGHT.mean(axis=0) <= b)  # the centre is inside
    assert not np.all(A @ RIGHT[0] <= b)  # a corner is not, once shrunk
    # 1.5 cm inside the 2.5 cm half width: inside; 1.5 cm outside it: not.
    assert np.all(A @ [0.0, -0.1 + 0.015] <= b) and not np.all(A @ [0.0, -0.1 + 0.035] <= b)
    with pytest.raises(ValueError, match="shape"):
        support_halfplanes(RIGHT[:2], 0.0)


def test_zmp_operator_is_the_pendulum():
    """On c(t) = cosh(w t) with its ZMP p = c - c'' / w^2 = 0 (the pendulum falling away from a
    ZMP at the origin), the operator gives p ~ 0 (the central difference's error is
    (w dt)^2 / 12 ~ 1.3e-4 of c'' here)."""
    n = 60
    w = np.sqrt(GRAVITY_MPS2 / Z_C_M)
    c = np.cosh(w * DT_S * np.arange(n))
    L, D2 = zmp_operator(n, DT_S, Z_C_M)
    assert np.all(np.abs(L @ c)[1:-1] < 1e-3 * c[1:-1])
    np.testing.assert_allclose((D2 @ c)[1:-1], w * w * c[1:-1], rtol=1e-3)
    with pytest.raises(ValueError):
        zmp_operator(2, DT_S, Z_C_M)


def test_weight_shift_keeps_the_zmp_in_support_and_pushes_first():
    zmp_des, polys, single = _shift_onto_right(0.25, 0.3)
    c0 = zmp_des[0]
    out = com_path_in_support(zmp_des, polys, DT_S, Z_C_M, c0, c0)
    assert out is not None
    com, zmp = out
    # The ZMP inside every grid time's polygon (the solver's tolerance aside).
    for (A, b), p in zip(polys, zmp):
        assert np.all(A @ p <= b + 1e-6)
    # At rest at both ends, at the given points.
    np.testing.assert_allclose(com[:2], [c0, c0], atol=1e-7)
    np.testing.assert_allclose(com[-2:], [c0, c0], atol=1e-7)
    # The CoM moves toward the stance (right) foot, and to get it going the ZMP first moves the
    # other way (left of where the CoM starts): the push a weight shift begins with.
    assert com[single, 1].min() < c0[1] - 0.03
    assert zmp[:10, 1].max() > c0[1] + 0.005
    # The same shift walked by the CoM itself would need a ZMP outside the feet (by more than
    # 5 cm) where it starts and stops.
    L, _ = zmp_operator(len(zmp_des), DT_S, Z_C_M)
    walked = np.column_stack([L @ zmp_des[:, 0], L @ zmp_des[:, 1]])
    assert max(float((A @ p - b).max()) for (A, b), p in zip(polys, walked)) > 0.05


def test_no_path_when_the_shift_is_too_fast():
    """A 20 ms shift onto one sole cannot move the CoM there with the ZMP inside the feet."""
    zmp_des, polys, _ = _shift_onto_right(0.02, 0.3)
    assert com_path_in_support(zmp_des, polys, DT_S, Z_C_M, zmp_des[0], zmp_des[0]) is None


def test_bad_input():
    zmp_des, polys, _ = _shift_onto_right(0.25, 0.3)
    with pytest.raises(ValueError, match="polygons"):
        com_path_in_support(zmp_des, polys[:-1], DT_S, Z_C_M, zmp_des[0], zmp_des[0])
