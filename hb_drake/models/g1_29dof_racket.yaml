# Unitree G1 29-DoF (rev 1.0) + badminton racket: the kinematic / inertial / actuator table.
#
# This table is the one source of truth for the robot; `mjcf_writer.py` turns it into the MJCF file
# that Drake's Parser and mujoco.MjModel both load.
#
# Sources of the figures (numbers only; no file is copied):
#   - Link offsets, joint axes, joint limits, masses, CoM positions and principal inertias:
#     Unitree's published G1 29-DoF rev 1.0 description, as it appears in the MuJoCo-format
#     g1.xml of the mjlab 1.6.0 wheel (mjlab/asset_zoo/robots/unitree_g1/xmls/g1.xml).
#   - Effort and velocity limits per motor type: Unitree datasheet figures quoted in mjlab's
#     g1_constants.py (5020: 25 N·m, 37 rad/s; 7520-14: 88 N·m, 32 rad/s; 7520-22: 139 N·m,
#     20 rad/s; 4010: 5 N·m, 22 rad/s). Ankles and waist roll/pitch are driven by two 5020 motors
#     through a linkage, modelled at a nominal 1:1 ratio (2x effort, 2x armature).
#   - Armature = reflected rotor inertia of the two-stage planetary gearbox,
#     J = J1 (g2 g3)^2 + J2 g3^2 + J3, from Unitree's rotor inertias and gear ratios:
#       5020:    J = (0.139, 0.017, 0.169)e-4 kg m^2, g = (1, 1+46/18, 1+56/16) -> 3.609725e-3
#       7520-14: J = (0.489, 0.098, 0.533)e-4,       g = (1, 4.5, 1+48/22)     -> 1.0177520e-2
#       7520-22: J = (0.489, 0.109, 0.738)e-4,       g = (1, 4.5, 5)           -> 2.5101925e-2
#       4010:    J = (0.068, 0, 0)e-4,               g = (1, 5, 5)             -> 4.25e-3
#   - PD gains: kp = J w^2, kd = 2 zeta J w with w = 2 pi 10 Hz, zeta = 2 (the mjlab convention,
#     so gains scale with the reflected inertia each joint actually has).
#
# Our own choices (not Unitree's):
#   - Collision geometry is primitives only. Each foot sole is four 10 mm spheres at the sole
#     corners instead of a mesh: four stable point contacts per foot in both engines (a box
#     against a half-space gives a single point in Drake's point contact).
#   - The racket (below) is authored by this project from BWF limits and typical racket figures.
schema_version: 1
model_name: g1_29dof_rev_1_0_racket

# One friction coefficient on every geom: MuJoCo takes the max of a pair, Drake the harmonic
# combination 2ab/(a+b); with a single value both give the same contact friction.
# Contact compliance, one set for both engines: MuJoCo's solref (time constant s, damping ratio)
# and solimp (d0, dwidth, width m, midpoint, power) -- MuJoCo's own defaults, written out so the
# MJCF carries them explicitly. Drake's point-contact stiffness and dissipation are DERIVED from
# them (hb_drake.models.contact_params): the stiffness that gives the same static penetration
# under the standing load as MuJoCo's soft constraint, and the same damping ratio.
# Friction cone: Drake's is the isotropic Coulomb cone; MuJoCo's default pyramidal cone with
# soft friction lets a pushed foot creep at ~2 cm/s well below mu N and slide ~6 % early (12 %
# before Drake's foot), so MuJoCo uses the elliptic (isotropic) cone. impratio (MuJoCo's ratio of
# the friction to the normal constraint's impedance; > 1 makes friction harder without stiffening
# the normal contact) at 10: at MuJoCo's default 1 a pushed foot creeps at 6.6 mm/s below the
# limit (Drake's SAP: 0.005-0.06 mm/s), and in the model-based player's MuJoCo evaluation a
# landing jump's feet slid and twisted under the body (3 falls in 500 paper-net serves; 0 at 10,
# SR 0.716 -> 0.714). Measured by tests/parity (foot_slide) and docs/benchmarks.md.
contact:
  friction: 0.8
  solref: [0.02, 1.0]
  solimp: [0.9, 0.95, 0.001, 0.5, 2.0]
  cone: elliptic
  impratio: 10.0

# Racket string bed <-> shuttle impact (hb_drake.physics.impact; sources in its docstring):
# normal coefficient of restitution of the racket-frame model (infinitely heavy racket) and
# Coulomb friction between the cork and the strings.
impact:
  restitution: 0.5
  friction: 0.3

pd:
  natural_frequency_hz: 10.0
  damping_ratio: 2.0

# name: [effort_limit_Nm, velocity_limit_radps, armature_kgm2]
actuator_classes:
  m5020:    {effort_limit_Nm: 25.0,  velocity_limit_radps: 37.0, armature_kgm2: 3.609725e-3}
  m5020x2:  {effort_limit_Nm: 50.0,  velocity_limit_radps: 37.0, armature_kgm2: 7.21945e-3}
  m7520_14: {effort_limit_Nm: 88.0,  velocity_limit_radps: 32.0, armature_kgm2: 1.017752004e-2}
  m7520_22: {effort_limit_Nm: 139.0, velocity_limit_radps: 20.0, armature_kgm2: 2.5101925e-2}
  m4010:    {effort_limit_Nm: 5.0,   velocity_limit_radps: 22.0, armature_kgm2: 4.25e-3}

# Standing "home" posture: knees slightly bent (Unitree's/mjlab's home figures), arms ready.
# Joints not listed are at 0 rad.
home_posture:
  joint_positions_rad:
    left_hip_pitch_joint: -0.1
    right_hip_pitch_joint: -0.1
    left_knee_joint: 0.3
    right_knee_joint: 0.3
    left_ankle_pitch_joint: -0.2
    right_ankle_pitch_joint: -0.2
    left_shoulder_pitch_joint: 0.2
    right_shoulder_pitch_joint: 0.2
    left_shoulder_roll_joint: 0.2
    right_shoulder_roll_joint: -0.2
    left_elbow_joint: 1.28
    right_elbow_joint: 1.28

# The racket, welded to the right hand (right_wrist_yaw_link).
# Racket frame R ("racket" body frame) has its origin at the string-bed centre:
#   +x_R along the shaft from the butt toward the tip; the string bed is the x_R-y_R plane;
#   +z_R is the FOREHAND face normal (the palm side of the right hand), -z_R the backhand face.
# Lengths along x_R from the butt: grip 0..200 mm, shaft 200..425 mm, head 425..675 mm
# (BWF: total <= 680 mm, head <= 290 x 230 mm; typical rackets 665-675 mm, 80-95 g).
racket:
  parent: right_wrist_yaw_link
  # The hand closes on the grip 70 mm from the butt, at the palm point (0.10, 0, 0) of the
  # wrist-yaw link; the shaft continues the forearm line (+x of the hand).
  pos: [0.58, 0.0, 0.0]
  quat: [1.0, 0.0, 0.0, 0.0]
  total_length_m: 0.675
  parts:
    # Each part: a solid primitive with its own mass; the body inertia is their composite.
    - {name: racket_grip,  type: cylinder, fromto: [-0.550, 0, 0, -0.350, 0, 0], radius: 0.0125, mass: 0.052}
    - {name: racket_shaft, type: cylinder, fromto: [-0.350, 0, 0, -0.125, 0, 0], radius: 0.0040, mass: 0.010}
    # String bed: a 250 x 200 mm oval approximated by a 0.100 m-radius disc centred on the
    # frame (one analytic surface, same in both engines) and 15 mm thick, so that a 14 mm-radius
    # shuttle sees a 43 mm overlap band along the normal: at the 1 kHz step no closing speed
    # below 43 m/s can jump over it.
    - {name: racket_net,   type: cylinder, pos: [0, 0, 0], radius: 0.100, half_thickness: 0.0075, mass: 0.028}
# Visual only: the colours a renderer gives the links (the rendered replay). Neither engine
# reads this section and the MJCF does not carry it, so the physics model is unchanged by it.
# A link takes the colour of the first pattern (Python regular expression, matched against the
# whole body name) that matches it, else default_rgba; racket parts are coloured by geom name.
# Unitree's G1: dark grey housings and joints, silver-grey shells on the torso and limbs.
visual:
  default_rgba: [0.17, 0.18, 0.20, 1.0]        # dark grey
  links:
    - {match: "torso_link|pelvis", rgba: [0.70, 0.72, 0.75, 1.0]}                   # silver
    - {match: ".*_(hip_yaw|knee|shoulder_yaw|elbow)_link", rgba: [0.62, 0.64, 0.67, 1.0]}
  racket:
    racket_grip:  [0.10, 0.10, 0.12, 1.0]
    racket_shaft: [0.80, 0.80, 0.82, 1.0]
    racket_net:   [1.00, 0.42, 0.08, 1.0]       # orange string bed
bodies:
- name: pelvis
  parent: world
  pos: [0.0, 0.0, 0.793]
  inertial:
    pos: [0.0, 0.0, -0.07605]
    quat: [1.0, 0.0, -0.000399148, 0.0]
    mass: 3.813
    diaginertia: [0.010549, 0.0093089, 0.0079184]
  joint:
    name: floating_base_joint
    type: free
  collision:
  - name: pelvis_collision
    type: sphere
    size: [0.07]
    pos: [0.0, 0.0, -0.08]
- name: left_hip_pitch_link
  parent: pelvis
  pos: [0.0, 0.064452, -0.1027]
  inertial:
    pos: [0.002741, 0.047791, -0.02606]
    quat: [0.954862, 0.293964, 0.0302556, 0.030122]
    mass: 1.35
    diaginertia: [0.00181517, 0.00153422, 0.00116212]
  joint:
    name: left_hip_pitch_joint
    axis: [0, 1, 0]
    range: [-2.5307, 2.8798]
    actuator: m7520_14
- name: left_hip_roll_link
  parent: left_hip_pitch_link
  pos: [0.0, 0.052, -0.030465]
  quat: [0.996179, 0.0, -0.0873386, 0.0]
  inertial:
    pos: [0.029812, -0.001045, -0.087934]
    quat: [0.977808, -1.97119e-05, 0.205576, -0.0403793]
    mass: 1.52
    diaginertia: [0.00254986, 0.00241169, 0.00148755]
  joint:
    name: left_hip_roll_joint
    axis: [1, 0, 0]
    range: [-0.5236, 2.9671]
    actuator: m7520_22
  collision:
  - name: left_hip_collision
    type: capsule
    size: [0.06]
    fromto: [0.02, 0.0, 0.0, 0.02, 0.0, -0.08]
- name: left_hip_yaw_link
  parent: left_hip_roll_link
  pos: [0.025001, 0.0, -0.12412]
  inertial:
    pos: [-0.057709, -0.010981, -0.15078]
    quat: [0.600598, 0.15832, 0.223482, 0.751181]
    mass: 1.702
    diaginertia: [0.00776166, 0.00717575, 0.00160139]
  joint:
    name: left_hip_yaw_joint
    axis: [0, 0, 1]
    range: [-2.7576, 2.7576]
    actuator: m7520_14
  collision:
  - name: left_thigh_collision
    type: capsule
    size: [0.055]
    fromto: [-0.0, 0.0, -0.03, -0.06, 0.0, -0.17]
- name: left_knee_link
  parent: left_hip_yaw_link
  pos: [-0.078273, 0.0021489, -0.17734]
  quat: [0.996179, 0.0, 0.0873386, 0.0]
  inertial:
    pos: [0.005457, 0.003964, -0.12074]
    quat: [0.923418, -0.0327699, 0.0158246, 0.382067]
    mass: 1.932
    diaginertia: [0.0113804, 0.0112778, 0.00146458]
  joint:
    name: left_knee_joint
    axis: [0, 1, 0]
    range: [-0.087267, 2.8798]
    actuator: m7520_22
  collision:
  - name: left_shin_collision
    type: capsule
    size: [0.045]
    fromto: [0.01, 0.0, 0.0, 0.01, 0.0, -0.15]
  - name: left_linkage_brace_collision
    type: capsule
    size: [0.03]
    fromto: [0.01, 0.0, -0.2, 0.01, 0.0, -0.28]
- name: left_ankle_pitch_link
  parent: left_knee_link
  pos: [0.0, -9.4445e-05, -0.30001]
  inertial:
    pos: [-0.007269, 0.0, 0.011137]
    quat: [0.603053, 0.369225, 0.369225, 0.603053]
    mass: 0.074
    diaginertia: [1.89e-05, 1.40805e-05, 6.9195e-06]
  joint:
    name: left_ankle_pitch_joint
    axis: [0, 1, 0]
    range: [-0.87267, 0.5236]
    actuator: m5020x2
- name: left_ankle_roll_link
  parent: left_ankle_pitch_link
  pos: [0.0, 0.0, -0.017558]
  inertial:
    pos: [0.026505, 0.0, -0.016425]
    quat: [-0.000481092, 0.728482, -0.000618967, 0.685065]
    mass: 0.608
    diaginertia: [0.00167218, 0.0016161, 0.000217621]
  joint:
    name: left_ankle_roll_joint
    axis: [1, 0, 0]
    range: [-0.2618, 0.2618]
    actuator: m5020x2
  collision:
  - name: left_foot_heel_inner_collision
    type: sphere
    size: [0.01]
    pos: [-0.05, -0.025, -0.025]
  - name: left_foot_heel_outer_collision
    type: sphere
    size: [0.01]
    pos: [-0.05, 0.025, -0.025]
  - name: left_foot_toe_inner_collision
    type: sphere
    size: [0.01]
    pos: [0.12, -0.025, -0.025]
  - name: left_foot_toe_outer_collision
    type: sphere
    size: [0.01]
    pos: [0.12, 0.025, -0.025]
- name: right_hip_pitch_link
  parent: pelvis
  pos: [0.0, -0.064452, -0.1027]
  inertial:
    pos: [0.002741, -0.047791, -0.02606]
    quat: [0.954862, -0.293964, 0.0302556, -0.030122]
    mass: 1.35
    diaginertia: [0.00181517, 0.00153422, 0.00116212]
  joint:
    name: right_hip_pitch_joint
    axis: [0, 1, 0]
    range: [-2.5307, 2.8798]
    actuator: m7520_14
- name: right_hip_roll_link
  parent: right_hip_pitch_link
  pos: [0.0, -0.052, -0.030465]
  quat: [0.996179, 0.0, -0.0873386, 0.0]
  inertial:
    pos: [0.029812, 0.001045, -0.087934]
    quat: [0.977808, 1.97119e-05, 0.205576, 0.0403793]
    mass: 1.52
    diaginertia: [0.00254986, 0.00241169, 0.00148755]
  joint:
    name: right_hip_roll_joint
    axis: [1, 0, 0]
    range: [-2.9671, 0.5236]
    actuator: m7520_22
  collision:
  - name: right_hip_collision
    type: capsule
    size: [0.06]
    fromto: [0.02, 0.0, 0.0, 0.02, 0.0, -0.08]
- name: right_hip_yaw_link
  parent: right_hip_roll_link
  pos: [0.025001, 0.0, -0.12412]
  inertial:
    pos: [-0.057709, 0.010981, -0.15078]
    quat: [0.751181, 0.223482, 0.15832, 0.600598]
    mass: 1.702
    diaginertia: [0.00776166, 0.00717575, 0.00160139]
  joint:
    name: right_hip_yaw_joint
    axis: [0, 0, 1]
    range: [-2.7576, 2.7576]
    actuator: m7520_14
  collision:
  - name: right_thigh_collision
    type: capsule
    size: [0.055]
    fromto: [-0.0, 0.0, -0.03, -0.06, 0.0, -0.17]
- name: right_knee_link
  parent: right_hip_yaw_link
  pos: [-0.078273, -0.0021489, -0.17734]
  quat: [0.996179, 0.0, 0.0873386, 0.0]
  inertial:
    pos: [0.005457, -0.003964, -0.12074]
    quat: [0.923439, 0.0345276, 0.0116333, -0.382012]
    mass: 1.932
    diaginertia: [0.011374, 0.0112843, 0.00146452]
  joint:
    name: right_knee_joint
    axis: [0, 1, 0]
    range: [-0.087267, 2.8798]
    actuator: m7520_22
  collision:
  - name: right_shin_collision
    type: capsule
    size: [0.045]
    fromto: [0.01, 0.0, 0.0, 0.01, 0.0, -0.15]
  - name: right_linkage_brace_collision
    type: capsule
    size: [0.03]
    fromto: [0.01, 0.0, -0.2, 0.01, 0.0, -0.28]
- name: right_ankle_pitch_link
  parent: right_knee_link
  pos: [0.0, 9.4445e-05, -0.30001]
  inertial:
    pos: [-0.007269, 0.0, 0.011137]
    quat: [0.603053, 0.369225, 0.369225, 0.603053]
    mass: 0.074
    diaginertia: [1.89e-05, 1.40805e-05, 6.9195e-06]
  joint:
    name: right_ankle_pitch_joint
    axis: [0, 1, 0]
    range: [-0.87267, 0.5236]
    actuator: m5020x2
- name: right_ankle_roll_link
  parent: right_ankle_pitch_link
  pos: [0.0, 0.0, -0.017558]
  inertial:
    pos: [0.026505, 0.0, -0.016425]
    quat: [0.000481092, 0.728482, 0.000618967, 0.685065]
    mass: 0.608
    diaginertia: [0.00167218, 0.0016161, 0.000217621]
  joint:
    name: right_ankle_roll_joint
    axis: [1, 0, 0]
    range: [-0.2618, 0.2618]
    actuator: m5020x2
  collision:
  - name: right_foot_heel_inner_collision
    type: sphere
    size: [0.01]
    pos: [-0.05, 0.025, -0.025]
  - name: right_foot_heel_outer_collision
    type: sphere
    size: [0.01]
    pos: [-0.05, -0.025, -0.025]
  - name: right_foot_toe_inner_collision
    type: sphere
    size: [0.01]
    pos: [0.12, 0.025, -0.025]
  - name: right_foot_toe_outer_collision
    type: sphere
    size: [0.01]
    pos: [0.12, -0.025, -0.025]
- name: waist_yaw_link
  parent: pelvis
  inertial:
    pos: [0.003494, 0.000233, 0.018034]
    quat: [0.289697, 0.591001, -0.337795, 0.672821]
    mass: 0.214
    diaginertia: [0.000163531, 0.000107714, 0.000102205]
  joint:
    name: waist_yaw_joint
    axis: [0, 0, 1]
    range: [-2.618, 2.618]
    actuator: m7520_14
- name: waist_roll_link
  parent: waist_yaw_link
  pos: [-0.0039635, 0.0, 0.044]
  inertial:
    pos: [0.0, 2.3e-05, 0.0]
    quat: [0.5, 0.5, -0.5, 0.5]
    mass: 0.086
    diaginertia: [8.245e-06, 7.079e-06, 6.339e-06]
  joint:
    name: waist_roll_joint
    axis: [1, 0, 0]
    range: [-0.52, 0.52]
    actuator: m5020x2
- name: torso_link
  parent: waist_roll_link
  inertial:
    pos: [0.00203158, 0.000339683, 0.184568]
    quat: [0.999803, -6.03319e-05, 0.0198256, 0.00131986]
    mass: 7.818
    diaginertia: [0.121847, 0.109825, 0.0273735]
  joint:
    name: waist_pitch_joint
    axis: [0, 1, 0]
    range: [-0.52, 0.52]
    actuator: m5020x2
  collision:
  - name: torso_collision
    type: capsule
    size: [0.09]
    fromto: [0.01, 0.0, 0.08, 0.01, 0.0, 0.2]
  - name: head_collision
    type: sphere
    size: [0.06]
    pos: [0.0, 0.0, 0.43]
- name: left_shoulder_pitch_link
  parent: torso_link
  pos: [0.0039563, 0.10022, 0.24778]
  quat: [0.990264, 0.139201, 1.38722e-05, -9.86868e-05]
  inertial:
    pos: [0.0, 0.035892, -0.011628]
    quat: [0.654152, 0.0130458, -0.326267, 0.68225]
    mass: 0.718
    diaginertia: [0.000465864, 0.000432842, 0.000406394]
  joint:
    name: left_shoulder_pitch_joint
    axis: [0, 1, 0]
    range: [-3.0892, 2.6704]
    actuator: m5020
- name: left_shoulder_roll_link
  parent: left_shoulder_pitch_link
  pos: [0.0, 0.038, -0.013831]
  quat: [0.990268, -0.139172, 0.0, 0.0]
  inertial:
    pos: [-0.000227, 0.00727, -0.063243]
    quat: [0.701256, -0.0196223, -0.00710317, 0.712604]
    mass: 0.643
    diaginertia: [0.000691311, 0.000618011, 0.000388977]
  joint:
    name: left_shoulder_roll_joint
    axis: [1, 0, 0]
    range: [-1.5882, 2.2515]
    actuator: m5020
- name: left_shoulder_yaw_link
  parent: left_shoulder_roll_link
  pos: [0.0, 0.00624, -0.1032]
  inertial:
    pos: [0.010773, -0.002949, -0.072009]
    quat: [0.716879, -0.0964829, -0.0679942, 0.687134]
    mass: 0.734
    diaginertia: [0.00106187, 0.00103217, 0.000400661]
  joint:
    name: left_shoulder_yaw_joint
    axis: [0, 0, 1]
    range: [-2.618, 2.618]
    actuator: m5020
  collision:
  - name: left_shoulder_yaw_collision
    type: capsule
    size: [0.035]
    fromto: [0.0, 0.0, -0.08, 0.0, 0.0, 0.05]
- name: left_elbow_link
  parent: left_shoulder_yaw_link
  pos: [0.015783, 0.0, -0.080518]
  inertial:
    pos: [0.064956, 0.004454, -0.010062]
    quat: [0.541765, 0.636132, 0.388821, 0.388129]
    mass: 0.6
    diaginertia: [0.000443035, 0.000421612, 0.000259353]
  joint:
    name: left_elbow_joint
    axis: [0, 1, 0]
    range: [-1.0472, 2.0944]
    actuator: m5020
  collision:
  - name: left_elbow_yaw_collision
    type: capsule
    size: [0.035]
    fromto: [-0.01, 0.0, -0.01, 0.08, 0.0, -0.01]
- name: left_wrist_roll_link
  parent: left_elbow_link
  pos: [0.1, 0.00188791, -0.01]
  inertial:
    pos: [0.0171394, 0.000537591, 4.8864e-07]
    quat: [0.575338, 0.411667, -0.574906, 0.411094]
    mass: 0.085445
    diaginertia: [5.48211e-05, 4.96646e-05, 3.57798e-05]
  joint:
    name: left_wrist_roll_joint
    axis: [1, 0, 0]
    range: [-1.97222, 1.97222]
    actuator: m5020
- name: left_wrist_pitch_link
  parent: left_wrist_roll_link
  pos: [0.038, 0.0, 0.0]
  inertial:
    pos: [0.0229999, -0.00111685, -0.00111658]
    quat: [0.249998, 0.661363, 0.293036, 0.643608]
    mass: 0.48405
    diaginertia: [0.000430353, 0.000429873, 0.000164648]
  joint:
    name: left_wrist_pitch_joint
    axis: [0, 1, 0]
    range: [-1.61443, 1.61443]
    actuator: m4010
  collision:
  - name: left_wrist_collision
    type: capsule
    size: [0.035]
    fromto: [-0.01, 0.0, 0.0, 0.06, 0.0, 0.0]
- name: left_wrist_yaw_link
  parent: left_wrist_pitch_link
  pos: [0.046, 0.0, 0.0]
  inertial:
    pos: [0.0708244, 0.000191745, 0.00161742]
    quat: [0.510571, 0.526295, 0.468078, 0.493188]
    mass: 0.254576
    diaginertia: [0.000646113, 0.000559993, 0.000147566]
  joint:
    name: left_wrist_yaw_joint
    axis: [0, 0, 1]
    range: [-1.61443, 1.61443]
    actuator: m4010
  collision:
  - name: left_hand_collision
    type: capsule
    size: [0.035]
    fromto: [0.07, 0.0, 0.0, 0.15, -0.02, 0.0]
- name: right_shoulder_pitch_link
  parent: torso_link
  pos: [0.0039563, -0.10021, 0.24778]
  quat: [0.990264, -0.139201, 1.38722e-05, 9.86868e-05]
  inertial:
    pos: [0.0, -0.035892, -0.011628]
    quat: [0.68225, -0.326267, 0.0130458, 0.654152]
    mass: 0.718
    diaginertia: [0.000465864, 0.000432842, 0.000406394]
  joint:
    name: right_shoulder_pitch_joint
    axis: [0, 1, 0]
    range: [-3.0892, 2.6704]
    actuator: m5020
- name: right_shoulder_roll_link
  parent: right_shoulder_pitch_link
  pos: [0.0, -0.038, -0.013831]
  quat: [0.990268, 0.139172, 0.0, 0.0]
  inertial:
    pos: [-0.000227, -0.00727, -0.063243]
    quat: [0.712604, -0.00710317, -0.0196223, 0.701256]
    mass: 0.643
    diaginertia: [0.000691311, 0.000618011, 0.000388977]
  joint:
    name: right_shoulder_roll_joint
    axis: [1, 0, 0]
    range: [-2.2515, 1.5882]
    actuator: m5020
- name: right_shoulder_yaw_link
  parent: right_shoulder_roll_link
  pos: [0.0, -0.00624, -0.1032]
  inertial:
    pos: [0.010773, 0.002949, -0.072009]
    quat: [0.687134, -0.0679942, -0.0964829, 0.716879]
    mass: 0.734
    diaginertia: [0.00106187, 0.00103217, 0.000400661]
  joint:
    name: right_shoulder_yaw_joint
    axis: [0, 0, 1]
    range: [-2.618, 2.618]
    actuator: m5020
  collision:
  - name: right_shoulder_yaw_collision
    type: capsule
    size: [0.035]
    fromto: [0.0, 0.0, -0.08, 0.0, 0.0, 0.05]
- name: right_elbow_link
  parent: right_shoulder_yaw_link
  pos: [0.015783, 0.0, -0.080518]
  inertial:
    pos: [0.064956, -0.004454, -0.010062]
    quat: [0.388129, 0.388821, 0.636132, 0.541765]
    mass: 0.6
    diaginertia: [0.000443035, 0.000421612, 0.000259353]
  joint:
    name: right_elbow_joint
    axis: [0, 1, 0]
    range: [-1.0472, 2.0944]
    actuator: m5020
  collision:
  - name: right_elbow_yaw_collision
    type: capsule
    size: [0.035]
    fromto: [-0.01, 0.0, -0.01, 0.08, 0.0, -0.01]
- name: right_wrist_roll_link
  parent: right_elbow_link
  pos: [0.1, -0.00188791, -0.01]
  inertial:
    pos: [0.0171394, -0.000537591, 4.8864e-07]
    quat: [0.411667, 0.575338, -0.411094, 0.574906]
    mass: 0.085445
    diaginertia: [5.48211e-05, 4.96646e-05, 3.57798e-05]
  joint:
    name: right_wrist_roll_joint
    axis: [1, 0, 0]
    range: [-1.97222, 1.97222]
    actuator: m5020
- name: right_wrist_pitch_link
  parent: right_wrist_roll_link
  pos: [0.038, 0.0, 0.0]
  inertial:
    pos: [0.0229999, 0.00111685, -0.00111658]
    quat: [0.643608, 0.293036, 0.661363, 0.249998]
    mass: 0.48405
    diaginertia: [0.000430353, 0.000429873, 0.000164648]
  joint:
    name: right_wrist_pitch_joint
    axis: [0, 1, 0]
    range: [-1.61443, 1.61443]
    actuator: m4010
  collision:
  - name: right_wrist_collision
    type: capsule
    size: [0.035]
    fromto: [-0.01, 0.0, 0.0, 0.06, 0.0, 0.0]
- name: right_wrist_yaw_link
  parent: right_wrist_pitch_link
  pos: [0.046, 0.0, 0.0]
  inertial:
    pos: [0.0708244, -0.000191745, 0.00161742]
    quat: [0.493188, 0.468078, 0.526295, 0.510571]
    mass: 0.254576
    diaginertia: [0.000646113, 0.000559993, 0.000147566]
  joint:
    name: right_wrist_yaw_joint
    axis: [0, 0, 1]
    range: [-1.61443, 1.61443]
    actuator: m4010
  collision:
  - name: right_hand_collision
    type: capsule
    size: [0.035]
    fromto: [0.07, 0.0, 0.0, 0.15, 0.02, 0.0]
