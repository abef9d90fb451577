numerics:
  time_step: auto
