# The striker without the balance system: its stance gains (100x legs/waist, 20x arms) and its
# ankle-pitch loop (the model-based default before the balance system).
balance:
  enabled: false
