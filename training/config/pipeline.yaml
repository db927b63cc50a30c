# python -m training.pipeline --preset NAME: each preset's overrides of the stage configs
# (stage1.yaml, stage2.yaml, stage3.yaml; only the keys that change) and of the collection.
cpu-smoke:
  # Every stage's plumbing on a 2-core CPU in minutes: small networks, few worlds, short runs.
  device: cpu
  # The first serve soon after reset: a few-iteration Stage 1 low level falls within ~1 s, so
  # with the default 1.5-2.0 s delay no serve would reach the robot and the contact rewards'
  # path would go unexercised.
  env: {first_serve_delay_range_s: [0.1, 0.3]}
  stage1:
    task: {clips: [forehand_clear]}
    networks: {policy_hidden_dims: [128, 128], critic_hidden_dims: [128, 128],
               encoder_hidden_dims: [64, 64], init_noise_std: 0.5}
    ppo: {num_steps_per_env: 24, num_learning_epochs: 4, num_mini_batches: 2}
    training: {num_envs: 16, iterations: 20, save_interval: 10, env_threads: 2}
  stage2:
    networks: {planner_hidden_dims: [64, 64], critic_hidden_dims: [128, 128]}
    ppo: {num_steps_per_env: 24, num_learning_epochs: 4, num_mini_batches: 2}
    training: {num_envs: 16, iterations: 20, save_interval: 10, env_threads: 2}
  collect: {pairs: 20000, chunk_pairs: 5000, num_envs: 32}
  stage3:
    # The discriminator at 1e-3, not 1e-4: in 20-40 iterations at 1e-4 it does not separate
    # the planner's samples (planner-class accuracy 0.2 after 30 iterations on the robot env,
    # measured; tests/training/test_stage3_learning.py), so r_style would follow its drift.
    style: {hidden_dims: [64, 64], batch_size: 256, buffer_size: 20000, learning_rate: 0.001}
    # the AMP baseline at this scale (--method amp --config configs/all.yaml), the same reason
    amp: {hidden_dims: [64, 64], batch_size: 256, buffer_size: 20000, learning_rate: 0.001}
    training: {num_envs: 16, iterations: 20, save_interval: 10, env_threads: 2}
paper:
  # The full budget: the stage configs' own world and iteration counts (4096 worlds), the
  # reference design's ~10M latent pairs. For a GPU: --device cuda (warp physics); the
  # training steps run under torchrun as training.train does (see training/pipeline.py).
  device: cuda
  stage1: {}
  stage2: {}
  collect: {}
  stage3: {}
