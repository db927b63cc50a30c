"""The balance QP's MathematicalProgram for one contact set, built once and re-coefficiented
every tick (:class:`hb_drake.control.balance_qp.BalanceQp`).

The decision variables are the contact forces f (3 per planted sole corner, world frame). The
program holds the friction pyramid and the normal-force bounds (fixed), a quadratic cost and the
legs' torque-limit rows (both rewritten per tick with ``UpdateCoefficients``). The same
inequalities are kept as dense arrays G_in f <= h_in for the active-set tick
(:mod:`hb_drake.control.qp_active_set`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.solvers import MathematicalProgram


@dataclass(frozen=True)
class ForceProgram:
    """The QP for one contact set: the program, its forces, its cost and torque-limit bindings;
    A_lin^T A_lin of the linear-momentum rows A_lin = [I ... I] and ``lin_rows``, the entry of r
    each entry of A_lin^T r is (r tiled); G_in x <= h_in, all the inequalities in the form
    :mod:`qp_active_set` takes: the force constraints (the pyramid, then f_z <= f_max, then
    -f_z <= -f_min; filled once), then T_l f <= tau_max - t_l and -T_l f <= tau_max + t_l
    (written per tick)."""

    prog: Any
    f: Any
    cost: Any
    torque: Any
    AtA_lin: np.ndarray
    lin_rows: np.ndarray
    G_in: np.ndarray
    h_in: np.ndarray


def build_force_program(k: int, n_tau: int, mu: float, f_min_N: float,
                        f_max_N: float) -> ForceProgram:  # fmt: skip
    """The program for k corners and n_tau limited torques: friction pyramid ``mu`` and
    ``f_min_N`` <= f_z <= ``f_max_N`` per corner (N)."""
    prog = MathematicalProgram()
    f = prog.NewContinuousVariables(3 * k, "f")
    cost = prog.AddQuadraticCost(np.eye(3 * k), np.zeros(3 * k), f, is_convex=True)
    cone = np.kron(np.eye(k), np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu],
                                        [0.0, 1.0, -mu], [0.0, -1.0, -mu]]))  # fmt: skip
    prog.AddLinearConstraint(cone, np.full(4 * k, -np.inf), np.zeros(4 * k), f)
    prog.AddBoundingBoxConstraint(f_min_N, f_max_N, f[2::3])
    torque = prog.AddLinearConstraint(np.zeros((n_tau, 3 * k)), -np.ones(n_tau),
                                      np.ones(n_tau), f)  # fmt: skip
    S = np.kron(np.eye(k), [[0.0, 0.0, 1.0]])  # picks each f_z
    G_f = np.vstack([cone, S, -S])
    h_f = np.concatenate([np.zeros(4 * k), np.full(k, f_max_N), np.full(k, -f_min_N)])
    n_f = len(h_f)
    G_in, h_in = np.empty((n_f + 2 * n_tau, 3 * k)), np.empty(n_f + 2 * n_tau)
    G_in[:n_f], h_in[:n_f] = G_f, h_f
    # The linear-momentum rows A_lin = [I I ... I] (3, 3k): A_lin^T A_lin = 1 (x) I.
    return ForceProgram(prog, f, cost, torque, np.kron(np.ones((k, k)), np.eye(3)),
                        np.tile(np.arange(3), k), G_in, h_in)
