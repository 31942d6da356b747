name: sweep
seed: 42
base:
  steps: predock
  time_limit_s: 60
sweep:
  current.speed: [0.0, 0.2, 0.4]
  current.direction_deg: [30, -30, 150]
