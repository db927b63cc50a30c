# The balance system on, legs and waist at 1x the robot table's PD stiffness (kd by the
# square root: the same damping ratio against the rotor inertia), arms at 1.0x:
#   python -m hb_drake.diagrams.rally --serves 100 --seed 0 --config benchmarks/configs/balance_stance_1x.yaml
balance:
  enabled: true
  leg_kp_scale: 1.0
  leg_kd_scale: 1.0
  waist_kp_scale: 1.0
  waist_kd_scale: 1.0
  arm_kp_scale: 1.0
  arm_kd_scale: 1.0
