name: q
monte_carlo:
  cases: 2
  params:
    start.x: {dist: uniform, low: 1, high: 0}
