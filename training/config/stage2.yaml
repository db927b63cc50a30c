# Stage 2: the planner (PPO: planner observation + robot state -> z in [-1, 1]^8) over the
# frozen Stage 1 low-level policy. A user --config file changes it in its training: {stage2: ...}
# section. The episode length and serves are the env's (env.yaml), the fall height the runtime's
# (robot.fall_pelvis_height_m in hb_drake/config/default.yaml).
seed: 2

task:
  low_level: ""              # Stage 1 run dir / model_*.pt / export dir with low_level.npz
  # The planner sees the runtime's mocap view (hb_drake default.yaml "mocap": rate, 1 mm noise,
  # dropouts). Negative = the runtime's value; a value in [0, 0.9] overrides it for training
  # (the runtime default is 0: training sees some lost frames so the planner tolerates them).
  mocap_dropout_probability: 0.02
  base_marker_baseline_m: 0.2            # heading noise = noise_std / baseline (the estimator's)
  obs_noise:                             # std on the planner's robot state (as Stage 1)
    base_lin_vel_B: 0.1
    base_ang_vel_B: 0.1
    projected_gravity_B: 0.025
    joint_pos_rel: 0.01
    joint_vel: 0.5
  terminations:
    max_tilt_rad: 1.0          # pelvis tilt from upright (a fall; the height is the runtime's)
  opponent_target_C_m: [3.35, 0.0, 0.0]  # where returns are aimed: the opponent's court centre
  return_elevation_rad: 0.5              # the feasible hitting direction rises at this angle

rewards:
  pre_contact:
    lateral_alignment: {weight: 0.5, sigma: 0.25}   # exp(-(dy)^2 / sigma), m^2
    lateral_offset_m: 0.0                            # base y - shuttle y the base should hold
    racket_distance: {weight: 1.0, sigma: 0.25}      # exp(-d^2 / sigma), m^2
    racket_direction: {weight: 0.5, sigma: 1.0}      # cos(v_racket, hit dir) within 1 m
    direction_radius_m: 1.0
  impact:
    racket_speed: {weight: 5.0, sigma: 6.0}          # min(|v_racket| / sigma, 1) at contact, m/s
    face_alignment: {weight: 5.0, sigma: 1.0}        # max(cos(n_face, return dir), 0)
  post_contact:
    toward_opponent: {weight: 5.0, sigma: 8.0}       # min(max(v_exit_x, 0) / sigma, 1), m/s
    clears_net: {weight: 10.0, sigma: 1.0}           # returned over the net
    lands_in: {weight: 20.0, sigma: 1.0}             # lands in the opponent's singles region
  jump:
    elevated_contact: {weight: 2.0, sigma: 0.3}      # min(max(z_hit - z_ref, 0) / sigma, 1), m
    contact_height_ref_m: 1.6
    upward_motion: {weight: 0.5, sigma: 1.0}         # min(max(vz_base, 0) / sigma, 1) before a high hit
    aerial_strike: {weight: 2.0, sigma: 1.0}         # both feet off the floor at a high contact
    needless_jump: {weight: 1.0, sigma: 1.0}         # penalty: both feet up with no high shuttle
  regularization:
    upright: 1.0               # |g_xy|^2 of the pelvis
    base_height: 2.0           # (z - nominal)^2, m^2
    base_height_nominal_m: 0.78
    prolonged_contact: 2.0     # every racket contact after the first of a serve
    action_rate: 0.05          # on z
    joint_limits: 5.0
    self_collision: 10.0
    rapid_stepping: 5.0
    joint_limit_soft_fraction: 0.95
    min_air_time_s: 0.15
    self_collision_pairs:
      - "racket|torso_link|0.12"
      - "racket|pelvis|0.12"
      - "left_ankle_roll_link|right_ankle_roll_link|0.12"
  alive: 0.5                   # per step while standing

networks:
  planner_hidden_dims: [256, 128, 64]
  critic_hidden_dims: [512, 256, 128]
  activation: elu
  init_noise_std: 0.5
  obs_normalization: true

ppo:
  num_steps_per_env: 24
  num_learning_epochs: 5
  num_mini_batches: 4
  learning_rate: 0.0003
  schedule: adaptive
  desired_kl: 0.01
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.002
  value_loss_coef: 1.0
  max_grad_norm: 1.0

training:
  num_envs: 4096
  iterations: 20000
  save_interval: 50
  env_threads: 0
