# The balance system on, legs and waist at 100x the robot table's PD stiffness (kd by the
# square root: the same damping ratio against the rotor inertia), arms at 20.0x:
#   python -m hb_drake.diagrams.rally --serves 100 --seed 0 --config benchmarks/configs/balance_stance_100x.yaml
balance:
  enabled: true
  leg_kp_scale: 100.0
  leg_kd_scale: 10.0
  waist_kp_scale: 100.0
  waist_kd_scale: 10.0
  arm_kp_scale: 20.0
  arm_kd_scale: 5.0
