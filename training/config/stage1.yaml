# Stage 1: skill encoder + low-level policy, trained jointly with rsl-rl-lib PPO.
# A user --config file changes it in its ``training: {stage1: ...}`` section (name only what you
# change). The episode length and the tracked bodies are the env's (training/env/env.yaml); the
# fall height (robot.fall_pelvis_height_m) and the hit window (skill.hit_window_half_ticks) are
# hb_drake/config/default.yaml's.
seed: 1

task:
  dataset_dir: ""            # "" = training/data/reference_strokes (the committed dataset)
  clips: []                  # clip names (file stems); empty = every clip in the dataset
  random_start_phase: true
  reference_lookahead_ticks: [1, 2, 5, 10, 25]   # upcoming reference frames the encoder sees
  anchor_body: pelvis
  action_scale_factor: 0.25  # mjlab convention: scale_j = 0.25 * effort_j / kp_j ...
  action_scale_min_rad: 0.25 # ... but at least this: the 5 N m wrists would get 0.075 rad
  # Action 0 commands this pose. The strokes hold the racket with the right wrist flexed
  # (pitch -1.34 rad on average, home 0): from the home posture that is ~18 units of action.
  action_offset_pose: clip_mean
  target_scale: 1.0          # augmentation range (1.0 = the reference design's ranges)
  time_to_hit_horizon_s: 2.0
  obs_noise:                 # std on the actor's robot context (mjlab-like magnitudes)
    base_lin_vel_B: 0.1
    base_ang_vel_B: 0.1
    projected_gravity_B: 0.025
    joint_pos_rel: 0.01
    joint_vel: 0.5
  terminations:
    max_anchor_height_error_m: 0.25
    max_body_pos_error_m: 0.5
    max_tilt_rad: 1.0

rewards:
  tracking:                  # sigma in the error's units (m^2, rad^2, (m/s)^2, (rad/s)^2)
    root_pos:     {weight: 0.5, sigma: 0.09}
    root_ori:     {weight: 0.5, sigma: 0.16}
    root_lin_vel: {weight: 0.5, sigma: 1.0}
    joint_pos:    {weight: 1.0, sigma: 0.1}
    body_pos:     {weight: 1.0, sigma: 0.09}
    body_ori:     {weight: 1.0, sigma: 0.16}
    body_lin_vel: {weight: 1.0, sigma: 1.0}
    body_ang_vel: {weight: 1.0, sigma: 9.87}
  target:
    racket_pos:   {weight: 3.0, sigma: 0.01}   # 10 cm -> 1/e
    racket_vel:   {weight: 1.5, sigma: 1.0}    # 1 m/s -> 1/e
    racket_face:  {weight: 1.0, sigma: 0.27}   # 30 deg -> 1/e
  regularization:
    scale: 1.0
    action_rate: 0.02
    joint_limits: 10.0
    self_collision: 10.0
    rapid_stepping: 10.0
    joint_limit_soft_fraction: 0.95
    min_air_time_s: 0.15
    self_collision_pairs:
      - "racket|torso_link|0.12"
      - "racket|pelvis|0.12"
      - "right_wrist_yaw_link|torso_link|0.10"
      - "left_wrist_yaw_link|torso_link|0.10"
      - "left_ankle_roll_link|right_ankle_roll_link|0.12"
      - "left_knee_link|right_knee_link|0.10"

networks:
  latent_dim: 8
  encoder_hidden_dims: [256, 128]      # 3 linear layers -> tanh -> z
  policy_hidden_dims: [512, 256, 128]
  critic_hidden_dims: [512, 256, 128]
  activation: elu
  init_noise_std: 1.0
  obs_normalization: true

ppo:
  num_steps_per_env: 24
  num_learning_epochs: 5
  num_mini_batches: 4
  learning_rate: 0.001
  schedule: adaptive
  desired_kl: 0.01
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.005
  value_loss_coef: 1.0
  max_grad_norm: 1.0

training:
  num_envs: 4096
  iterations: 30000
  save_interval: 50
  env_threads: 0
