"""The centre-of-mass path of a leg plan as a small QP: the linear inverted pendulum's CoM whose
zero-moment point stays inside the support polygon at every grid time, at rest at both ends.

With the CoM at constant height z_c the horizontal CoM c and the ZMP p obey
p = c - c'' / w^2, w = sqrt(g / z_c) (Kajita et al., "Biped walking pattern generation by using
preview control of zero-moment point", ICRA 2003, eq. 1). On the plan's grid (step dt) with the
central second difference for c'', p is linear in the CoM samples, so

    min   sum_i |p_i - p_des_i|^2 + w_acc sum_i dt^2 |c''_i|^2
    s.t.  A_i p_i <= b_i                      the support polygon at t_i (shrunk by a margin)
          c_0 = c_1 = c_start, c_N-2 = c_N-1 = c_end      at rest at both ends

is a QP in c (2N unknowns), solved with Drake's MathematicalProgram (Clarabel). p_des is the
planned support path (the weighted centroid of the planted feet). A weight shift onto one foot
then starts with the ZMP moving toward the other foot, the push that sets the CoM moving toward
the stance foot, and a foot lifts only with the ZMP inside the other sole: the balance QP,
tracking this CoM, asks for a centre of pressure it can make. Why not the bounded pendulum
response to p_des (``hb_drake.control.lipm``): it moves the CoM before the plan starts and after
it ends, and blending it in from rest asks for a ZMP outside the feet when the shift is fast.

Infeasible (no ZMP path inside the polygons brings the CoM from rest to rest in the time
given): :func:`com_path_in_support` returns None, and the caller plans no such move.
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram
from scipy.spatial import ConvexHull

from hb_drake.control.lipm import GRAVITY_MPS2
from hb_drake.models.drake_plant import foot_contact_points_F


def support_halfplanes(corners_xy_m: np.ndarray, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(A (k, 2), b (k,)): the convex hull of ``corners_xy_m`` (n >= 3, 2) as A p <= b, each edge
    moved ``margin_m`` inward (a margin wider than the polygon leaves it empty)."""
    pts = np.asarray(corners_xy_m, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise ValueError(f"corners_xy_m must have shape (n >= 3, 2), got {pts.shape}")
    eq = ConvexHull(pts).equations  # n . x + d <= 0 inside, n unit
    return eq[:, :2].copy(), -eq[:, 2] - margin_m


def support_polygon(X_feet_W, weights, handles, margin_m: float):
    """(A, b) of :func:`support_halfplanes`: the convex hull of the sole contact points (xy, W)
    of the feet with a support weight > 0, at poses ``X_feet_W`` (left, right), shrunk by
    ``margin_m``."""
    pts = foot_contact_points_F()
    corners = [(X.rotation().matrix() @ pts[b.name()].T).T[:, :2] + X.translation()[:2]
               for X, b, w in zip(X_feet_W, handles.feet, weights) if w > 0.0]
    if not corners:
        raise ValueError("a support polygon needs a foot with a support weight > 0")
    return support_halfplanes(np.concatenate(corners), margin_m)


def zmp_operator(n: int, dt_s: float, com_height_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(L, D2) (n, n each): the ZMP samples p = L c and the accelerations c'' = D2 c of CoM
    samples c (one axis), the central second difference (the end rows repeat their neighbours':
    the plan holds the CoM at rest there)."""
    if n < 3:
        raise ValueError(f"need at least 3 grid times, got {n}")
    if not (dt_s > 0.0 and com_height_m > 0.0):
        raise ValueError("dt_s and com_height_m must be positive")
    k = com_height_m / GRAVITY_MPS2 / (dt_s * dt_s)
    D2 = np.zeros((n, n))
    for i in range(1, n - 1):
        D2[i, i - 1:i + 2] = (1.0, -2.0, 1.0)
    D2[0] = D2[1]
    D2[-1] = D2[-2]
    return np.eye(n) - k * D2, D2 / (dt_s * dt_s)


def com_path_in_support(zmp_des_xy_m: np.ndarray, polygons, dt_s: float, com_height_m: float,
                        c_start_xy_m, c_end_xy_m, w_acc: float = 1e-3
                        ) -> tuple[np.ndarray, np.ndarray] | None:  # fmt: skip
    """(CoM xy (N, 2), ZMP xy (N, 2)) on a grid of step ``dt_s``: the QP of the module docstring
    with ``polygons`` (N of (A, b): :func:`support_halfplanes`) and the wanted ZMP path
    ``zmp_des_xy_m`` (N, 2); None when it is infeasible."""
    p_des = np.asarray(zmp_des_xy_m, float)
    n = len(p_des)
    if p_des.shape != (n, 2) or len(polygons) != n:
        raise ValueError(f"zmp_des_xy_m (N, 2) and N polygons needed, got {p_des.shape} and "
                         f"{len(polygons)}")  # fmt: skip
    L, D2 = zmp_operator(n, dt_s, com_height_m)
    prog = MathematicalProgram()
    c = prog.NewContinuousVariables(2 * n, "c")  # [x_0..x_N-1, y_0..y_N-1]
    Z = np.zeros((n, n))
    L2 = np.block([[L, Z], [Z, L]])
    A2 = np.block([[D2, Z], [Z, D2]]) * dt_s * np.sqrt(w_acc)
    # |L2 c - p_des|^2 + |A2 c|^2 as 1/2 c' H c + g' c (+ const): the normal equations' terms,
    # formed here once (Add2NormSquaredCost on the stacked 4N x 2N matrix took 76 ms for a 2.5 s
    # plan, the solve 11 ms).
    y = np.concatenate([p_des[:, 0], p_des[:, 1]])
    prog.AddQuadraticCost(2.0 * (L2.T @ L2 + A2.T @ A2), -2.0 * (L2.T @ y), c, is_convex=True)
    rows, ub = [], []
    for i, (A, b) in enumerate(polygons):
        for a, bb in zip(np.asarray(A, float), np.asarray(b, float)):
            r = np.zeros(2 * n)
            r[:n] = a[0] * L[i]
            r[n:] = a[1] * L[i]
            rows.append(r)
            ub.append(bb)
    if rows:
        prog.AddLinearConstraint(np.array(rows), np.full(len(ub), -np.inf), np.array(ub), c)
    c0, c1 = np.asarray(c_start_xy_m, float), np.asarray(c_end_xy_m, float)
    for axis in range(2):
        for i, val in ((0, c0[axis]), (1, c0[axis]), (n - 2, c1[axis]), (n - 1, c1[axis])):
            prog.AddBoundingBoxConstraint(val, val, c[axis * n + i])
    result = ClarabelSolver().Solve(prog)
    if not result.is_success():
        return None
    x = result.GetSolution(c)
    com = np.column_stack([x[:n], x[n:]])
    return com, np.column_stack([L @ com[:, 0], L @ com[:, 1]])
