"""How high can the G1 jump? An estimate of the vertical-jump apex from the leg torque limits.

Model (every figure comes from the plant and the robot table; nothing is typed in):

1. Push-off posture family, one parameter kappa (knee angle, rad): hip pitch = -kappa/2,
   knee = kappa, ankle pitch = -kappa/2 on both legs, so the foot stays flat (hip + knee +
   ankle pitch = 0; the home posture -0.1 / 0.3 / -0.2 is one such flat-foot posture); the
   other joints at home. The stroke runs from the crouch kappa_c to the take-off kappa_t.
2. At each kappa the pelvis height above the sole is h(kappa) (forward kinematics) and the
   translational Jacobian J (3 x nv) of the sole centre S (mean of the foot's contact spheres)
   relative to the pelvis, expressed in the pelvis frame, w.r.t. the leg joint rates.
   A vertical ground force f on S needs joint torques tau = J_z^T f (statics, tau = J^T F), so
   the largest vertical force one leg can press with is
       f_max(kappa) = min_i  tau_max_i / |J_z,i|     (i over the leg's hip/knee/ankle joints,
                                                      tau_max from the actuator table);
   both legs: F(kappa) = 2 f_max(kappa). This is the conservative "no joint over its limit"
   bound (no moment at the sole).
3. Work-energy over the stroke, the robot a point mass m (all bodies but the shuttle),
   stepped sample to sample (trapezoid rule) with the speed held under the joint-velocity cap
   h_dot <= |dh/dkappa| * min(qd_knee, 2 qd_hip, 2 qd_ankle) (the family's kappa rate limit):
       v_{i+1}^2 = min(v_i^2 + 2 (F_i+1/2 / m - g) (h_{i+1} - h_i),  v_cap(h_{i+1})^2).
   Near full extension dh/dkappa -> 0, so the cap, not the torque, ends the push; the feet leave
   the floor where v peaks (take-off), somewhere inside [kappa_t, kappa_c].
4. Apex rise of the CoM after take-off: Delta = v_t^2 / (2 g). The CoM height bound used by the
   jump-mode IK is the CoM height of the take-off posture standing on the floor plus Delta.

Ignored (all make the estimate optimistic): the motors' torque-speed droop, the time to build
force, the legs' own mass moving slower than the trunk. Ignored (pessimistic): the arm swing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

from hb_drake.models.drake_plant import G1PlantHandles, foot_contact_points_F
from hb_drake.models.robot_table import JOINT_NAMES, robot_table

GRAVITY_MPS2 = 9.81
_LEG_PITCH = ("hip_pitch_joint", "knee_joint", "ankle_pitch_joint")
_FAMILY = {"hip_pitch_joint": -0.5, "knee_joint": 1.0, "ankle_pitch_joint": -0.5}  # dq/dkappa


@dataclass(frozen=True)
class JumpApex:
    """The jump estimate (SI units; heights above the floor in the robot frame B)."""

    mass_kg: float
    crouch_knee_rad: float
    takeoff_knee_rad: float  # where the feet leave the floor (peak of the speed profile)
    stroke_m: float  # pelvis rise from the crouch to take-off
    mean_push_force_N: float  # both legs, averaged over the stroke
    min_push_force_N: float
    limiting_joints: tuple[str, ...]  # the joint that bounds f_max, per stroke sample
    takeoff_speed_work_mps: float  # the work integral over the whole stroke, no speed cap
    takeoff_speed_velocity_cap_mps: float  # joint-velocity-limit cap at take-off
    takeoff_speed_mps: float
    apex_rise_m: float  # v^2 / (2 g)
    takeoff_com_height_m: float
    apex_com_height_m: float
    samples: dict  # per-sample arrays: knee_rad, pelvis_height_m, push_force_N

    def as_dict(self) -> dict:
        d = asdict(self)
        d["samples"] = {k: np.asarray(v).tolist() for k, v in self.samples.items()}
        d["limiting_joints"] = sorted(set(self.limiting_joints))
        d["formula"] = ("F(kappa) = 2 min_i tau_max_i/|J_z,i| (leg Jacobian of the sole centre, "
                        "pelvis frame); v_{i+1}^2 = min(v_i^2 + 2 (F/m - g) dh, v_cap^2), "
                        "v_cap = |dh/dkappa| min(qd_knee, 2 qd_hip, 2 qd_ankle); take-off at "
                        "max v; apex_rise = v^2 / (2 g)")  # fmt: skip
        return d


def _leg_joint_indices(side: str) -> dict[str, int]:
    return {j: JOINT_NAMES.index(f"{side}_{j}") for j in _LEG_PITCH}


def _posture_q(plant, handles, kappa: float) -> np.ndarray:
    q = np.zeros(plant.num_positions())
    q[handles.pelvis.floating_positions_start()] = 1.0  # identity quaternion, pelvis at W origin
    q[handles.shuttle.floating_positions_start()] = 1.0
    q_j = robot_table().home_q_rad().copy()
    for side in ("left", "right"):
        for j, i in _leg_joint_indices(side).items():
            q_j[i] = _FAMILY[j] * kappa
    q[handles.joint_position_indices(plant)] = q_j
    return q


def estimate_jump_apex(plant, handles: G1PlantHandles, crouch_knee_rad: float = 1.4,
                       takeoff_knee_rad: float = 0.15,
                       num_samples: int = 41) -> JumpApex:  # fmt: skip
    """Vertical-jump apex of the G1 from its leg torque and velocity limits (see module doc)."""
    if not 0.0 <= takeoff_knee_rad < crouch_knee_rad:
        raise ValueError(f"need 0 <= takeoff_knee_rad < crouch_knee_rad, got "
                         f"{takeoff_knee_rad} and {crouch_knee_rad}")  # fmt: skip
    table = robot_table()
    lo, hi = table.joint_lower_rad(), table.joint_upper_rad()
    for side in ("left", "right"):
        for j, i in _leg_joint_indices(side).items():
            for k in (crouch_knee_rad, takeoff_knee_rad):
                if not lo[i] <= _FAMILY[j] * k <= hi[i]:
                    raise ValueError(f"{side}_{j} = {_FAMILY[j] * k:.3f} rad at kappa={k} is "
                                     f"outside its limits [{lo[i]}, {hi[i]}]")  # fmt: skip
    tau_max = table.effort_limits_Nm()
    qd_max = table.velocity_limits_radps()
    ctx = plant.CreateDefaultContext()
    mass = plant.CalcTotalMass(ctx, [handles.model_instance]) - handles.shuttle.default_mass()
    v_idx = handles.joint_velocity_indices(plant)
    foot = handles.feet[0]  # the family is symmetric; the left leg stands for both
    p_FS = foot_contact_points_F()[foot.name()].mean(axis=0)
    sphere_r = min(g.size[0] for b in table.bodies if b.name == foot.name() for g in b.geoms)
    legs = _leg_joint_indices("left")
    P = handles.pelvis.body_frame()

    kappas = np.linspace(crouch_knee_rad, takeoff_knee_rad, num_samples)
    heights, forces, dh_dk, limiting = [], [], [], []
    for kappa in kappas:
        plant.SetPositions(ctx, _posture_q(plant, handles, kappa))
        p_PS = plant.CalcPointsPositions(ctx, foot.body_frame(), p_FS.reshape(3, 1), P)[:, 0]
        heights.append(-p_PS[2] + sphere_r)  # pelvis above the floor under the sole
        J = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, foot.body_frame(),
                                                    p_FS, P, P)  # fmt: skip
        Jz = {j: J[2, v_idx[i]] for j, i in legs.items()}
        ratios = {j: tau_max[legs[j]] / max(abs(Jz[j]), 1e-9) for j in legs}
        j_lim = min(ratios, key=ratios.get)
        forces.append(2.0 * ratios[j_lim])
        limiting.append(j_lim)
        dh_dk.append(-sum(Jz[j] * _FAMILY[j] for j in legs))
    heights, forces, dh_dk = np.array(heights), np.array(forces), np.abs(dh_dk)
    kd_max = min(qd_max[legs[j]] / abs(_FAMILY[j]) for j in legs)
    v_cap = dh_dk * kd_max
    # Step the work-energy balance along the stroke with the speed held under the cap:
    # v_{i+1}^2 = min(v_i^2 + 2 (F_mean/m - g) dh_i, v_cap_{i+1}^2); the feet may leave the
    # floor at any sample, so take-off is where v peaks.
    v2 = np.zeros(len(heights))
    v2_free = np.zeros(len(heights))  # the same without the velocity cap (reported)
    for i in range(len(heights) - 1):
        f_mean = 0.5 * (forces[i] + forces[i + 1])
        dw = 2.0 * (f_mean / mass - GRAVITY_MPS2) * (heights[i + 1] - heights[i])
        v2[i + 1] = max(0.0, min(v2[i] + dw, v_cap[i + 1] ** 2))
        v2_free[i + 1] = max(0.0, v2_free[i] + dw)
    i_to = int(np.argmax(v2))
    v = float(np.sqrt(v2[i_to]))
    rise = v * v / (2.0 * GRAVITY_MPS2)
    takeoff_knee_rad = float(kappas[i_to])
    heights_to = heights[i_to]

    # Take-off CoM height with the soles on the floor.
    plant.SetPositions(ctx, _posture_q(plant, handles, takeoff_knee_rad))
    plant.SetFreeBodyPose(ctx, handles.pelvis, RigidTransform([0.0, 0.0, heights_to]))
    com_z = float(plant.CalcCenterOfMassPositionInWorld(ctx, [handles.model_instance])[2])
    return JumpApex(
        mass_kg=float(mass), crouch_knee_rad=float(crouch_knee_rad),
        takeoff_knee_rad=takeoff_knee_rad, stroke_m=float(heights_to - heights[0]),
        mean_push_force_N=float(np.mean(forces[:i_to + 1])),
        min_push_force_N=float(np.min(forces[:i_to + 1])),
        limiting_joints=tuple(limiting[:i_to + 1]),
        takeoff_speed_work_mps=float(np.sqrt(np.max(v2_free))),
        takeoff_speed_velocity_cap_mps=float(v_cap[i_to]), takeoff_speed_mps=v,
        apex_rise_m=float(rise),
        takeoff_com_height_m=com_z, apex_com_height_m=com_z + rise,
        samples=dict(knee_rad=kappas, pelvis_height_m=heights, push_force_N=forces,
                     speed_cap_mps=v_cap, speed_mps=np.sqrt(v2)),
    )  # fmt: skip
