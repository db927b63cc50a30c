"""Stance drive: leg torques that make the planted feet push the body along a CoM target, by
the legs' Jacobian transpose (virtual model control) — the jump's push and its landing.

The wanted ground wrench on the body about its CoM c (W, SI units):

    F = m (a_ref + kp_z (z_ref - z) + kd_z (vz_ref - vz) - g)          (vertical)
        m (kp_xy (c_ref - c) - kd_xy c_dot)                            (horizontal, xy)
    M = -k_ang L - I (Kp_rot e_R + Kd_rot w_pelvis)    (no spin at take-off; the pelvis at the
                                                       plan's pitch, weakly in pitch)

is shared by the planted feet: each foot i carries a force f_i at its sole centre s_i and a
sole moment m_i, the least change from an even split with no sole moments that sums to (F, M)
(sum f_i = F, sum (s_i - c) x f_i + m_i = M; a sole moment costs what a force at the sole's edge
does, so the roll is held mainly by a load difference between the feet). Where a centre of
pressure would leave its sole (|m_x| <= f_z half-width, |m_y| <= f_z half-length) or a force its
friction cone, F's horizontal part and M are scaled down together. The leg joints then hold
that wrench:

    tau_leg = -J_leg^T [m_i; f_i] - tau_g,leg

(J_leg: the sole centre's spatial Jacobian in W over that leg's 6 joints; the floating-base
dynamics' leg rows M v_dot + C v = tau_g + tau + J^T W with the legs at rest). A leg whose
torques pass ``torque_margin`` of an effort limit has its whole wrench scaled down, so its
direction (and the CoP) is kept. The law is symmetric by construction and uses the legs' whole
effort limits along the push. On the legwork bench (2.05 m crossing, the arms at the striker's
ready posture) the balance QP alone reaches the same take-off speed (1.82 of 2.0 m/s); this
drive leaves about half its centroidal angular momentum at take-off (4.2 against 7.8
kg m^2/s, nose-down), which is what topples the landing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable

from hb_drake.control.balance_model import LEG_COLS, DrakeBalanceModel
from hb_drake.physics.drag import GRAVITY_C_MPS2 as GRAVITY_W_MPS2  # court frame = world frame


@dataclass(frozen=True)
class DriveGains:
    """Feedback gains and contact limits of the stance drive (SI units)."""

    kp_z_per_s2: float = 150.0
    kd_z_per_s: float = 25.0
    # The landing: a softer vertical impedance (the touch-down speed is absorbed over a longer
    # stroke, within the ankles' 50 N m that keep the CoP inside the soles).
    land_kp_z_per_s2: float = 40.0
    land_kd_z_per_s: float = 12.0
    kp_xy_per_s2: float = 60.0
    kd_xy_per_s: float = 15.0
    kp_rot_per_s2: float = 200.0
    kd_rot_per_s: float = 30.0
    kp_pitch_per_s2: float = 20.0
    kd_pitch_per_s: float = 5.0
    k_ang_per_s: float = 30.0
    inertia_kgm2: float = 2.0
    mu: float = 0.6
    sole_half_length_m: float = 0.07
    sole_half_width_m: float = 0.02
    torque_margin: float = 0.95
    # Which jump phases the drive takes over from the balance QP. Off: the QP, whose forces
    # meet the floating base's exact dynamics, regulates the centroidal angular momentum in the
    # push (this drive ignores the legs' inertia and left ~4 kg m^2/s at take-off) and holds the
    # landing; the drive then only relaxes the legs to gravity compensation in flight.
    push_by_drive: bool = False
    land_by_drive: bool = False


def _heading(model: DrakeBalanceModel, ctx) -> np.ndarray:
    """(3, 3): the yaw rotation of the feet's mean heading."""
    heading = sum(model.plant.EvalBodyPoseInWorld(ctx, b).rotation().matrix()[:2, 0]
                  for b in model.handles.feet)  # fmt: skip
    return RotationMatrix.MakeZRotation(float(np.arctan2(heading[1], heading[0]))).matrix()


def pelvis_error(model: DrakeBalanceModel, ctx, pitch_ref_rad: float) -> np.ndarray:
    """Rotation vector (3,) in W from the reference pelvis orientation — the feet's mean heading,
    pitched forward by ``pitch_ref_rad`` — to the pelvis's."""
    plant = model.plant
    R_ref = RotationMatrix(_heading(model, ctx)) @ RotationMatrix.MakeYRotation(
        float(pitch_ref_rad))
    R_WP = plant.EvalBodyPoseInWorld(ctx, model.handles.pelvis).rotation()
    aa = AngleAxis((R_WP @ R_ref.inverse()).matrix())
    return aa.axis() * aa.angle()


def wanted_wrench(model: DrakeBalanceModel, ctx, c_ref_W, v_ref_W, a_ref_W, g: DriveGains,
                  pitch_ref_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(F (3,) N, M (3,) N m): the ground wrench on the body about its CoM (module docstring)."""
    c, cd, L = model.com_state(ctx)
    c_ref, v_ref, a_ref = (np.asarray(x, float) for x in (c_ref_W, v_ref_W, a_ref_W))
    a = np.empty(3)
    a[2] = a_ref[2] + g.kp_z_per_s2 * (c_ref[2] - c[2]) + g.kd_z_per_s * (v_ref[2] - cd[2])
    a[:2] = (a_ref[:2] + g.kp_xy_per_s2 * (c_ref[:2] - c[:2])
             + g.kd_xy_per_s * (v_ref[:2] - cd[:2]))  # fmt: skip
    F = model.mass_kg * (a - GRAVITY_W_MPS2)
    F[2] = max(F[2], 0.0)  # the floor only pushes
    w_P = model.plant.EvalBodySpatialVelocityInWorld(ctx, model.handles.pelvis).rotational()
    # Roll and yaw: the pelvis held at its reference. Pitch: the legs' unfolding turns the pelvis
    # back, and holding it upright puts angular momentum into the body that flight turns into a
    # forward spin, so the pitch feedback is weak and the angular momentum's damping holds it.
    R_h = _heading(model, ctx)
    kp = R_h @ np.diag([g.kp_rot_per_s2, g.kp_pitch_per_s2, g.kp_rot_per_s2]) @ R_h.T
    kd = R_h @ np.diag([g.kd_rot_per_s, g.kd_pitch_per_s, g.kd_rot_per_s]) @ R_h.T
    M = -g.k_ang_per_s * L - g.inertia_kgm2 * (kp @ pelvis_error(model, ctx, pitch_ref_rad)
                                               + kd @ w_P)  # fmt: skip
    return F, M


def stance_torques(model: DrakeBalanceModel, ctx, planted: tuple[bool, bool], F_W: np.ndarray,
                   M_W: np.ndarray, g: DriveGains) -> np.ndarray:  # fmt: skip
    """Leg torques (12, JOINT_NAMES order, N m) making the planted feet carry the wrench
    (F_W, M_W) about the CoM; a foot not planted gets only its gravity compensation."""
    plant, W = model.plant, model.plant.world_frame()
    feet = [i for i in (0, 1) if planted[i]]
    tau = np.zeros(12)
    tau_g = plant.CalcGravityGeneralizedForces(ctx)[model.v_idx[6:18]]
    tau -= tau_g
    if not feet:
        return tau
    c = model.com_state(ctx)[0]
    corners = model.corners_W(ctx)
    s = {i: corners[i].mean(axis=0) for i in feet}
    R = {i: plant.EvalBodyPoseInWorld(ctx, model.handles.feet[i]).rotation().matrix()
         for i in feet}  # fmt: skip
    limits = np.array([g.sole_half_width_m, g.sole_half_length_m, g.mu * g.sole_half_width_m])
    f_i, m_F = _sole_wrenches(np.asarray(F_W, float), np.asarray(M_W, float), c, s, R, limits,
                              g.mu)  # fmt: skip
    tau_max = g.torque_margin * model.tau_max_Nm[:12]
    for i in feet:
        body = model.handles.feet[i]
        X_WF = plant.EvalBodyPoseInWorld(ctx, body)
        wrench = np.concatenate([R[i] @ m_F[i], f_i[i]])
        p_F = X_WF.inverse().multiply(s[i])
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, body.body_frame(),
                                              p_F, W, W)[:, model.v_idx[6 + LEG_COLS[i]]]  # fmt: skip
        t_push = -J.T @ wrench
        cols = LEG_COLS[i]
        t_g = -tau_g[cols]
        room = np.where(np.abs(t_push) > 1e-9,
                        (tau_max[cols] - np.sign(t_push) * t_g) / np.maximum(np.abs(t_push), 1e-9),
                        np.inf)  # fmt: skip
        scale = float(np.clip(np.min(room), 0.0, 1.0))
        tau[cols] = t_g + scale * t_push
    return np.clip(tau, -tau_max, tau_max)


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _sole_wrenches(F: np.ndarray, M: np.ndarray, c: np.ndarray, s: dict, R: dict,
                   limits: np.ndarray, mu: float) -> tuple[dict, dict]:  # fmt: skip
    """Each planted foot's force (W) and sole moment (its frame F) carrying the total force F
    and moment M about c: the least change from an even split of F with no sole moments, sole
    moments weighted by their CoP room (a moment costs what a force at the sole's edge does), so
    the body's roll is held mainly by a load difference between the feet. A horizontal force at
    the floor, below the CoM, turns the body as well as moving it, so where a foot's CoP would
    leave its sole (or its force the friction cone) F's horizontal part and M are scaled down
    together (1, 1/2, ... 0); what is left is clipped at the sole's edge."""
    feet = sorted(s)
    n = len(feet)
    A = np.zeros((6, 6 * n))
    w = np.zeros(6 * n)
    for k, i in enumerate(feet):
        A[0:3, 6 * k:6 * k + 3] = np.eye(3)
        A[3:6, 6 * k:6 * k + 3] = _skew(s[i] - c)
        A[3:6, 6 * k + 3:6 * k + 6] = np.eye(3)
        w[6 * k:6 * k + 3] = 1.0
        # The moment's cost in the foot frame (its length along x, width along y), to W.
        w[6 * k + 3:6 * k + 6] = 1.0 / (np.abs(R[i]) @ limits) ** 2
    W_inv = 1.0 / w
    for alpha in (1.0, 0.5, 0.25, 0.125, 0.0):
        Fa = np.array([alpha * F[0], alpha * F[1], F[2]])
        x0 = np.concatenate([np.r_[Fa / n, 0.0, 0.0, 0.0] for _ in feet])
        b = np.concatenate([Fa, alpha * M])
        x = x0 + W_inv * (A.T @ np.linalg.solve((A * W_inv) @ A.T, b - A @ x0))
        f = {i: x[6 * k:6 * k + 3] for k, i in enumerate(feet)}
        m_F = {i: R[i].T @ x[6 * k + 3:6 * k + 6] for k, i in enumerate(feet)}
        ok = all(f[i][2] >= 0.0 and np.linalg.norm(f[i][:2]) <= mu * f[i][2] + 1e-9
                 and np.all(np.abs(m_F[i]) <= limits * f[i][2] + 1e-9) for i in feet)  # fmt: skip
        if ok:
            break
    for i in feet:
        f[i][2] = max(f[i][2], 0.0)
        m_F[i] = np.clip(m_F[i], -limits * f[i][2], limits * f[i][2])
    return f, m_F
