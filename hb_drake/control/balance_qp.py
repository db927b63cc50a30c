"""Whole-body balance QP on the centroidal dynamics: the pure problem, no Drake systems.

The joint plan (waist and arms: the striker's swing; a swinging leg: the footwork's step) fixes
those joints' accelerations vdot_K = vdot_ref_K. The remaining unknowns are the floating base's
6 accelerations and the joints of the planted legs (6 per planted foot), and the contact forces
f_i (3 each, world frame) at the planted sole corners p_i. For given f the unknown accelerations
follow from a square linear system,

    J_U vdot_U = -Jdot v - J_K vdot_K                     each planted foot does not accelerate
    M_uU vdot_U = -h_u - M_uK vdot_K + J_u^T f            the floating-base (unactuated) rows

so vdot and the torques tau = M_a vdot + h_a - J_a^T f are affine in f. The QP is over f only:

    min   w_com |sum f_i + m g - m cdd_des|^2             linear momentum rate
        + w_ang |sum (p_i - c) x f_i - Ldot_des|^2        angular momentum rate about c
        + w_tau |tau_legs(f)|^2 + w_reg |f|^2                 the planted legs' torques
        + w_post |vdot_legs(f) - vdot_ref_legs|^2             the planted legs' posture
    s.t.  |f_x|, |f_y| <= mu f_z,  f_min <= f_z <= f_max  friction pyramid, unilateral
          -tau_max <= tau_legs(f) <= tau_max              the planted legs' torque limits

with cdd_des = a_ref + kp_com (c_ref - c) + kd_com (v_ref - c_dot) (by default c_ref is the
support polygon's centroid in xy and a standing height in z, v_ref = a_ref = 0) and
Ldot_des = -k_ang L - I_c (kp_rot e_R + kd_rot w_base) (e_R: the pelvis rotation from upright at
the feet's heading, a rotation vector; I_c a scalar inertia). The rate of the centroidal
momentum equals the external wrench about the CoM (Newton-Euler), so both terms are linear in f
and need no centroidal momentum matrix; the arm swing enters through the dynamics rows (its
reaction on the base) and the QP finds the forces, hence the leg torques, that hold the body.

Why the centre of pressure stays in the support polygon: the forces act only at the corners of
the planted soles with f_z >= f_min >= 0, so the CoP sum p_i f_zi / sum f_zi is a convex
combination of the corners. An arm swing whose reaction would need a CoP outside is met by a
worse momentum-rate match (the body sways) instead of a heel or toe lifting.

Why only f is a decision variable: with vdot as well (59 unknowns, dense) Drake's OSQP interface
took ~2 ms per solve on this machine; eliminating vdot leaves 24 and the same physics, at the
price of the joint plan being followed exactly (its torques are clipped at their limits).

The program is built once per contact count with Drake's MathematicalProgram and only its
coefficients change per tick (``UpdateCoefficients``); OSQP (Drake's OsqpSolver) solves it,
started at the previous tick's forces when the caller passes them. With them, the tick is first
tried on their active set (:mod:`hb_drake.control.qp_active_set`: one KKT solve whose optimality
is checked); OSQP runs only when that check fails. When the legs' torque limits cannot hold
together with the friction and load rows (an arm or landing acceleration beyond what the legs
can carry), the tick is solved again without them and its torques are clipped at the limits:
the forces that best match the momentum rates, where the even weight share of a failed solve
ignores the dynamics. For the same reason a tick that runs out of OSQP iterations (a landing's
first ticks) goes on from its last iterate with ten times as many. The MuJoCo side can fill
:class:`BalanceInputs` from its own model and call the same solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import OsqpSolver, SolutionResult, SolverOptions

from hb_drake.control.balance_program import ForceProgram, build_force_program
from hb_drake.control.qp_active_set import active_guess, solve_on_active_set
from hb_drake.physics.drag import GRAVITY_C_MPS2 as GRAVITY_W_MPS2  # court frame = world frame

NUM_BASE_V = 6
# BalanceSolution.status of a tick answered on the last tick's active set (exact optimum).
ACTIVE_SET_STATUS = "optimal on the previous active set"
# BalanceSolution.status of a tick whose legs' torque limits made the QP infeasible, solved
# without them (its torques clipped at the limits).
TORQUE_LIMITS_RELAXED_STATUS = "optimal with the torque limits relaxed"


@dataclass(frozen=True)
class BalanceQpParams:
    """Weights and gains of the QP (SI units)."""

    mu: float = 0.6  # friction coefficient of the pyramid (the model's is 0.8: a margin)
    f_min_N: float = 1.0  # per corner: every planted corner keeps some load (a CoP margin)
    f_max_N: float = 800.0
    kp_com_per_s2: float = 30.0
    kd_com_per_s: float = 10.0
    k_ang_per_s: float = 5.0
    kp_rot_per_s2: float = 60.0
    kd_rot_per_s: float = 12.0
    inertia_kgm2: float = 2.0  # scalar stand-in for the body's inertia about its CoM
    w_com: float = 1.0
    w_ang: float = 1.0
    w_reg: float = 1e-5
    # Leg torques: without this term any split of the load between the feet fits the wrench,
    # and the QP put a jump's whole push on one knee (at its limit) and none on the other.
    w_tau: float = 1e-3
    # The planted legs' posture (their joints fix the pelvis pose relative to the feet): the
    # CoM and momentum terms leave the pelvis free to roll and yaw about the CoM.
    w_post: float = 0.0
    torque_margin: float = 0.95  # use this fraction of each effort limit

    def __post_init__(self):
        if not (self.mu > 0 and 0 <= self.f_min_N < self.f_max_N and 0 < self.torque_margin <= 1):
            raise ValueError(f"bad BalanceQpParams {self}")


@dataclass(frozen=True)
class BalanceInputs:
    """One tick's model quantities (world frame W, SI units). n = 6 + joints velocities,
    floating base first (angular, then translational, as Drake orders a free body).

    Attributes:
        M: (n, n) mass matrix; h: (n,) bias C(q, v) v - tau_g(q).
        J_feet: (6 p, n) spatial Jacobians of the p planted feet; Jdot_v_feet: (6 p,).
        planted_cols: joint columns (into the n - 6 joints) of the planted legs (6 p,).
        J_c: (3 k, n) translational Jacobians of the k planted corners; p_c_W: (k, 3).
        mass_kg, p_com_W (3,), v_com_W (3,), L_com_W (3,) angular momentum about the CoM.
        e_rot_W (3,): the pelvis rotation from its reference (rotation vector); w_base_W (3,)
            the pelvis angular velocity.
        c_ref_W: (3,) the CoM target, v_ref_W (3,) its velocity, a_ref_W (3,) its acceleration
            (a feedforward: a jump's push, a step's weight shift; zero when standing).
        vdot_ref: (n - 6,) the joint plan's accelerations (the planted legs' only in w_post).
        tau_max_Nm: (n - 6,) effort limits.
    """

    M: np.ndarray
    h: np.ndarray
    J_feet: np.ndarray
    Jdot_v_feet: np.ndarray
    planted_cols: np.ndarray
    J_c: np.ndarray
    p_c_W: np.ndarray
    mass_kg: float
    p_com_W: np.ndarray
    v_com_W: np.ndarray
    L_com_W: np.ndarray
    e_rot_W: np.ndarray
    w_base_W: np.ndarray
    c_ref_W: np.ndarray
    vdot_ref: np.ndarray
    tau_max_Nm: np.ndarray
    v_ref_W: np.ndarray = field(default_factory=lambda: np.zeros(3))
    a_ref_W: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class BalanceSolution:
    """The QP's answer: joint torques tau_Nm (n - 6,), vdot (n,), forces f_W_N (k, 3), the
    centre of pressure p_cop_W (3,) (nan in flight), success and the solver's status."""

    tau_Nm: np.ndarray
    vdot: np.ndarray
    f_W_N: np.ndarray
    p_cop_W: np.ndarray
    success: bool
    status: str


def centre_of_pressure(p_c_W: np.ndarray, f_W_N: np.ndarray) -> np.ndarray:
    """The CoP of point forces on the floor: sum p_i f_zi / sum f_zi (nan if unloaded)."""
    fz = f_W_N[:, 2] if len(f_W_N) else np.zeros(0)
    fz_sum = fz.sum()
    if len(fz) == 0 or fz_sum <= 1e-9:
        return np.full(3, np.nan)
    return (p_c_W * fz[:, None]).sum(axis=0) / fz_sum


class BalanceQp:
    """The balance QP for a robot with n generalized velocities; :meth:`solve` per tick."""

    def __init__(self, n_v: int, params: BalanceQpParams | None = None, osqp_eps: float = 1e-4,
                 osqp_max_iter: int | None = None):  # fmt: skip
        """``osqp_eps``: OSQP's absolute and relative tolerance (the default gives the forces
        to ~0.5 N along the QP's flat directions, the leg torques to ~0.1 N m).
        ``osqp_max_iter``: OSQP's iterations per try (default 2,000, or 200,000 below
        ``osqp_eps`` 1e-4); a tick out of them gets one more try with ten times as many."""
        if n_v <= NUM_BASE_V:
            raise ValueError(f"n_v must exceed the {NUM_BASE_V} floating-base velocities")
        self.n_v = n_v
        self.params = params or BalanceQpParams()
        self._progs: dict[tuple[int, int], tuple] = {}
        self._splits: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self._solver = OsqpSolver()
        max_iter = osqp_max_iter or (2000 if osqp_eps >= 1e-4 else 200000)
        # The long options: a tick that ran out of iterations goes on (see _osqp).
        self._options, self._options_long = SolverOptions(), SolverOptions()
        for options, iters in ((self._options, max_iter), (self._options_long, 10 * max_iter)):
            for key, value in (("eps_abs", osqp_eps), ("eps_rel", osqp_eps), ("max_iter", iters),
                               ("polishing", 0), ("verbose", 0)):  # fmt: skip
                options.SetOption(self._solver.id(), key, value)

    def _osqp(self, pr: ForceProgram, guess):
        """OSQP on ``pr`` from ``guess``: (forces, SolutionResult). A solve that runs out of
        iterations (a landing's first ticks) goes on from its last iterate with ten times as
        many: the even weight share of a failed tick ignores the dynamics."""
        result = self._solver.Solve(pr.prog, guess, self._options)
        fs = result.GetSolution(pr.f)
        if result.get_solution_result() == SolutionResult.kIterationLimit:
            start = fs if np.all(np.isfinite(fs)) else guess
            result = self._solver.Solve(pr.prog, start, self._options_long)
            fs = result.GetSolution(pr.f)
        return fs, result.get_solution_result()

    def _program(self, k: int, n_tau: int) -> ForceProgram:
        """The program for k corners and n_tau limited torques, built once (the same few contact
        sets recur every tick)."""
        key = (k, n_tau)
        if key not in self._progs:
            self._progs[key] = build_force_program(k, n_tau, self.params.mu,
                                                   self.params.f_min_N, self.params.f_max_N)
        return self._progs[key]

    def _split(self, planted_cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(U, K): the unknown velocities (base, planted legs) and the planned ones, per
        planted-leg set (a handful of sets recur every tick)."""
        key = planted_cols.tobytes()
        if key not in self._splits:
            U = np.concatenate([np.arange(NUM_BASE_V), NUM_BASE_V + planted_cols])
            self._splits[key] = (U, np.setdiff1d(np.arange(self.n_v), U))
        return self._splits[key]

    def affine_dynamics(self, d: BalanceInputs):
        """(G, g0, T, t0): vdot = G f + g0 and tau = T f + t0 (see the module docstring)."""
        n = self.n_v
        na = n - NUM_BASE_V
        k = len(d.p_c_W)
        U, K = self._split(np.asarray(d.planted_cols, int))
        vdot_K = d.vdot_ref[K - NUM_BASE_V]
        p6 = len(d.planted_cols)
        # The rows: the planted feet's (J_feet), then the floating base's (M's first rows).
        JM = np.concatenate([d.J_feet, d.M[:NUM_BASE_V]]) if p6 else d.M[:NUM_BASE_V]
        A, JM_K = JM[:, U], JM[:, K]
        # rhs = [b0, B]: the constant column, then the forces' (only the base rows have them).
        rhs = np.zeros((len(U), 1 + 3 * k))
        rhs[p6:, 0] = -d.h[:NUM_BASE_V] - JM_K[p6:] @ vdot_K
        if p6:
            rhs[:p6, 0] = -d.Jdot_v_feet - JM_K[:p6] @ vdot_K
            rhs[p6:, 1:] = d.J_c[:, :NUM_BASE_V].T
        try:  # square: 6 + 6 per planted foot equations and unknowns
            sol = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:  # a straight-kneed (singular) leg
            sol = np.linalg.lstsq(A, rhs, rcond=1e-9)[0]
        G = np.zeros((n, 3 * k))
        g0 = np.zeros(n)
        G[U], g0[U] = sol[:, 1:], sol[:, 0]
        g0[K] = vdot_K
        Ma, ha, Ja = d.M[NUM_BASE_V:], d.h[NUM_BASE_V:], d.J_c[:, NUM_BASE_V:]
        T = Ma @ G - Ja.T if k else np.zeros((na, 0))
        t0 = Ma @ g0 + ha
        return G, g0, T, t0

    def solve(self, d: BalanceInputs, f_guess: np.ndarray | None = None,
              params: BalanceQpParams | None = None) -> BalanceSolution:  # fmt: skip
        """Solve one tick. ``f_guess`` (3k,): OSQP's starting point (the previous tick's forces
        when the contact count is unchanged; the solver then needs a fraction of its cold-start
        iterations); ignored when None or of another size. ``params``: weights and gains in place
        of the QP's own for this tick, if given (its friction and force limits are the QP's).
        Raises ValueError on inconsistent sizes."""
        n, p = self.n_v, params or self.params
        na = n - NUM_BASE_V
        k = len(d.p_c_W)
        if d.M.shape != (n, n) or d.h.shape != (n,) or d.J_c.shape != (3 * k, n):
            raise ValueError(f"BalanceInputs sizes: M {d.M.shape}, h {d.h.shape}, J_c "
                             f"{d.J_c.shape} for n_v={n}, {k} contact points")  # fmt: skip
        if d.J_feet.shape != (len(d.planted_cols), n) or d.vdot_ref.shape != (na,):
            raise ValueError("J_feet must be (6 per planted foot, n_v); vdot_ref (n_v - 6,)")
        if (k == 0) != (len(d.planted_cols) == 0):
            raise ValueError("corners and planted feet must both be given or both be empty")
        G, g0, T, t0 = self.affine_dynamics(d)
        tau_max = p.torque_margin * d.tau_max_Nm
        if k == 0:  # flight: no forces; the base follows from the dynamics
            tau = np.clip(t0, -tau_max, tau_max)
            return BalanceSolution(tau, g0, np.zeros((0, 3)), np.full(3, np.nan), True, "flight")
        c = d.p_com_W
        a_des = (d.a_ref_W + p.kp_com_per_s2 * (d.c_ref_W - c)
                 + p.kd_com_per_s * (d.v_ref_W - d.v_com_W))  # fmt: skip
        r_lin = d.mass_kg * (a_des - GRAVITY_W_MPS2)
        # A_ang = [skew(p_1 - c) ... skew(p_k - c)] (3, 3k), filled at once.
        r = d.p_c_W - c
        A_ang = np.zeros((3, k, 3))
        A_ang[0, :, 1], A_ang[0, :, 2] = -r[:, 2], r[:, 1]
        A_ang[1, :, 0], A_ang[1, :, 2] = r[:, 2], -r[:, 0]
        A_ang[2, :, 0], A_ang[2, :, 1] = -r[:, 1], r[:, 0]
        A_ang = A_ang.reshape(3, 3 * k)
        r_ang = -p.k_ang_per_s * d.L_com_W - p.inertia_kgm2 * (
            p.kp_rot_per_s2 * d.e_rot_W + p.kd_rot_per_s * d.w_base_W)
        lim = np.asarray(d.planted_cols, int)
        T_l, t_l = T[lim], t0[lim]
        pr = self._program(k, len(lim))
        Q = 2.0 * (p.w_com * pr.AtA_lin + p.w_ang * A_ang.T @ A_ang + p.w_tau * T_l.T @ T_l)
        Q.flat[:: 3 * k + 1] += 2.0 * p.w_reg
        b = -2.0 * (p.w_com * r_lin[pr.lin_rows] + p.w_ang * A_ang.T @ r_ang
                    - p.w_tau * T_l.T @ t_l)  # fmt: skip
        if p.w_post:  # the planted legs' posture (off by default)
            G_l = G[NUM_BASE_V + lim]
            Q += 2.0 * p.w_post * G_l.T @ G_l
            b += 2.0 * p.w_post * G_l.T @ (g0[NUM_BASE_V + lim] - d.vdot_ref[lim])
        tau_l = tau_max[lim]
        guess = f_guess if f_guess is not None and len(f_guess) == 3 * k else None
        fs = None
        if guess is not None:  # the last tick's active set, checked (see qp_active_set)
            G_in, h_in, n_tau = pr.G_in, pr.h_in, len(lim)
            n_f = len(h_in) - 2 * n_tau  # the force rows
            G_in[n_f:n_f + n_tau] = T_l
            np.negative(T_l, out=G_in[n_f + n_tau:])
            np.subtract(tau_l, t_l, out=h_in[n_f:n_f + n_tau])
            np.add(tau_l, t_l, out=h_in[n_f + n_tau:])
            fs = solve_on_active_set(Q, b, G_in, h_in, active_guess(G_in, h_in, guess))
        if fs is not None:
            ok, status = True, ACTIVE_SET_STATUS
        else:
            pr.cost.evaluator().UpdateCoefficients(Q, b)
            pr.torque.evaluator().UpdateCoefficients(T_l, -tau_l - t_l, tau_l - t_l)
            fs, result = self._osqp(pr, guess)
            relaxed = result == SolutionResult.kInfeasibleConstraints
            if relaxed:
                # The legs' torque limits cannot hold together with the friction and load rows
                # (a violent swing or landing). The forces that best match the momentum rates
                # without those rows are a far better command than none; the torques are
                # clipped at the limits below, as the plant clips them anyway.
                pr.torque.evaluator().UpdateCoefficients(T_l, np.full(len(lim), -np.inf),
                                                         np.full(len(lim), np.inf))  # fmt: skip
                fs, result = self._osqp(pr, guess)
            ok = result == SolutionResult.kSolutionFound and bool(np.all(np.isfinite(fs)))
            status = TORQUE_LIMITS_RELAXED_STATUS if ok and relaxed else str(result)
        if not ok:  # keep the torques finite: the weight shared evenly, as standing
            fs = np.tile([0.0, 0.0, -d.mass_kg * GRAVITY_W_MPS2[2] / k], k)
        tau = np.clip(T @ fs + t0, -tau_max, tau_max)
        F = fs.reshape(k, 3)
        return BalanceSolution(tau_Nm=tau, vdot=G @ fs + g0, f_W_N=F,
                               p_cop_W=centre_of_pressure(d.p_c_W, F), success=ok,
                               status=status)  # fmt: skip

