"""The planner's mocap view of the training worlds: the runtime's ``MocapEstimator`` frames.

The Drake ``MocapEstimator`` samples the shuttle and the base at ``mocap.rate_hz`` (120 Hz)
with ``mocap.noise_std_m`` Gaussian noise (1 mm; the heading gets noise_std / marker
baseline), loses a frame with ``mocap.dropout_probability``, and keeps the last 5 shuttle
entries (oldest first) for ``planner_observation``. Here the same frames are taken from the
training worlds: frame j of a world is the state after physics step ceil((j / rate + phase)
/ h), as a discrete plant holds it, with phase 0.3618 h as the estimator's update offset.

What differs from the runtime, and why: a dropped frame's entry is coasted at the velocity of
the last two entries (the estimator flies its drag fit; the batched fit per world per frame
would cost more than the physics), and the shuttle position after each physics step is read
from :class:`TrackedShuttleBatch`, which records it during the worlds' own step loop.
"""

from __future__ import annotations

import numpy as np

from training.env.shuttle_flight import ShuttleBatch

HISTORY_LENGTH = 5
# The estimator's periodic update offset, in plant steps (hb_drake MocapEstimator).
FRAME_PHASE_STEPS = 0.3618


class TrackedShuttleBatch(ShuttleBatch):
    """A :class:`ShuttleBatch` that records every world's position after each physics step
    of the current policy step (``trace_p_m`` (N, decimation, 3), m, C)."""

    @classmethod
    def wrap(cls, batch: ShuttleBatch, decimation: int) -> TrackedShuttleBatch:
        """Take over ``batch``'s state (the worlds' shuttles) and start recording."""
        obj = cls.__new__(cls)
        obj.__dict__.update(batch.__dict__)
        obj.trace_p_m = np.repeat(batch.p_m[:, None, :], decimation, axis=1)
        obj._trace_step = 0
        return obj

    def begin_policy_step(self) -> None:
        super().begin_policy_step()
        self._trace_step = 0

    def physics_step(self, racket, i: int, t_s: np.ndarray, dt_s: float) -> None:
        super().physics_step(racket, i, t_s, dt_s)
        self.trace_p_m[:, i] = self.p_m
        self._trace_step = i + 1


class MocapView:
    """Per-world mocap frames and the 5-entry shuttle history of the planner observation.

    Args:
        num_worlds: N.
        rate_hz, noise_std_m, dropout_probability: the ``mocap`` config's values.
        physics_dt_s: plant step h; decimation: physics steps per policy step.
        base_marker_baseline_m: heading noise = noise_std / baseline (rad).
    """

    def __init__(self, num_worlds: int, *, rate_hz: float, noise_std_m: float,
                 dropout_probability: float, physics_dt_s: float, decimation: int,
                 base_marker_baseline_m: float = 0.2):  # fmt: skip
        n = num_worlds
        self.period_steps = 1.0 / (rate_hz * physics_dt_s)  # plant steps per frame
        self.sigma_m = float(noise_std_m)
        self.sigma_yaw = self.sigma_m / base_marker_baseline_m
        self.p_drop = float(dropout_probability)
        self.decimation = int(decimation)
        self.history_C_m = np.zeros((n, HISTORY_LENGTH, 3))
        self.filled = np.zeros(n, dtype=bool)
        self.frames = np.zeros(n, dtype=np.int64)  # frames taken since reset
        self.base_C_m = np.zeros((n, 3))
        self.base_yaw_rad = np.zeros(n)

    def reset(self, ids: np.ndarray) -> None:
        self.history_C_m[ids] = 0.0
        self.filled[ids] = False
        self.frames[ids] = 0

    def frame_steps(self, j: np.ndarray) -> np.ndarray:
        """Physics step (since reset) whose resulting state frame j reads."""
        return np.ceil(j * self.period_steps + FRAME_PHASE_STEPS - 1e-9).astype(np.int64)

    @property
    def max_frames_per_step(self) -> int:
        return int(np.ceil(self.decimation / self.period_steps)) + 1

    def update(self, steps_before: np.ndarray, shuttle_trace_C_m: np.ndarray,
               base_trace_C_m: np.ndarray, yaw_trace_rad: np.ndarray, rngs) -> None:
        """Take the frames that fall in the last policy step.

        Args:
            steps_before: (N,) physics steps since reset at the policy step's start.
            shuttle_trace_C_m: (N, decimation, 3) true shuttle position after each physics step.
            base_trace_C_m: (N, decimation, 3) pelvis position after each physics step.
            yaw_trace_rad: (N, decimation) pelvis yaw after each physics step.
            rngs: per-world generators; each world draws a fixed block per policy step
                (F dropout uniforms, then F x 7 normals, F = :attr:`max_frames_per_step`), so
                the draws do not depend on how many frames fell in the step.
        """
        n, d, F = steps_before.shape[0], self.decimation, self.max_frames_per_step
        u = np.empty((n, F))
        z = np.empty((n, F, 7))
        for i, g in enumerate(rngs):
            u[i] = g.random(F)
            z[i] = g.standard_normal((F, 7))
        rows = np.arange(n)
        for f in range(F):
            step = self.frame_steps(self.frames)
            take = step <= steps_before + d
            if not take.any():
                break
            k = np.clip(step - steps_before - 1, 0, d - 1)
            ids = rows[take]
            kk = k[take]
            self.base_C_m[ids] = base_trace_C_m[ids, kk] + self.sigma_m * z[ids, f, 3:6]
            self.base_yaw_rad[ids] = yaw_trace_rad[ids, kk] + self.sigma_yaw * z[ids, f, 6]
            meas = shuttle_trace_C_m[ids, kk] + self.sigma_m * z[ids, f, 0:3]
            dropped = u[ids, f] < self.p_drop
            h = self.history_C_m
            first = ~self.filled[ids]
            start = ids[first & ~dropped]
            h[start] = meas[first & ~dropped][:, None, :]
            self.filled[start] = True
            push = ids[~first]
            if push.size:
                coast = 2.0 * h[push, -1] - h[push, -2]
                entry = np.where(dropped[~first, None], coast, meas[~first])
                h[push, :-1] = h[push, 1:]
                h[push, -1] = entry
            self.frames[ids] += 1
