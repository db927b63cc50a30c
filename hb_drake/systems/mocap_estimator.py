"""MocapEstimator: motion capture of the shuttle and the robot base, a drag-aware shuttle
estimate, and the predicted crossing of the robot's plane.

Why a sliding-window fit and not an EKF: the unknown that matters is the shuttle's drag k (it
varies +-33% between shuttles and moves a 0.3 s prediction by decimetres), and a serve's first
frames carry no velocity prior. A batch fit of (p, v, k) through the flight law over the last
``mocap.fit_window_samples`` frames (0.5 s by default) is the maximum-a-posteriori estimate of
exactly that window (no process-noise tuning, no linearization drift), restarts cleanly at
launches and racket hits by dropping the samples before the jump, and handles dropped frames as
missing residual rows. Its cost (one Gauss-Newton iteration every ``mocap.fit_every_frames``
frames, ~0.5 ms on the 2-core machine) is measured by ``benchmarks/systems.py``.

Frames: court frame C = plant world W. Yaw frame Y: origin at the measured base position,
x along the base heading, z up (p_Y = Rz(-yaw) (p_C - p_base)).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

from hb_drake.physics.flight import fast_step_xyz
from hb_drake.physics.plane_crossing import predict_plane_crossing
from hb_drake.policies.observation_terms import PLANNER_HISTORY_LENGTH, planner_observation
from hb_drake.systems.mocap_tracking import (
    FLOOR_BAND_SIGMAS, FLOOR_FRAMES, MIN_VALID_SAMPLES, MocapScalars, MocapScalarsView,
    MocapTracker,
)  # fmt: skip

# The tracker's constants stay importable from here, where callers have found them.
__all__ = ["EstimatorStatusView", "FLOOR_BAND_SIGMAS", "FLOOR_FRAMES", "MIN_VALID_SAMPLES",
           "MocapEstimator", "PLANNER_OBSERVATION_SIZE", "PlannerObservationView",
           "PredictedCrossingView", "ShuttleEstimateView"]  # fmt: skip

_XYZ = ("x", "y", "z")
PlannerObservationView = namedview("PlannerObservationView",
    [f"shuttle_C_{i}_{a}_m" for i in range(PLANNER_HISTORY_LENGTH) for a in _XYZ]
    + [f"shuttle_Y_{i}_{a}_m" for i in range(PLANNER_HISTORY_LENGTH) for a in _XYZ]
    + [f"base_{a}_m" for a in _XYZ] + ["heading_cos", "heading_sin"])  # fmt: skip
PLANNER_OBSERVATION_SIZE = len(PlannerObservationView.get_fields())  # 35
ShuttleEstimateView = namedview("ShuttleEstimateView",
                                ["p_x_m", "p_y_m", "p_z_m", "v_x_mps", "v_y_mps", "v_z_mps",
                                 "valid"])  # fmt: skip
PredictedCrossingView = namedview("PredictedCrossingView",
                                  ["t_s", "p_x_m", "p_y_m", "p_z_m", "valid"])
EstimatorStatusView = namedview("EstimatorStatusView", [
    "coasting",          # 1 while the latest frame(s) were dropped and the estimate is flown on
    "missing_frames",    # consecutive dropped shuttle frames
    "segment_samples",   # frames in the current fit (since the last launch / hit / restart)
    "fit_rms_m",         # RMS residual of the last fit (m)
    "k_per_m",           # fitted drag k (1/m)
    "estimate_t_s",      # time of the last frame (s): the estimate's reference time
    "segment_breaks",    # restarts so far (launches, hits, lost tracks)
])  # fmt: skip

class MocapEstimator(LeafSystem):
    """Mocap sampling + drag-model fit + plane-crossing prediction (a periodic discrete update
    at ``mocap.rate_hz``; all state in the Context).

    Input ports:
        instance_state (optional, declared with ``instance_state_layout``): the plant's state
            output of the instance holding the shuttle and the base; read instead of
            ``body_poses`` when connected.
        body_poses (abstract, list[RigidTransform]): ``plant.get_body_poses_output_port()``;
            the shuttle and base entries are picked by the body indices given to the
            constructor. A non-finite shuttle pose is a lost frame (what a mocap system reports
            for lost markers); a non-finite base pose raises.
        occluded (1, optional): > 0.5 drops the shuttle frame (scripted occlusions).

    Output ports:
        planner_observation (35): the last 5 shuttle positions in C, oldest first (15, m), the
            same in the yaw frame Y (15, m), the measured base position in C (3, m), the
            heading (cos yaw, sin yaw). A dropped frame's entry is the model's coasted position.
        shuttle_estimate (7): p_C (3, m), v_C (3, m/s), valid; flown by the model from the last
            frame to the context time, so it is current at any evaluation time.
        predicted_crossing (5): t_s (absolute simulation time, s), p_C (3, m), valid: the first
            crossing of the hit plane x = x_base + ``serve.target_plane_offset_m`` moving toward
            -x, above the floor, within ``mocap.prediction_horizon_s``.
        estimator_status (7): ``EstimatorStatusView`` (coasting flag, missing frames, ...).

    Never NaN: before the first fit every output is zeros with valid = 0. Dropped frames coast
    on the model (status.coasting = 1); once the whole window (``mocap.fit_window_samples``)
    has been dropped the estimate and the prediction are flagged invalid. A shuttle on the floor
    (``FLOOR_FRAMES`` frames at floor height: at rest or sliding, between serves) is not in
    flight and is not fitted: shuttle_estimate and predicted_crossing have valid = 0 and
    status.segment_samples = 0 until it leaves the floor (its launch counts one segment break);
    planner_observation takes its frames as usual.
    """

    def __init__(self, config, shuttle_body_index, base_body_index, seed: int | None = None,
                 base_marker_baseline_m: float = 0.2,
                 plant_time_step_s: float | None = None,
                 instance_state_layout=None):  # fmt: skip
        """Args:
            config: ``HbConfig`` (mocap, shuttle, seed used).
            shuttle_body_index, base_body_index: indices into ``body_poses`` (e.g.
                ``handles.shuttle.index()``, ``handles.pelvis.index()``).
            seed: noise/dropout seed; default ``config.seed``.
            base_marker_baseline_m: spacing of the base markers; the heading noise is
                noise_std / baseline (rad).
            plant_time_step_s: the time step h of the discrete plant the poses come from;
                default ``config.sim.time_step_s`` (the rally's plant). Between its steps
                t_n < t < t_n+1 a discrete plant holds x(t_n+1) (the step's result), so a frame
                read at t is the state at t_n+1: frames are taken off the step grid (phase
                0.36 h) and stamped with t_n+1. Pass 0 for a continuous plant or fixed inputs:
                frames are then taken on t = n / rate and stamped with the context time. The
                flight model is the step law at h (``config.sim.time_step_s`` when 0).
            instance_state_layout: optional (state size, shuttle p_W indices (3), base
                quaternion wxyz indices (4), base p_W indices (3)) of a model instance's state
                vector holding both bodies (``RobotStateLayout``'s ``state_size``,
                ``shuttle_p_W``, ``quat_wxyz``, ``p_WB``): declares the ``instance_state``
                input; when it is connected the frames are read from it instead of
                ``body_poses`` (the same poses; ~3 us per frame instead of ~40 us for the
                all-body list).
        """
        super().__init__()
        m = config.mocap
        self._period_s = 1.0 / m.rate_hz
        if plant_time_step_s is None:
            plant_time_step_s = config.sim.time_step_s
        self._plant_h = None if plant_time_step_s <= 0.0 else float(plant_time_step_s)
        # The flight model is the engines' step law at the physics step (hb_drake.physics.flight).
        self._law_h = float(config.sim.time_step_s) if self._plant_h is None else self._plant_h
        offset_s = 0.0 if self._plant_h is None else 0.3618 * self._plant_h
        self._tracker = MocapTracker(config, int(config.seed if seed is None else seed),
                                     self._law_h, base_marker_baseline_m)  # fmt: skip
        self._window = self._tracker.window
        self._plane_offset_m = float(config.serve.target_plane_offset_m)  # the hit plane
        self._horizon_s = float(m.prediction_horizon_s)
        self._shuttle_index = int(shuttle_body_index)
        self._base_index = int(base_body_index)

        self._poses = self.DeclareAbstractInputPort("body_poses",
                                                    AbstractValue.Make([RigidTransform()]))
        self._occluded = self.DeclareVectorInputPort("occluded", 1)
        self._state = None
        if instance_state_layout is not None:
            size, shuttle_p, quat, base_p = instance_state_layout
            self._x_shuttle = [int(i) for i in shuttle_p]
            self._x_quat = [int(i) for i in quat]
            self._x_base = [int(i) for i in base_p]
            self._state = self.DeclareVectorInputPort("instance_state", int(size))
        self._scalars = self.DeclareDiscreteState(len(MocapScalarsView.get_fields()))
        # Window buffer: times (W), positions (3W), flags (W: 1 = a frame of the current segment).
        self._buffer = self.DeclareDiscreteState(5 * self._window)
        self._history = self.DeclareDiscreteState(3 * PLANNER_HISTORY_LENGTH)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period_s, offset_s, self._update)

        xd = {self.xd_ticket()}
        self.DeclareVectorOutputPort("planner_observation", BasicVector(PLANNER_OBSERVATION_SIZE),
                                     self._calc_observation, prerequisites_of_calc=xd)  # fmt: skip
        self.DeclareVectorOutputPort("shuttle_estimate", BasicVector(7), self._calc_estimate,
                                     prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})
        self.DeclareVectorOutputPort("predicted_crossing", BasicVector(5), self._calc_crossing,
                                     prerequisites_of_calc=xd)  # fmt: skip
        self.DeclareVectorOutputPort("estimator_status",
                                     BasicVector(len(EstimatorStatusView.get_fields())),
                                     self._calc_status, prerequisites_of_calc=xd)  # fmt: skip

    @property
    def period_s(self) -> float:
        return self._period_s

    # ---- update -----------------------------------------------------------------------------

    def _update(self, context, discrete_state) -> None:
        s = MocapScalars(context.get_discrete_state(self._scalars).get_value())
        buf = context.get_discrete_state(self._buffer).get_value().copy()
        hist = context.get_discrete_state(self._history).get_value().copy().reshape(-1, 3)
        t = context.get_time()
        if self._plant_h is not None:  # the time of the plant state this frame sees
            t = float(np.ceil(t / self._plant_h - 1e-9)) * self._plant_h
        p_true, p_B, yaw = self._read_frame(context)
        if not (np.isfinite(p_B).all() and math.isfinite(yaw)):
            raise ValueError(f"MocapEstimator: non-finite base pose at t={t:.4f} s: {p_B}")
        occluded = self._occluded.HasValue(context) and self._occluded.Eval(context)[0] > 0.5
        self._tracker.step(s, buf, hist, t, p_true, p_B, yaw, occluded)
        discrete_state.set_value(self._scalars, s.array())
        discrete_state.set_value(self._buffer, buf)
        discrete_state.set_value(self._history, hist.ravel())

    def _read_frame(self, context):
        """(true shuttle p_W, base p_W, base yaw rad) from ``instance_state`` when connected,
        else from ``body_poses``."""
        if self._state is not None and self._state.HasValue(context):
            x = self._state.Eval(context)
            w, qx, qy, qz = x[self._x_quat]
            # The yaw of R(q / |q|) (R10 = 2(xy + wz) / |q|^2, R00 = 1 - 2(y^2 + z^2) / |q|^2):
            # the state's quaternion drifts off unit length between the plant's
            # normalizations, which its pose (body_poses) divides out.
            n2 = w * w + qx * qx + qy * qy + qz * qz
            yaw = math.atan2(2.0 * (qx * qy + w * qz) / n2, 1.0 - 2.0 * (qy * qy + qz * qz) / n2)
            return x[self._x_shuttle], x[self._x_base], yaw
        poses = self._poses.Eval(context)
        X_WS, X_WB = poses[self._shuttle_index], poses[self._base_index]
        R_WB = X_WB.rotation().matrix()
        yaw = math.atan2(R_WB[1, 0], R_WB[0, 0]) if np.isfinite(R_WB).all() else math.nan
        return X_WS.translation(), X_WB.translation(), yaw

    def segment_frames(self, context):
        """The frames of the current fit segment: (t_s (N,), p_C_m (N, 3)), oldest first (the
        noisy measurements the estimate is fitted to; for benchmarks and logs)."""
        buf = context.get_discrete_state(self._buffer).get_value()
        W = self._window
        keep = buf[4 * W:] > 0.5
        return buf[:W][keep].copy(), buf[W:4 * W].reshape(W, 3)[keep].copy()

    # ---- outputs ----------------------------------------------------------------------------

    def _scalars_view(self, context) -> MocapScalars:
        return MocapScalars(context.get_discrete_state(self._scalars).get_value())

    def _calc_observation(self, context, output) -> None:
        s = self._scalars_view(context)
        hist = context.get_discrete_state(self._history).get_value().reshape(-1, 3)
        base = np.array([s.base_x, s.base_y, s.base_z])
        obs = planner_observation(hist, base, s.base_yaw)
        if s.history_filled < 0.5:  # no shuttle frame yet: no fake relative positions
            obs[15:30] = 0.0
        output.SetFromVector(obs)

    def _estimate_now(self, context):
        """(p, v, k, valid) flown from the last frame to the context time."""
        s = self._scalars_view(context)
        if s.est_valid < 0.5:
            return np.zeros(3), np.zeros(3), 0.0
        p = (s.est_px, s.est_py, s.est_pz)
        v = (s.est_vx, s.est_vy, s.est_vz)
        dt = context.get_time() - s.est_t_s  # < 0 by up to a plant step for stamped frames
        if dt != 0.0:
            p, v = fast_step_xyz(p, v, s.anchor_k, dt, self._law_h)
        return np.array(p), np.array(v), 1.0

    def _calc_estimate(self, context, output) -> None:
        p, v, valid = self._estimate_now(context)
        output.SetFromVector(np.concatenate([p, v, [valid]]))

    def _calc_crossing(self, context, output) -> None:
        s = self._scalars_view(context)
        out = np.zeros(5)  # PredictedCrossingView layout: t_s, p_x_m, p_y_m, p_z_m, valid
        if s.est_valid > 0.5:
            c = predict_plane_crossing([s.est_px, s.est_py, s.est_pz],
                                       [s.est_vx, s.est_vy, s.est_vz], s.anchor_k,
                                       s.base_x + self._plane_offset_m,
                                       horizon_s=self._horizon_s, direction=-1.0,
                                       law_step_s=self._law_h)  # fmt: skip
            if c.found:
                out[0] = s.est_t_s + c.dt_s
                out[1:4] = c.p_C_m
                out[4] = 1.0
        output.SetFromVector(out)

    def _calc_status(self, context, output) -> None:
        s = self._scalars_view(context)
        # EstimatorStatusView layout.
        output.SetFromVector(np.array([s.coasting, s.missing, s.segment_samples, s.fit_rms_m,
                                       s.anchor_k, s.est_t_s, s.breaks]))  # fmt: skip
