name: q
monte_carlo:
  cases: 2
  params:
    start.x: {dist: uniform, low: -2000, high: 0}
