"""Evaluating a Stage 1 actor: deterministic rollouts on a fixed, seeded set of episodes.

The figure of merit is the tracking reward r_track (the weighted sum of the tracking terms,
``Stage1Task.last_raw["r_track"]``, ungated by hit windows) summed over a fixed horizon and
averaged over worlds, where a world that terminated (fell or left the reference) earns 0 for the
rest of the horizon. Falling therefore costs what it should, and the same seed gives the same
episodes for every policy compared.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch


@dataclass(frozen=True)
class TrackingEvaluation:
    """Result of :func:`evaluate_tracking`.

    Attributes:
        mean_track_return: mean over worlds of sum_t r_track (0 after termination).
        mean_track_per_step: mean_track_return / horizon.
        survived_fraction: share of worlds that did not terminate within the horizon.
        horizon: policy steps evaluated.
    """

    mean_track_return: float
    mean_track_per_step: float
    survived_fraction: float
    horizon: int


@torch.no_grad()
def evaluate_tracking(actor, env, horizon: int) -> TrackingEvaluation:
    """Run ``actor`` deterministically (its mean action) for ``horizon`` steps of ``env``.

    ``env`` is a fresh Stage 1 ``TaskVecEnv`` (its seed fixes the episodes). Worlds that end
    (terminate or time out) are reset by the env; only the first episode of each world counts.
    """
    was_training = actor.training
    actor.eval()
    obs = env.get_observations()
    alive = np.ones(env.num_envs, dtype=bool)
    failed = np.zeros(env.num_envs, dtype=bool)
    total = np.zeros(env.num_envs)
    try:
        for _ in range(horizon):
            obs, _, dones, extras = env.step(actor(obs))
            total += np.where(alive, env.task.last_raw["r_track"], 0.0)
            d = dones.cpu().numpy()
            timeout = extras["time_outs"].cpu().numpy()
            failed |= alive & d & ~timeout  # a fall ends the world's credit
            alive &= ~d  # a time-out ends its first episode too (not a failure)
            if not alive.any():
                break
    finally:
        actor.train(was_training)
    return TrackingEvaluation(mean_track_return=float(total.mean()),
                              mean_track_per_step=float(total.mean() / horizon),
                              survived_fraction=float(np.mean(~failed)), horizon=horizon)
