# Default configuration of the batched MuJoCo training worlds (training/env). A user --config file
# changes it in its ``training: {env: ...}`` section (only the keys it changes). Rates, serves,
# the fall height and the hit window come from hb_drake/config/default.yaml.
episode_length_s: 10.0            # every stage's episode (an episode also ends where its clip ends)
serves_enabled: true              # serves every serve.interval_range_s (1.5-2.0 s by default)
first_serve_delay_range_s: [1.5, 2.0]   # reset -> first serve (robot settles first)
# Every serve_draw_period_s all serves due before the next draw are drawn in one batched launch
# solve (hb_drake.physics.serves.sample_serves), aimed at the pelvis position at the draw:
# the aim is at most this stale. 0 = draw each serve in the policy step of its launch.
# A batched solve's cost is mostly fixed per call (its flight loops), so fewer, larger draws
# would be cheaper; but a world reset between draws whose first serve is due before the next
# draw is drawn alone in its launch step, and with longer periods those single draws dominate
# (measured at 64 worlds, StandTask, serves staggered: 0.25 s fastest of 0.25 / 0.5 / 1.0).
serve_draw_period_s: 0.25
# Bodies whose pose/velocity are sensed every physics step (policy-rate accessors, the racket's
# swept contact, and the Stage 1 tracking rewards, which track each of them in this order).
tracked_bodies: [pelvis, torso_link, left_hip_roll_link, right_hip_roll_link,
                 left_knee_link, right_knee_link, left_ankle_roll_link, right_ankle_roll_link,
                 left_shoulder_roll_link, right_shoulder_roll_link, left_elbow_link,
                 right_elbow_link, left_wrist_yaw_link, right_wrist_yaw_link, racket]
foot_bodies: [left_ankle_roll_link, right_ankle_roll_link]
reset_joint_noise_rad: 0.0        # U[-a, a] added to the home joint angles at reset
randomization:
  enabled: true
  friction_scale_range: [0.8, 1.2]    # all geoms, one factor per world and episode
  kp_scale_range: [0.9, 1.1]          # per joint, per world and episode
  kd_scale_range: [0.9, 1.1]
  mass_scale_range: [0.95, 1.05]      # per body (mass and inertia together)
