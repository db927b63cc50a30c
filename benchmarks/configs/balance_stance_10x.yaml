# The balance system on, legs and waist at 10x the robot table's PD stiffness (kd by the
# square root: the same damping ratio against the rotor inertia), arms at 2.0x:
#   python -m hb_drake.diagrams.rally --serves 100 --seed 0 --config benchmarks/configs/balance_stance_10x.yaml
balance:
  enabled: true
  leg_kp_scale: 10.0
  leg_kd_scale: 3.16
  waist_kp_scale: 10.0
  waist_kd_scale: 3.16
  arm_kp_scale: 2.0
  arm_kd_scale: 1.58
