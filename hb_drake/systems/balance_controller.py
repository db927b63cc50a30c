"""BalanceController: the whole-body balance QP (hb_drake.control.balance_qp) as a LeafSystem.

Each tick (``balance.rate_hz``) it reads the robot's state and the player's joint plan (the
striker's desired state: the arm swing, the legs' posture), forms the QP on the centroidal
dynamics (:class:`hb_drake.control.balance_model.DrakeBalanceModel`: CoM and angular momentum
from the plant, the support polygon from the planted feet, torque and friction limits), solves
it and holds the joint torques until the next tick. The tick's contact forces are kept in the
Context as the next tick's starting point (``BalanceQp.solve``'s ``f_guess``: the next tick is
first tried on their active set, exactly, and OSQP runs only when that check fails).

The torques go into the plant's actuation input. Drake adds the actuation input to the output
of its PD-controlled actuators and clips the sum at the effort limit (MultibodyPlant docs,
"Actuation": u = clamp(u_ff + PD(q_d, v_d), -e, e); measured in Drake 1.51), so the PD on the
same desired state stays as a feedback on top of the QP's torques.

The plan's accelerations a_d come from the optional "arm_plan" input (the striker's q, v, vdot)
or else are the finite difference of the desired velocity between ticks (the striker's cubic
segments have continuous v, so the difference is their mean acceleration over the tick).

Ports:
  inputs  "robot_state" (plant.get_state_output_port(model_instance): q, v of the instance),
          "desired_state" (58: q_d (29, JOINT_NAMES order) rad, v_d (29) rad/s),
          "support" (2: left, right weight in [0, 1], or < 0) — optional: a foot with weight
          > 0 is planted and the weights share the CoM's xy target between the planted feet (a
          step's weight shift); < 0: planted when on the floor (a landing); unconnected, a foot is planted when its sole is within
          ``balance.planted_height_m`` of the floor, weights equal,
          "arm_plan" (87: q, v, vdot (29 each) of the joint plan) — optional: its vdot is the
          plan's acceleration,
          "com_reference" (10: p (3), v (3), a (3) in W, active (> 0.5)) — optional: the CoM
          trajectory to track (a jump's crouch and push, a landing); inactive or unconnected:
          the support target at the standing height,
          "momentum_gains" (3: k_ang_per_s, kp_rot_per_s2, kd_rot_per_s) — optional: the
          angular terms of Ldot_des for this tick (a jump's push regulates the centroidal
          angular momentum to zero with the pelvis free); a NaN entry keeps ``balance``'s value.
  outputs "actuation" (29, N·m) -> plant.get_actuation_input_port(model_instance),
          "balance_info" (INFO_SIZE: see INFO_FIELDS) for logging.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem

from hb_drake.control.balance_model import DrakeBalanceModel, JointTracking
from hb_drake.control.balance_qp import BalanceQp, BalanceQpParams
from hb_drake.models.drake_plant import G1PlantHandles, set_home_state
from hb_drake.models.robot_table import NUM_JOINTS

INFO_FIELDS = ("cop_x_m", "cop_y_m", "left_planted", "right_planted", "qp_success",
               "normal_force_N", "com_x_m", "com_y_m")  # fmt: skip
INFO_SIZE = len(INFO_FIELDS)
COM_REFERENCE_SIZE = 10
# The momentum_gains input's entries, in order: BalanceQpParams fields (a source names its own
# values after them, as Legwork's jump phases do with JumpParams' push_* / land_* fields).
MOMENTUM_GAIN_NAMES = ("k_ang_per_s", "kp_rot_per_s2", "kd_rot_per_s")


def qp_params(balance_cfg) -> BalanceQpParams:
    """The QP's parameters from ``HbConfig.balance``."""
    c = balance_cfg
    return BalanceQpParams(mu=c.mu, f_min_N=c.f_min_N, kp_com_per_s2=c.kp_com_per_s2,
                           kd_com_per_s=c.kd_com_per_s, k_ang_per_s=c.k_ang_per_s,
                           kp_rot_per_s2=c.kp_rot_per_s2, kd_rot_per_s=c.kd_rot_per_s,
                           inertia_kgm2=c.inertia_kgm2, w_ang=c.w_ang,
                           w_post=c.w_post)  # fmt: skip


class BalanceController(LeafSystem):
    """Whole-body balance for the G1 (see the module docstring)."""

    def __init__(self, plant, handles: G1PlantHandles, balance_cfg):
        """
        Args:
            plant: the finalized plant (read on a scratch context; never the simulation's).
            handles: from ``add_g1_racket``.
            balance_cfg: ``HbConfig.balance``.
        """
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("BalanceController needs a finalized plant")
        self._plant, self._handles, self._cfg = plant, handles, balance_cfg
        self._model = DrakeBalanceModel(plant, handles,
                                        JointTracking.critically_damped(balance_cfg.tracking_hz),
                                        balance_cfg.planted_height_m)  # fmt: skip
        self._qp = BalanceQp(len(self._model.v_idx), qp_params(balance_cfg))
        # The QP's parameters for the last momentum_gains value (it holds for many ticks).
        self._gains_params: tuple[bytes, BalanceQpParams] | None = None
        # Scratch context: fully overwritten from robot_state every tick (no state kept in it).
        self._scratch = plant.CreateDefaultContext()
        set_home_state(plant, self._scratch, handles)
        # The standing CoM height of the home posture: the QP's height target.
        self._c_ref_z_m = float(self._model.com_state(self._scratch)[0][2])
        self._period_s = 1.0 / balance_cfg.rate_hz
        mi = handles.model_instance
        self._robot_state = self.DeclareVectorInputPort("robot_state",
                                                        plant.num_multibody_states(mi))
        self._desired = self.DeclareVectorInputPort("desired_state", 2 * NUM_JOINTS)
        self._support = self.DeclareVectorInputPort("support", 2)
        self._com_ref = self.DeclareVectorInputPort("com_reference", COM_REFERENCE_SIZE)
        self._arm_plan = self.DeclareVectorInputPort("arm_plan", 3 * NUM_JOINTS)
        self._gains = self.DeclareVectorInputPort("momentum_gains",
                                                   len(MOMENTUM_GAIN_NAMES))
        self._tau_index = self.DeclareDiscreteState(NUM_JOINTS)
        self._vd_index = self.DeclareDiscreteState(np.full(NUM_JOINTS, np.nan))
        info0 = np.zeros(INFO_SIZE)
        info0[:2] = np.nan
        self._info_index = self.DeclareDiscreteState(info0)
        # The last tick's contact forces (3 per planted corner, zero-padded) and their count:
        # the next solve's starting point.
        self._n_f_max = 3 * sum(len(p_F.T) for p_F in self._model.p_F)
        self._f_index = self.DeclareDiscreteState(np.zeros(1 + self._n_f_max))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period_s, 0.0, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)  # one tick on demand (tests)
        self.DeclareStateOutputPort("actuation", self._tau_index)
        self.DeclareStateOutputPort("balance_info", self._info_index)

    @property
    def com_height_target_m(self) -> float:
        return self._c_ref_z_m

    def _params_for_gains(self, g: np.ndarray) -> BalanceQpParams:
        """The QP's parameters with the momentum gains g (3; a NaN keeps ``balance``'s)."""
        key = g.tobytes()
        if self._gains_params is None or self._gains_params[0] != key:
            given = {n: float(x) for n, x in zip(MOMENTUM_GAIN_NAMES, g) if np.isfinite(x)}
            params = dataclasses.replace(self._qp.params, **given)
            self._gains_params = (key, params)
        return self._gains_params[1]

    def _update(self, context, discrete_state) -> None:
        plant, mi = self._plant, self._handles.model_instance
        plant.SetPositionsAndVelocities(self._scratch, mi, self._robot_state.Eval(context))
        xd = self._desired.Eval(context)
        q_d, v_d = xd[:NUM_JOINTS], xd[NUM_JOINTS:]
        v_prev = context.get_discrete_state(self._vd_index).get_value()
        if self._arm_plan.HasValue(context):  # the plan's own acceleration
            a_d = np.array(self._arm_plan.Eval(context)[2 * NUM_JOINTS:], float)
        elif np.all(np.isfinite(v_prev)):
            a_d = (v_d - v_prev) / self._period_s
        else:
            a_d = np.zeros_like(v_d)
        weights = None
        corners = self._model.corners_W(self._scratch)
        detected = self._model.planted(self._scratch, corners)
        if self._support.HasValue(context):
            support = self._support.Eval(context)
            # A negative weight: that foot is planted when it is on the floor, weight 1.
            weights = [1.0 if w < 0.0 else float(w) for w in support]
            planted = tuple(bool(on) if w < 0.0 else bool(w > 0.0)
                            for w, on in zip(support, detected))  # fmt: skip
        else:
            planted = detected
        com_ref = None
        if self._com_ref.HasValue(context):
            r = self._com_ref.Eval(context)
            if r[9] > 0.5:
                com_ref = (r[0:3], r[3:6], r[6:9])
        d = self._model.inputs(self._scratch, q_d, v_d, a_d, self._c_ref_z_m, planted, weights,
                               com_ref, corners)  # fmt: skip
        params = None
        if self._gains.HasValue(context):
            params = self._params_for_gains(np.asarray(self._gains.Eval(context), float))
        f_prev = context.get_discrete_state(self._f_index).get_value()
        n_f = 3 * len(d.p_c_W)
        sol = self._qp.solve(d, f_prev[1:1 + n_f] if int(f_prev[0]) == n_f > 0 else None,
                             params)  # fmt: skip
        f_next = np.zeros(1 + self._n_f_max)
        if sol.success:
            f_next[0], f_next[1:1 + n_f] = n_f, sol.f_W_N.ravel()
        discrete_state.get_mutable_vector(self._f_index).SetFromVector(f_next)
        discrete_state.get_mutable_vector(self._tau_index).SetFromVector(sol.tau_Nm)
        discrete_state.get_mutable_vector(self._vd_index).SetFromVector(v_d)
        info = [sol.p_cop_W[0], sol.p_cop_W[1], float(planted[0]), float(planted[1]),
                float(sol.success),
                float(sol.f_W_N[:, 2].sum()) if len(sol.f_W_N) else 0.0, d.p_com_W[0],
                d.p_com_W[1]]  # fmt: skip
        discrete_state.get_mutable_vector(self._info_index).SetFromVector(info)
