# The reference design's evaluation protocol: net 1.2 m (BWF: 1.524 m, the default).
court:
  net_height_m: 1.2
