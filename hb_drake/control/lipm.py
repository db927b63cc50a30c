"""The linear inverted pendulum (LIPM): the centre-of-mass path that a planned centre of pressure
(ZMP) carries, for the footwork's weight shifts.

With the CoM at constant height z_c, the horizontal CoM c and the ZMP p obey
c'' = w^2 (c - p), w = sqrt(g / z_c) (Kajita et al., "Biped walking pattern generation by using
preview control of zero-moment point", ICRA 2003, eq. 1). The footwork plans where the support
is (the ZMP path: the weighted centroid of the planted feet); walking the CoM along that same
path instead would need a ZMP far outside the feet wherever the path accelerates (a 0.1 m
shift in 0.25 s asks for a centre of pressure 0.7 m away). The bounded solution of the ODE for
a ZMP path held at its end values before and after is

    c(t) = integral (w / 2) exp(-w |t - s|) p(s) ds,

the CoM that starts moving before the ZMP does and never needs a centre of pressure other than
the planned one. It is computed here as the two-point boundary-value problem on a grid padded
by ``pad_s`` of held ZMP on both sides (the kernel's tail beyond 1.5 s is e^-5.5 of it), a
tridiagonal solve (``scipy.linalg.solve_banded``).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded

from hb_drake.physics.drag import GRAVITY_C_MPS2

GRAVITY_MPS2 = -float(GRAVITY_C_MPS2[2])


def lipm_com_path(zmp_xy_m: np.ndarray, dt_s: float, com_height_m: float,
                  pad_s: float = 1.5) -> np.ndarray:  # fmt: skip
    """The CoM's horizontal path (N, 2) (m) of a ZMP path ``zmp_xy_m`` (N, 2) sampled every
    ``dt_s``, for a pendulum of height ``com_height_m``; the ZMP is held at its first and last
    values for ``pad_s`` before and after."""
    p = np.asarray(zmp_xy_m, float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"zmp_xy_m must have shape (N >= 2, 2), got {p.shape}")
    if not (dt_s > 0.0 and com_height_m > 0.0):
        raise ValueError("dt_s and com_height_m must be positive")
    n_pad = int(np.ceil(pad_s / dt_s))
    P = np.concatenate([np.repeat(p[:1], n_pad, 0), p, np.repeat(p[-1:], n_pad, 0)])
    n = len(P)
    w2h2 = GRAVITY_MPS2 / com_height_m * dt_s * dt_s
    # (c[i-1] - 2 c[i] + c[i+1]) - w^2 dt^2 c[i] = -w^2 dt^2 p[i]; c = p at both padded ends.
    ab = np.zeros((3, n))
    ab[0, 2:] = 1.0
    ab[1, :] = -(2.0 + w2h2)
    ab[2, :-2] = 1.0
    ab[1, 0] = ab[1, -1] = 1.0
    rhs = -w2h2 * P
    rhs[0], rhs[-1] = P[0], P[-1]
    c = solve_banded((1, 1), ab, rhs)
    return c[n_pad:n_pad + len(p)]


def lipm_zmp(com_xy_m: np.ndarray, com_acc_xy_mps2: np.ndarray, com_height_m: float) -> np.ndarray:
    """The ZMP (..., 2) that a CoM at ``com_xy_m`` accelerating at ``com_acc_xy_mps2`` needs."""
    return np.asarray(com_xy_m) - np.asarray(com_acc_xy_mps2) * com_height_m / GRAVITY_MPS2
