name: q
monte_carlo:
  cases: 2
  params:
    start.x: {dist: choice, values: [1, 2], weights: [1]}
