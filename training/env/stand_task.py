"""StandTask: stay upright near the home posture (for smoke tests and env benchmarks).

Actions are offsets from the home posture, scaled by ``action_scale_rad``. Observations:
policy = [projected gravity (3), pelvis angular velocity in the pelvis frame (3), joint
positions - home (29), joint velocities * 0.1 (29), previous action (29)] with per-world
Gaussian noise; critic = the same without noise plus pelvis height (1) and pelvis linear
velocity in the pelvis frame (3).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from training.rewards.rotations import gravity_in_frame, quat_rotate_inverse


class StandTask:
    """Stand still in the home posture.

    Args:
        num_worlds: N.
        action_scale_rad: joint offset per unit action.
        obs_noise_std: std of the noise on the policy observation.
        min_pelvis_height_m: terminate below this pelvis height (default: the fall height,
            the worlds' ``robot.fall_pelvis_height_m``).
        weights: reward weights (upright, height, posture, action_rate).
    """

    def __init__(self, num_worlds: int, action_scale_rad: float = 0.25,
                 obs_noise_std: float = 0.01, min_pelvis_height_m: float | None = None,
                 weights: dict[str, float] | None = None):  # fmt: skip
        self.num_actions = 29
        self.action_scale_rad = action_scale_rad
        self.obs_noise_std = obs_noise_std
        self.min_pelvis_height_m = min_pelvis_height_m
        self.weights = {"upright": 1.0, "height": 1.0, "posture": 0.5, "action_rate": -0.01}
        self.weights.update(weights or {})
        from hb_drake.models import robot_table

        table = robot_table()
        self._home, self._lower, self._upper = (table.home_q_rad(), table.joint_lower_rad(),
                                                table.joint_upper_rad())  # fmt: skip
        self.actions = np.zeros((num_worlds, self.num_actions))
        self.prev_actions = np.zeros((num_worlds, self.num_actions))

    def action_to_targets(self, actions: np.ndarray) -> np.ndarray:
        self.prev_actions[:] = self.actions
        self.actions[:] = actions
        return self._home_targets(actions)

    def _home_targets(self, actions: np.ndarray) -> np.ndarray:
        q = self._home + self.action_scale_rad * actions
        return np.clip(q, self._lower, self._upper)

    def _proprio(self, w) -> np.ndarray:
        q = w.root_quat_wxyz
        return np.concatenate([
            gravity_in_frame(q), quat_rotate_inverse(q, w.root_angvel_radps),
            w.joint_pos_rad - w.home_q_rad, 0.1 * w.joint_vel_radps, self.actions,
        ], axis=1)  # fmt: skip

    def observations(self, w) -> dict[str, np.ndarray]:
        clean = self._proprio(w)
        policy = clean + w.noise((clean.shape[1],), self.obs_noise_std)
        extra = np.concatenate([w.root_pos_m[:, 2:3],
                                quat_rotate_inverse(w.root_quat_wxyz, w.root_linvel_mps)], 1)
        return {"policy": policy, "critic": np.concatenate([clean, extra], axis=1)}

    def rewards(self, w) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        g = gravity_in_frame(w.root_quat_wxyz)
        raw = {
            "upright": np.exp(-np.sum(g[:, :2] ** 2, axis=1) / 0.05),
            "height": np.exp(-((w.root_pos_m[:, 2] - w.env_model.home_pelvis_height_m) ** 2)
                             / 0.005),  # fmt: skip
            "posture": np.exp(-np.sum((w.joint_pos_rad - w.home_q_rad) ** 2, axis=1) / 0.5),
            "action_rate": np.sum((self.actions - self.prev_actions) ** 2, axis=1),
        }
        terms = {k: self.weights[k] * v for k, v in raw.items()}
        return sum(terms.values()), terms

    def terminations(self, w) -> tuple[np.ndarray, np.ndarray]:
        g = gravity_in_frame(w.root_quat_wxyz)
        z_min = (w.cfg.robot.fall_pelvis_height_m if self.min_pelvis_height_m is None
                 else self.min_pelvis_height_m)  # fmt: skip
        fallen = (w.root_pos_m[:, 2] < z_min) | (g[:, 2] > -0.5)
        return fallen, np.zeros(w.num_worlds, dtype=bool)

    def reset(self, w, ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        w.reset(ids)
        self.actions[ids] = 0.0
        self.prev_actions[ids] = 0.0
