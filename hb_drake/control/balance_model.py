"""The balance QP's inputs from a Drake MultibodyPlant: mass matrix, bias, planted sole corners
with their Jacobians, CoM and centroidal angular momentum of the robot (the shuttle, which
shares the robot's model instance, taken out), and the joint-acceleration reference of a plan.

Support polygon: a foot is planted when its lowest sole sphere is within ``planted_height_m``
of the floor; its four sole corners (the sphere bottoms) are then contact points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable

from hb_drake.control.balance_qp import NUM_BASE_V, BalanceInputs
from hb_drake.models.drake_plant import G1PlantHandles, foot_contact_points_F
from hb_drake.models.robot_table import FOOT_BODY_NAMES, NUM_JOINTS, robot_table

# Joint columns (JOINT_NAMES order) of each leg, in the order of handles.feet (left, right).
LEG_COLS = (np.arange(0, 6), np.arange(6, 12))
_ORIGIN = np.zeros(3)  # a body frame's origin, in that frame


def _selector(idx: np.ndarray):
    """``idx`` as a slice when it is a contiguous ascending range (indexing then takes a view,
    not a gather), else ``idx`` itself."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


@dataclass(frozen=True)
class JointTracking:
    """The plan's joint-acceleration reference vdot_ref = a_d + kp (q_d - q) + kd (v_d - v)
    (per joint, JOINT_NAMES order; the planted legs' entries are not used)."""

    kp_per_s2: np.ndarray
    kd_per_s: np.ndarray

    @staticmethod
    def critically_damped(hz: float = 8.0) -> JointTracking:
        """Second-order tracking of every joint at ``hz`` with damping ratio 1."""
        w = np.full(NUM_JOINTS, 2 * np.pi * hz)
        return JointTracking(w**2, 2 * w)

    def reference(self, q, v, q_d, v_d, a_d) -> np.ndarray:
        return a_d + self.kp_per_s2 * (q_d - q) + self.kd_per_s * (v_d - v)


def balanced_striker_config(striker_cfg, balance_cfg):
    """The striker config with the stance gains the balance system runs with (``balance.*_scale``
    in place of ``striker.*_scale``): the gains ``apply_stance_gains`` sets when it is on. The
    striker's own feedforward is off: the balance QP's torques carry the arm's inverse dynamics
    and replace it on the actuation input, so computing it every command tick (~0.3 ms) would
    be wasted."""
    import dataclasses

    names = ("leg_kp_scale", "leg_kd_scale", "waist_kp_scale", "waist_kd_scale", "arm_kp_scale",
             "arm_kd_scale")  # fmt: skip
    return dataclasses.replace(striker_cfg, balance_gain=0.0, feedforward=False,
                               **{n: getattr(balance_cfg, n) for n in names})


class DrakeBalanceModel:
    """Fills :class:`BalanceInputs` from a plant context (the context's positions and
    velocities must be set by the caller)."""

    def __init__(self, plant, handles: G1PlantHandles, tracking: JointTracking | None = None,
                 planted_height_m: float = 0.01):  # fmt: skip
        self.plant, self.handles = plant, handles
        self.tracking = tracking or JointTracking.critically_damped()
        self.planted_height_m = float(planted_height_m)
        s0 = handles.pelvis.floating_velocities_start_in_v()
        self.v_idx = np.concatenate([np.arange(s0, s0 + NUM_BASE_V),
                                     handles.joint_velocity_indices(plant)])  # fmt: skip
        self.q_idx = handles.joint_position_indices(plant)
        # The robot's entries of v and q (in the rally plant, v's first 35 and q's 7-36: slices).
        self._v_sel, self._q_sel = _selector(self.v_idx), _selector(self.q_idx)
        self._v_joints_sel = _selector(self.v_idx[NUM_BASE_V:])
        self._ix_vv = ((self._v_sel, self._v_sel) if isinstance(self._v_sel, slice)
                       else np.ix_(self.v_idx, self.v_idx))  # the mass matrix's robot block
        self._foot_frames = [b.body_frame() for b in handles.feet]
        table = robot_table()
        self.tau_max_Nm = table.effort_limits_Nm().astype(float)
        self.radius_m = min(g.size[0] for b in table.bodies if b.name in FOOT_BODY_NAMES
                            for g in b.geoms)  # fmt: skip
        pts = foot_contact_points_F()
        self.p_F = [pts[b.name()].T.copy() for b in handles.feet]  # (3, 4) per foot
        self.m_shuttle = float(handles.shuttle.default_mass())
        ctx = plant.CreateDefaultContext()
        self._instances = [handles.model_instance]
        self.mass_kg = plant.CalcTotalMass(ctx, self._instances) - self.m_shuttle

    def corners_W(self, ctx) -> list[np.ndarray]:
        """Each foot's sole corners (4, 3) in W: the sphere centres less the radius in z."""
        out = []
        for body, p_F in zip(self.handles.feet, self.p_F):
            X = self.plant.EvalBodyPoseInWorld(ctx, body)
            p = (X.rotation().matrix() @ p_F).T + X.translation()
            p[:, 2] -= self.radius_m
            out.append(p)
        return out

    def planted(self, ctx, corners: list[np.ndarray] | None = None) -> tuple[bool, bool]:
        """(left, right): whether each foot's lowest corner is within planted_height_m of z=0
        (``corners``: :meth:`corners_W` at ``ctx``, when the caller has them already)."""
        if corners is None:
            corners = self.corners_W(ctx)
        return tuple(bool(c[:, 2].min() < self.planted_height_m) for c in corners)

    def com_state(self, ctx) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The robot's CoM p (3,), v (3,) and angular momentum about it L (3,) in W, without
        the shuttle (5 g, but up to ~8 m away at ~20 m/s: ~1 kg m^2/s about the robot's CoM)."""
        plant, h, mi = self.plant, self.handles, self._instances
        m_tot = self.mass_kg + self.m_shuttle
        X_s = plant.EvalBodyPoseInWorld(ctx, h.shuttle).translation()
        V_s = plant.EvalBodySpatialVelocityInWorld(ctx, h.shuttle).translational()
        c = (m_tot * plant.CalcCenterOfMassPositionInWorld(ctx, mi) - self.m_shuttle * X_s)
        c /= self.mass_kg
        cd = (m_tot * plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx, mi)
              - self.m_shuttle * V_s) / self.mass_kg  # fmt: skip
        L = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, mi, c).rotational()
        # r x p written out (np.cross's own formula; its generic path costs ~30 us per call).
        r, p = X_s - c, self.m_shuttle * V_s
        L = L - np.array([r[1] * p[2] - r[2] * p[1], r[2] * p[0] - r[0] * p[2],
                          r[0] * p[1] - r[1] * p[0]])  # fmt: skip
        return c, cd, L

    def pelvis_rotation_error(self, ctx) -> np.ndarray:
        """Rotation vector (3,) from the reference pelvis orientation to the pelvis's: upright,
        yawed as the mean heading of the two feet (the stance the legs hold)."""
        plant = self.plant
        (hx, hy), (gx, gy) = (plant.EvalBodyPoseInWorld(ctx, b).rotation().matrix()[:2, 0]
                              for b in self.handles.feet)  # fmt: skip
        R_ref = RotationMatrix.MakeZRotation(math.atan2(hy + gy, hx + gx))
        R_WP = plant.EvalBodyPoseInWorld(ctx, self.handles.pelvis).rotation()
        aa = AngleAxis((R_WP @ R_ref.inverse()).matrix())
        return aa.axis() * aa.angle()

    def inputs(self, ctx, q_d, v_d, a_d, c_ref_z_m: float,
               planted: tuple[bool, bool] | None = None, weights=None,
               com_reference=None, corners: list[np.ndarray] | None = None) -> BalanceInputs:  # fmt: skip
        """The QP's inputs at ``ctx`` for the joint plan (q_d, v_d, a_d) (29 each, JOINT_NAMES
        order) and a CoM height target; ``planted`` defaults to :meth:`planted`.

        ``weights`` (2,): each planted foot's share of the CoM's xy target (the weighted mean of
        the planted feet's corner centroids; default equal). ``com_reference``: (p, v, a) (3,
        each, W) replacing the default target (support centroid, ``c_ref_z_m``) and zero v, a.
        ``corners``: :meth:`corners_W` at ``ctx``, when the caller has them already.
        """
        plant, W = self.plant, self.plant.world_frame()
        vi = self._v_sel
        M = np.ascontiguousarray(plant.CalcMassMatrix(ctx)[self._ix_vv])  # its own array
        h = (plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx))[vi]
        if corners is None:
            corners = self.corners_W(ctx)
        if planted is None:
            planted = tuple(bool(c[:, 2].min() < self.planted_height_m) for c in corners)
        Jf, af, Jc, pts, cols = [], [], [], [], []
        for i, (on, body, F, p_W) in enumerate(zip(planted, self.handles.feet, self._foot_frames,
                                                   corners)):  # fmt: skip
            if not on:
                continue
            Jf.append(plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, F, _ORIGIN,
                                                        W, W)[:, vi])  # fmt: skip
            af.append(plant.CalcBiasSpatialAcceleration(ctx, JacobianWrtVariable.kV, F, _ORIGIN,
                                                        W, W).get_coeffs())  # (rot, trans)
            # At the corners on the floor (the sphere bottoms, where the QP's moments act),
            # fixed in the foot at this instant.
            X_WF = plant.EvalBodyPoseInWorld(ctx, body)
            p_F_bottom = X_WF.inverse().multiply(p_W.T)
            Jc.append(plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, F, p_F_bottom, W, W)[:, vi])
            pts.append(p_W)
            cols.append(LEG_COLS[i])
        n = len(self.v_idx)
        c, cd, L = self.com_state(ctx)
        p_c = np.concatenate(pts) if pts else np.zeros((0, 3))
        c_ref = np.array([c[0], c[1], c_ref_z_m])
        if pts:
            w = np.array([1.0 if weights is None else max(float(weights[i]), 1e-6)
                          for i, on in enumerate(planted) if on])  # fmt: skip
            # Each planted foot's corner centroid (xy), then their weighted mean.
            per_foot = p_c[:, :2].reshape(len(pts), -1, 2)
            centroids = per_foot.sum(axis=1) / per_foot.shape[1]
            c_ref[:2] = (w[:, None] * centroids).sum(0) / w.sum()
        v_ref = a_ref = np.zeros(3)
        if com_reference is not None:
            c_ref, v_ref, a_ref = (np.asarray(x, float) for x in com_reference)
        e_rot = self.pelvis_rotation_error(ctx)
        w_P = plant.EvalBodySpatialVelocityInWorld(ctx, self.handles.pelvis).rotational()
        q = plant.GetPositions(ctx)[self._q_sel]
        v = plant.GetVelocities(ctx)[self._v_joints_sel]
        return BalanceInputs(
            M=M, h=h, J_feet=np.concatenate(Jf) if Jf else np.zeros((0, n)),
            Jdot_v_feet=np.concatenate(af) if af else np.zeros(0),
            planted_cols=np.concatenate(cols) if cols else np.zeros(0, int),
            J_c=np.concatenate(Jc) if Jc else np.zeros((0, n)), p_c_W=p_c, mass_kg=self.mass_kg,
            p_com_W=c, v_com_W=cd, L_com_W=L, e_rot_W=e_rot,
            w_base_W=w_P, c_ref_W=c_ref, v_ref_W=v_ref, a_ref_W=a_ref,
            vdot_ref=self.tracking.reference(q, v, q_d, v_d, a_d), tau_max_Nm=self.tau_max_Nm)
