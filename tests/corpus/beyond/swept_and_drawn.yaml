name: q
sweep:
  start.x: [-8, -6]
monte_carlo:
  cases: 2
  params:
    start.x: {dist: uniform, low: -9, high: -5}
