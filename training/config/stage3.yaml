# Stage 3: PPO continues from a Stage 2 run with the latent-style reward r_style = -log(1 - D)
# of a discriminator D(z, s~) trained on Stage 1 (z, s~) pairs. The task, reward, networks and
# PPO settings are the Stage 2 run's own (its config.yaml); this file holds what Stage 3 adds.
seed: 3

style:
  weight: 0.5                # w_style: r_total = r_task + w_style r_style (normalized, below)
  # r_style enters as (r_style - mean) / std over each rollout: the critic need not absorb the
  # style reward's offset (a return of ~w_style r_style / (1 - gamma)) before its differences
  # show, a falling r_style (the discriminator catching up) is no per-step penalty that pays
  # for ending episodes, and w_style weighs one standard deviation of r_style against the task
  # reward whatever the discriminator's scale (measured on the robot env at 16 worlds: raw,
  # the planner's latent did not move toward the positives' in 40 iterations;
  # tests/training/test_stage3_learning.py)
  reward_normalization: true
  positive_label: 0.9        # the reference design's smoothed label for Stage 1 pairs
  gradient_penalty: 1.0      # coefficient of E_pos[|grad_x f(x)|^2]
  max_reward: 10.0           # r_style clamp (D -> 1 would make -log(1 - D) infinite)
  hidden_dims: [256, 256]
  activation: elu
  learning_rate: 0.0001
  batch_size: 1024
  updates_per_iteration: 5
  buffer_size: 200000        # planner samples the discriminator draws its negatives from

collect:
  pairs: 10000000            # the reference design used ~10M (z, s~) pairs
  chunk_pairs: 200000        # one resumable chunk file per this many pairs
  num_envs: 256
  policy: mean               # mean: the deterministic skill policy; sample: PPO's Gaussian

# AMP baseline (--method amp): the discriminator on (s_t, s_t+1) against the reference clips.
amp:
  weight: 0.5
  reward_normalization: true # as style's
  gradient_penalty: 5.0      # = w_gp / 2 with w_gp = 10 (Peng et al. 2021, Eq. 8 and Table 4)
  hidden_dims: [1024, 512]   # Peng et al. 2021 Table 4
  activation: relu
  learning_rate: 0.0001
  batch_size: 1024
  updates_per_iteration: 5
  buffer_size: 200000

training:
  num_envs: 4096
  iterations: 10000
  save_interval: 50
  env_threads: 0
