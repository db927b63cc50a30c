# hb_drake default configuration. A user file passed with --config is merged over this one and
# only needs the keys it changes. Units are in the key names; frames: court frame C (origin on the
# floor under the net centre, +x toward the opponent, z up; the robot plays from x < 0).
seed: 0

sim:
  physics_rate_hz: 1000.0   # 1 kHz physics (reference design)
  policy_rate_hz: 50.0      # 50 Hz policies -> decimation 20

court:
  net_height_m: 1.524       # BWF Law 1, at the centre (the reference sim used 1.2)
  net_depth_m: 0.76         # BWF: 760 mm deep
  net_thickness_m: 0.02
  net_half_width_m: 3.05    # posts on the doubles sidelines (6.10 m / 2)
  singles_length_m: 6.7     # landing region 6.7 m x 5.18 m (reference design, BWF singles)
  singles_width_m: 5.18

shuttle:
  mass_kg: 0.005            # BWF 4.75-5.50 g
  contact_radius_m: 0.014   # the cork (25-28 mm diameter) is what meets the strings
  drag_k_range_per_m: [0.15, 0.30]   # k = rho S C_D / (2 M) ~ 0.2 1/m (Cohen et al. 2015)

serve:
  interval_range_s: [1.5, 2.0]
  launch_x_range_m: [3.0, 5.0]
  launch_y_range_m: [-1.0, 1.0]
  launch_z_range_m: [1.0, 2.0]
  flight_time_range_s: [0.9, 1.3]
  target_y_offset_range_m: [-0.5, 0.5]
  target_z_range_m: [1.0, 1.8]
  jump_probability: 0.2      # high balls that need a jump; reference SR-J ~ 20%
  jump_target_z_range_m: [2.1, 2.3]   # above the feet-planted racket reach at the target plane (shared IK, 2026-12-14: 2.05 m at y = 0, 1.99 m at |y| = 0.5)
  # The robot's hit plane x = x_base + offset: serve targets lie on it, and the MocapEstimator
  # predicts the shuttle's crossing of it (where the model-based striker hits).
  target_plane_offset_m: 0.35

mocap:
  rate_hz: 120.0
  noise_std_m: 0.001
  dropout_probability: 0.0
  fit_window_samples: 60          # 0.5 s at 120 Hz: drag-model fit of (p, v, k)
  fit_every_frames: 2             # refit at 60 Hz, flown in between (crossing error unchanged)
  prediction_horizon_s: 2.5
  noise_stream: 0                 # evaluator only: 1, 2, ... replay the same serves with other noise

robot:
  base_xy_m: [-2.5, 0.0]
  base_yaw_rad: 0.0
  fall_pelvis_height_m: 0.45   # pelvis below this = a fall (standing 0.78 m): referee, training terminations

# The Stage 1 skill's hit window W = [t* - n, t* + n] policy ticks: where the target reward
# applies in training and what the contact-window verification measures serves against.
skill:
  hit_window_half_ticks: 2

# Model-based striker (the no-checkpoint default). Stance gains: the table's 10 Hz PD leaves the
# ankles below the gravity stiffness m g h (~230 N·m/rad) and a PD-only stance falls in ~1.5 s;
# 100x kp (10x kd, same damping ratio vs the rotor inertia) stands (hb_drake/control/stance_gains.py).
striker:
  leg_kp_scale: 100.0
  leg_kd_scale: 10.0
  waist_kp_scale: 100.0
  waist_kd_scale: 10.0
  arm_kp_scale: 20.0
  arm_kd_scale: 5.0
  planning_rate_hz: 50.0
  swing_duration_s: 0.60
  follow_through_s: 0.80
  recover_s: 1.50
  prepare_min_s: 0.30
  timing_lead_s: 0.0
  # Jump returns re-aimed in flight over the last 0.12 s before the hit, held through the
  # landing (hb_drake/control/aerial_aim.py): 5 x 100 serves per net, SR 0.698 / 0.630 ->
  # 0.740 / 0.666, SR-J 0.064 / 0.058 -> 0.120 / 0.122, 0 falls (docs/benchmarks.md).
  aerial_aim_window_s: 0.12
  aerial_aim_max_miss_m: 0.2
  aerial_aim_from_estimate: false
  aerial_aim_fade_out_s: 0.4
  return_target_xy_m: [1.5, 0.0]
  return_flight_time_s: 1.0
  net_clearance_m: 0.3              # rally, 40 serves, net 1.2 m: 7 -> 4 returns into the net
  net_accept_margin_m: 0.15         # the posture's own stroke (string-bed model) over the net top
  max_racket_speed_mps: 5.0       # with the feedforward (3.5 before); bench: 0 falls / 60 serves
  ik_position_tol_m: 0.01
  ik_max_iterations: 200
  ik_optimality_tol: 1.0e-4       # SNOPT's default 1e-6 polishes the posture cost: 2x the time
  ik_normal_tol_deg: 10.0
  ik_posture_weight: 1.0
  ik_waist_weight_scale: 20.0
  ik_waist_yaw_travel_rad: 2.4    # ready 1.17 rad: hits from -1.23 to the +2.6 limit
  replan_position_m: 0.03
  replan_time_s: 0.01
  commit_before_hit_s: 0.12
  replan_min_interval_s: 0.1
  replan_hit_window_s: 0.06       # 0 = every replan searches the whole flight again
  # A replan that finds no swing keeps the swing under way. With the swing started from the
  # command where the ready posture is too far to reach first (control/stroke_path.py), 5 x 100
  # serves per net: not swung at 68 / 57 -> 11 / 12, SR 0.762 / 0.742 -> 0.830 / 0.772, 0 falls
  # (docs/benchmarks.md, Swings kept through their replans).
  replan_keeps_swing: true
  hit_height_range_m: [0.7, 1.9]
  max_ik_error_m: 0.08
  max_prep_speed_radps: 10.0
  # In the strokes named (none / backhand / both): a joint whose swing would wind up past its
  # limit keeps only the hit velocity it reaches inside it, the other joints giving the racket
  # the rest (hb_drake/control/stroke_planner.py). Evaluator, 2026-12-25: backhand SR 0.740 /
  # 0.702 -> 0.762 / 0.742 (paper / bwf, seeds 0-4), paper seeds 5-9 0.716 -> 0.716, 0 falls in
  # 1,500 serves; both: 0.756 / 0.736, 0.702 and 2 falls (docs/benchmarks.md, Swings inside the
  # joint limits).
  hit_velocity_in_limits: backhand
  max_normal_error_deg: 60.0
  max_swing_zmp_out_m: 0.15       # fixed-base ZMP past the soles (control/swing_balance.py); both
                                  # falls in 1,000 serves with jumps followed swings of 0.52-0.53 m
  backhand_y_offset_m: 0.10
  command_rate_hz: 200.0         # joint targets + ankle balance; held between updates
  balance_gain: 0.2
  balance_max_rad: 0.2
  ready_racket_offset_m: [0.35, -0.35, 1.15]  # ready waist yaw 1.14 rad ([0.30,-0.30,1.10]: 1.78)
  ready_transition_s: 1.0
  nominal_incoming_C_mps: [-5.0, 0.0, -2.0]
  feedforward: true               # inverse-dynamics torques on the waist and arms
  return_target_mode: fixed       # fixed: return_target_xy_m; per_serve: drawn per serve
  return_target_x_range_m: [1.0, 5.5]   # per_serve: inside the singles region, 0.5 m margins
  return_target_y_range_m: [-2.0, 2.0]
  hit_search_s: [-0.1, 0.3]       # hit times along the predicted flight, from the crossing
  hit_search_step_s: 0.05         # rally, 40 serves, net 1.2 m: SR 0.60 -> 0.70, 0 falls
  racket_speed_gain: 1.05          # commanded / planned racket speed (the PD arm lags the swing)
  plan_with_estimated_drag: true   # return planned with the estimator's fitted k (else nominal)
  aim_iterations: 2                # re-aim by the predicted landing miss of the IK's face normal
  aim_tolerance_m: 0.1
  hit_choose_by_aim: true           # 5 x 100 serves, paper net: SR 0.70 -> 0.74, landing err 0.54 -> 0.40 m
  return_flight_time_alt_s: [1.3, 0.8]   # higher / flatter returns when 1.0 s still misses

# The rally runner (python -m hb_drake.diagrams.rally). The time series of rally_log.npz are
# sampled at log_rate_hz (50 Hz = the policy rate; 1000 = every physics step, ~20x the size).
rally:
  log_rate_hz: 50.0
  # After the last launch: incoming flight (<= 1.3 s by serve.flight_time_range_s) + the
  # striker's 1.3 s return arc, so the last serve is judged rather than left pending.
  tail_s: 3.0
  # 5 ms: the hit is latched with its own time and net crossings are interpolated, so outcomes
  # match judging every 1 ms step (same seed, same outcomes) at a fraction of the cost.
  referee_period_s: 0.005
  impact_check_period_s: 0.005   # RacketImpact predicts 5 steps per update
  render_replay: true
  replay_fps: 10.0
  replay_max_frames: 240

# Analytic verification (python -m hb_drake.diagrams.verification). Grid in the robot frame B
# (origin on the floor under the pelvis, +x forward = toward the net). 0.25 m (8 x 11 x 11 points,
# two modes) keeps the first map to a few minutes on 2 cores; re-runs hit the cache.
verification:
  grid_x_range_m: [-0.5, 1.2]
  grid_y_range_m: [-1.2, 1.2]
  grid_z_range_m: [0.3, 2.6]
  grid_step_m: 0.25
  face_normal_B: [1.0, 0.0, 0.0]    # hit toward the opponent
  normal_tol_deg: 30.0
  face: either                      # forehand (+z_R) or backhand (-z_R)
  position_tol_m: 0.01
  body_clearance_m: 0.03            # racket centre >= 3 cm outside torso/legs/left arm
  com_margin_m: 0.01
  ik_optimality_tol: 1.0e-3
  ik_max_iterations: 200
  workers: 2
  jump_crouch_knee_rad: 1.4         # push-off from a deep crouch ...
  jump_takeoff_knee_rad: 0.15       # ... to nearly straight legs
  jump_foot_free_xy_m: 0.05
  num_serves: 300
  flight_dt_s: 0.001
  mocap_latency_s: 0.005            # typical optical mocap pipeline latency (~5 ms)
  sensitivity_target_scales: [0.5, 1.0, 2.0]

# Whole-body balance (hb_drake/systems/balance_controller.py): a QP on the centroidal dynamics
# per tick gives the stance's torques, fed into the plant's actuation input (added to the PD).
# On by default for the model-based player, with the stance at the robot table's own gains (1x):
# the lowest of 100x / 10x / 1x that kept 0 falls (seed 0, 30 serves each; the configs in
# benchmarks/configs/balance_stance_*.yaml); balance_off.yaml restores the striker's 100x
# stance with its ankle loop.
balance:
  enabled: true
  rate_hz: 100.0
  mu: 0.6                 # the floor's friction is 0.8 (robot table)
  f_min_N: 1.0
  kp_com_per_s2: 30.0
  kd_com_per_s: 10.0
  k_ang_per_s: 5.0
  kp_rot_per_s2: 60.0
  kd_rot_per_s: 12.0
  inertia_kgm2: 2.0
  w_ang: 1.0
  w_post: 0.0
  tracking_hz: 8.0
  planted_height_m: 0.01
  # Stance PD gains while balancing (x the robot table's; kd by the square root of kp's factor)
  leg_kp_scale: 1.0
  leg_kd_scale: 1.0
  waist_kp_scale: 1.0
  waist_kd_scale: 1.0
  arm_kp_scale: 1.0
  arm_kd_scale: 1.0

# Legwork for the model-based player (hb_drake/systems/legwork.py), on top of the balance
# controller. Jumps on: the striker returns high serves from the air at the apex of a jump
# (docs/whole-body-striker.md, Jumps; the evaluator's figures with and without jumps are in
# docs/benchmarks.md). Footwork off: a 5 cm side step lands within 6 mm on the bench in 0.9 s,
# and in 1,500 evaluator serves it stepped for 195 without a fall but won no returns (and on
# BWF height the mean landing error went 0.466 -> 0.501 m). The jump gate on: no jump from a
# stance a landing left off home (in 100-serve rallies the falls came in such jumps' landings); the
# stance return off: stepping back between serves made the striker sit out serves and fell
# more (docs/whole-body-striker.md, Back to the ready stance).
legwork:
  jump_enabled: true
  footwork_enabled: false
  lean_enabled: false
  stance_return_enabled: false
  jump_gate_enabled: true
  planted_height_m: 0.025   # above the balance QP's 0.01: a landing foot counts as down sooner
  drive_rate_hz: 200.0
  # The jump (hb_drake/control/jump.py JumpParams): pushed and landed by the balance QP with
  # these angular gains; a 0.2 m planned rise from a 0.16 m crouch, taking off 3 cm below the
  # standing height (the CoM rises 0.10-0.16 m on the legwork bench), the feet held at their
  # landing poses in W in flight.
  jump:
    band_m: [1.95, 2.3]
    standing_reach_m: 2.0
    min_rise_m: 0.2
    max_rise_m: 0.2
    crouch_m: 0.16
    crouch_s: 0.4
    crouch_lean_rad: 0.0
    retract_s: 0.15
    land_crouch_m: 0.0
    land_feet_forward_m: 0.0
    extension_m: -0.03
    land_reactive: true
    land_follow_gain: 0.0
    land_capture_gain: 0.0
    land_knee_min_rad: 0.25
    absorb_m: 0.12
    absorb_s: 0.3
    recover_s: 0.6
    unplant_s: 0.05
    push_k_ang_per_s: 20.0
    push_kp_rot_per_s2: 0.0
    push_kd_rot_per_s: 0.0
    land_k_ang_per_s: 5.0
    land_kp_rot_per_s2: 200.0
    land_kd_rot_per_s: 30.0
    realized_rise_fraction: 0.7
    dt_s: 0.005
    ik_stride: 4
  # The Jacobian-transpose stance drive (hb_drake/control/stance_drive.py DriveGains); with
  # push_by_drive / land_by_drive off it only relaxes the legs in flight.
  drive:
    kp_z_per_s2: 150.0
    kd_z_per_s: 25.0
    land_kp_z_per_s2: 40.0
    land_kd_z_per_s: 12.0
    kp_xy_per_s2: 60.0
    kd_xy_per_s: 15.0
    kp_rot_per_s2: 200.0
    kd_rot_per_s: 30.0
    kp_pitch_per_s2: 20.0
    kd_pitch_per_s: 5.0
    k_ang_per_s: 30.0
    inertia_kgm2: 2.0
    mu: 0.6
    sole_half_length_m: 0.07
    sole_half_width_m: 0.02
    torque_margin: 0.95
    push_by_drive: false
    land_by_drive: false
  # Side steps (hb_drake/control/footwork.py FootworkParams): one foot move of at most 0.1 m
  # (the body 5 cm; a wider stance needs the stepping ankle's roll past its 0.26 rad limit), the
  # CoM the pendulum's whose ZMP stays inside the planted feet (com_model zmp), 0.9 s a move.
  footwork:
    centre_band_m: 0.15
    forehand_y_m: -0.35
    backhand_y_m: 0.35
    split_y_m: 1.0             # 1.0: every centre crossing steps toward the forehand
    reach_y_m: 0.6
    reach_margin_m: 0.1
    max_step_m: 0.1
    max_moves: 1
    shift_s: 0.25             # lipm: at 0.25 the foot taking the weight slid 5-11 cm (zmp: 2 mm)
    swing_s: 0.3
    clearance_m: 0.05
    crouch_m: 0.07
    light_weight: 0.05
    settle_before_hit_s: 0.1
    return_after_hit_s: 0.2   # the way back done 1.1 s after the hit, before the next one
    dt_s: 0.01
    ik_stride: 5
    com_model: zmp             # lipm at this timing: lands 2-5 cm off; static: falls
    zmp_margin_m: 0.01         # com_model zmp: the support polygons shrunk by this
    hold_s: 0.05
    swing_reach_fraction: 0.7
  # The lean (hb_drake/control/lean.py LeanParams): for a crossing near the body's centre line
  # the body shifts over one foot, both feet planted, away from it until the crossing is
  # target_abs_y_m off the line, at most max_m: right for one from split_y_m to band_m left of
  # the pelvis (a backhand), left for one from split_y_m to forehand_band_m right of it (0:
  # never; a forehand from the body moved left lost more serves than it won).
  lean:
    band_m: 0.25
    split_y_m: -0.05
    forehand_band_m: 0.0
    target_abs_y_m: 0.3
    max_m: 0.05               # 0.08: 5 falls in 300 evaluator serves; 0.1 slid a foot 6 cm
    min_m: 0.02
    shift_s: 0.4
    hold_s: 0.1
    crouch_m: 0.0
    settle_before_hit_s: 0.1
    return_after_hit_s: 0.4
    return_shift_s: 0.6       # 0.4: the light foot slid 5 mm in the shift back (0.6: 0.9 mm)
    jump_after_s: 0.4         # a jump's crouch starts no sooner after a lean's end
  # Back to the ready stance (hb_drake/control/stance_return.py StanceReturnParams): a landing
  # leaves the feet off their home poses and the drift adds up; with the return on, a foot off
  # by more than pos_tol_m / yaw_tol_rad is stepped back (with the footwork's timing); with the
  # gate on, no jump starts from a stance off by more than jump_pos_tol_m / jump_yaw_tol_rad or
  # with a leg plan that misses its IK targets by more than max_jump_ik_residual_m.
  stance_return:
    pos_tol_m: 0.04
    yaw_tol_rad: 0.15
    after_hit_s: 0.3
    settle_before_hit_s: 0.1
    jump_pos_tol_m: 0.04
    jump_yaw_tol_rad: 0.15
    max_jump_ik_residual_m: 0.01
