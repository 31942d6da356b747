name: q
monte_carlo:
  cases: 2
  params:
    start.x: {dist: gaussian, mean: 0, std: 1}
