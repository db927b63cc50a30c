"""The mocap estimator's per-frame logic on its state arrays, no Drake system: the frame's
seeded noise and dropout, the fit window, the floor and innovation gates, the drag-flight refit
and the planner history (``MocapEstimator`` keeps the arrays in its Context and calls
:meth:`MocapTracker.step` once per frame; see its docstring for the behaviour).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.containers import namedview

from hb_drake.physics.trajectory_fit import fit_drag_trajectory, initial_guess, propagate_theta
from hb_drake.systems.plain_scalars import plain_scalars

MocapScalarsView = namedview("MocapEstimatorScalars", [
    "tick", "has_fit", "anchor_t_s", "anchor_px", "anchor_py", "anchor_pz", "anchor_vx",
    "anchor_vy", "anchor_vz", "anchor_k", "est_t_s", "est_px", "est_py", "est_pz", "est_vx",
    "est_vy", "est_vz", "est_valid", "coasting", "missing", "segment_samples", "fit_rms_m",
    "breaks", "base_x", "base_y", "base_z", "base_yaw", "history_filled",
    "floor_frames",  # consecutive measured frames at floor height (see FLOOR_FRAMES)
    "frames_since_fit",  # measured frames since the last fit (mocap.fit_every_frames)
])  # fmt: skip
MocapScalars = plain_scalars(MocapScalarsView)  # the update's working copy (~150 reads/writes)


# Frames in a segment before the estimate is called valid (50 ms at 120 Hz).
MIN_VALID_SAMPLES = 6
# A shuttle measured at floor height (z <= contact radius + FLOOR_BAND_SIGMAS sigma + 1 mm: 2 cm
# at the default 14 mm radius and 1 mm noise) in this many consecutive frames (17 ms from first to
# last) is on the floor, not in flight: a flight that low is within 6 mm of touching down, and to
# stay there for 17 ms it must be descending at < ~0.4 m/s, which only a shuttle at rest or
# sliding on the floor does (landings come in at metres per second). On the floor the drag-flight
# fit has nothing to describe (it fails its RMS gate frame after frame and restarts), so it is
# skipped: no flight estimate (valid = 0), no crossing, the window's frames leave the segment (a
# launch or a hit starts a clean one). ~40% of a rally's frames, between serves.
FLOOR_FRAMES = 3
FLOOR_BAND_SIGMAS = 5.0
# Mocap random stream id (keeps it apart from the serve machine's [seed, j, 0|1] streams).
_MOCAP_STREAM = 1_000_003


class MocapTracker:
    """The estimator's parameters and its per-frame update (pure: the state is passed in)."""

    def __init__(self, config, seed: int, law_step_s: float, base_marker_baseline_m: float = 0.2):
        """Args:
            config: ``HbConfig`` (mocap, shuttle used).
            seed: noise/dropout seed.
            law_step_s: the flight model's physics step h (s).
            base_marker_baseline_m: spacing of the base markers; the heading noise is
                noise_std / baseline (rad).
        """
        m = config.mocap
        self._law_h = float(law_step_s)
        self._sigma_m = float(m.noise_std_m)
        self._sigma_yaw = self._sigma_m / base_marker_baseline_m
        self._p_drop = float(m.dropout_probability)
        self.window = int(m.fit_window_samples)
        self._fit_every = int(m.fit_every_frames)
        lo, hi = config.shuttle.drag_k_range_per_m
        self._k_prior = 0.5 * (lo + hi)
        self._k_prior_std = max(0.25 * (hi - lo), 0.01)
        self._seed = int(seed)
        # Innovation gate: a new frame this far from the prediction starts a new segment (a
        # launch or a hit: a 3 m/s kick moves the shuttle 2.5 cm in one 8 ms frame).
        self._gate_m = 0.02 + 6.0 * self._sigma_m
        # A fit whose RMS residual (3-D) exceeds this is not the drag flight of one shuttle.
        self._rms_gate_m = 3.0 * np.sqrt(3.0) * max(self._sigma_m, 1e-4) + 1e-3
        self._floor_z_m = (float(config.shuttle.contact_radius_m)
                           + FLOOR_BAND_SIGMAS * self._sigma_m + 1e-3)  # fmt: skip

    def step(self, s, buf: np.ndarray, hist: np.ndarray, t: float, p_true: np.ndarray,
             p_B: np.ndarray, yaw: float, occluded: bool) -> None:  # fmt: skip
        """One mocap frame at time t (s) of the true shuttle position p_true (a non-finite one
        is a lost frame), the base position p_B and yaw (finite): updates the scalars ``s``
        (``MocapScalars``), the window ``buf`` (5 W: times, positions, flags) and the planner
        history ``hist`` (H, 3) in place."""
        W = self.window
        buf_t, buf_p, buf_f = buf[:W], buf[W:4 * W].reshape(W, 3), buf[4 * W:]
        # Fixed draws per frame from a per-frame seeded stream: same seed -> same frames. One
        # standard_normal(7) is the same stream as the draws of 3 + 3 + 1 it replaces.
        rng = np.random.default_rng([self._seed, _MOCAP_STREAM, int(s.tick)])
        u_drop = rng.random()
        z = rng.standard_normal(7)
        n_shuttle = z[0:3] * self._sigma_m
        n_base = z[3:6] * self._sigma_m
        n_yaw = z[6] * self._sigma_yaw

        s.base_x, s.base_y, s.base_z = (p_B + n_base).tolist()
        s.base_yaw = yaw + n_yaw
        dropped = bool(occluded or u_drop < self._p_drop or not np.isfinite(p_true).all())
        meas = p_true + n_shuttle

        # Slide the window (one slice copy per array; np.roll allocated and indexed).
        buf_t[:-1] = buf_t[1:]
        buf_p[:-1] = buf_p[1:]
        buf_f[:-1] = buf_f[1:]
        buf_t[-1], buf_p[-1], buf_f[-1] = t, (0.0 if dropped else meas), (0.0 if dropped else 1.0)

        if not dropped:
            was_on_floor = s.floor_frames >= FLOOR_FRAMES
            s.floor_frames = s.floor_frames + 1.0 if meas[2] <= self._floor_z_m else 0.0
            if s.floor_frames >= FLOOR_FRAMES:
                self._on_floor(s, buf_f, hist, meas, t)
                return
            if was_on_floor:  # left the floor: a launch or a hit, a new segment
                s.breaks += 1

        est = np.array([s.est_px, s.est_py, s.est_pz, s.est_vx, s.est_vy, s.est_vz, s.anchor_k])
        if s.has_fit > 0.5 and t > s.est_t_s:
            est = propagate_theta(est, t - s.est_t_s, self._law_h)  # the model's prediction
        if not dropped and s.has_fit > 0.5:
            d = meas - est[:3]
            if math.sqrt(d.dot(d)) > self._gate_m:  # np.linalg.norm's own formula for 1-D
                buf_f[:-1] = 0.0  # a launch or a hit: the older frames are another flight
                s.has_fit, s.breaks = 0.0, s.breaks + 1

        if dropped:
            s.missing += 1
            s.coasting = 1.0
            if np.count_nonzero(buf_f) == 0:  # the whole window lost: nothing left to trust
                s.has_fit = 0.0
        else:
            s.missing, s.coasting = 0.0, 0.0
            s.frames_since_fit += 1.0
            # Refit every fit_every_frames measured frames (and whenever there is no fit, e.g.
            # after a launch or a hit); in between the frame is buffered and the estimate is the
            # model's flight from the last fit (``est`` above), which the gate just checked.
            if s.has_fit < 0.5 or s.frames_since_fit >= self._fit_every:
                est = self._refit(s, buf_t, buf_p, buf_f, est)
                s.frames_since_fit = 0.0
        if not np.isfinite(est).all():  # a diverged fit: drop it rather than emit NaN
            est = np.concatenate([np.zeros(6), [self._k_prior]])
            s.has_fit, s.breaks = 0.0, s.breaks + 1
            buf_f[:-1] = 0.0
        s.est_t_s = t
        s.est_px, s.est_py, s.est_pz, s.est_vx, s.est_vy, s.est_vz = est[:6].tolist()
        s.segment_samples = float(np.count_nonzero(buf_f))
        s.est_valid = float(s.has_fit > 0.5 and s.segment_samples >= MIN_VALID_SAMPLES
                            and s.missing < W)  # fmt: skip

        # Planner history: the frame, or the coasted model position when it was dropped.
        entry = (meas if not dropped else (est[:3] if s.has_fit > 0.5 else hist[-1]))
        self._push_history(s, hist, entry, not dropped)

    def _push_history(self, s, hist, entry, measured: bool) -> None:
        """Push the frame's planner-history entry and count the frame."""
        if s.history_filled < 0.5:
            if measured:
                hist[:] = entry  # first frame ever: no fake zeros in the history
                s.history_filled = 1.0
        else:
            hist[:-1] = hist[1:]
            hist[-1] = entry
        s.tick += 1

    def _on_floor(self, s, buf_f, hist, meas, t) -> None:
        """A measured frame of a shuttle on the floor (see ``FLOOR_FRAMES``): no fit, no flight
        estimate; the planner history takes the frame as usual."""
        buf_f[:] = 0.0  # not flight samples: a launch must not be fitted together with them
        s.has_fit, s.missing, s.coasting = 0.0, 0.0, 0.0
        s.est_t_s = t
        s.est_px, s.est_py, s.est_pz = meas.tolist()
        s.est_vx = s.est_vy = s.est_vz = 0.0
        s.segment_samples, s.est_valid = 0.0, 0.0
        self._push_history(s, hist, meas, True)

    def _fit(self, t, p, theta0, iterations):
        return fit_drag_trajectory(t, p, theta0, noise_std_m=self._sigma_m,
                                   k_prior_per_m=self._k_prior,
                                   k_prior_std_per_m=self._k_prior_std,
                                   max_iterations=iterations,
                                   tol_m=0.02 * max(self._sigma_m, 1e-4),
                                   law_step_s=self._law_h)  # fmt: skip

    def _refit(self, s, buf_t, buf_p, buf_f, est):
        """Fit the current segment's frames; restart on the newest frames if the fit is not one
        drag flight. Returns the state (p, v, k) at the newest frame; updates ``s``."""
        idx = np.flatnonzero(buf_f > 0.5)
        if len(idx) < 3:
            s.has_fit = 0.0
            return np.concatenate([buf_p[-1], np.zeros(3), [self._k_prior]])
        t, p = buf_t[idx], buf_p[idx]
        warm = s.has_fit > 0.5 and s.anchor_t_s <= t[0] + 1e-9
        if warm:
            theta0 = np.array([s.anchor_px, s.anchor_py, s.anchor_pz, s.anchor_vx, s.anchor_vy,
                               s.anchor_vz, s.anchor_k])  # fmt: skip
            if t[0] > s.anchor_t_s + 1e-9:
                theta0 = propagate_theta(theta0, t[0] - s.anchor_t_s, self._law_h)
            fit = self._fit(t, p, theta0, 1)  # warm: one Gauss-Newton step per new frame
        else:
            fit = self._fit(t, p, initial_guess(t, p, self._k_prior), 4)
        if fit.rms_m > self._rms_gate_m:
            # Not one flight (an undetected hit, or a shuttle at rest): restart on the last 3.
            buf_f[: idx[-3]] = 0.0
            s.breaks += 1
            t, p = buf_t[idx[-3:]], buf_p[idx[-3:]]
            fit = self._fit(t, p, initial_guess(t, p, self._k_prior), 4)
        finite = (np.isfinite(fit.theta).all() and np.isfinite(fit.p_last_C_m).all()
                  and np.isfinite(fit.v_last_C_mps).all() and np.isfinite(fit.rms_m))
        if not finite:  # never store (or emit) a diverged fit
            s.has_fit = 0.0
            return np.concatenate([buf_p[-1], np.zeros(3), [self._k_prior]])
        s.has_fit = float(fit.rms_m <= self._rms_gate_m)
        s.anchor_t_s = t[0]
        s.anchor_px, s.anchor_py, s.anchor_pz = fit.theta[0:3]
        s.anchor_vx, s.anchor_vy, s.anchor_vz = fit.theta[3:6]
        s.anchor_k = fit.theta[6]
        s.fit_rms_m = fit.rms_m
        return np.concatenate([fit.p_last_C_m, fit.v_last_C_mps, [fit.theta[6]]])
