name: q
monte_carlo:
  cases: 2
  params:
    start.x: {dist: normal, mean: 0, std: 0}
