name: both
sweep:
  current.speed: [0.1, 0.3]
monte_carlo:
  cases: 3
  params:
    start.y: {dist: normal, mean: 0, std: 1}
