name: sobol
monte_carlo:
  cases: 4
  sampler: sobol
  params:
    current.direction_deg: {dist: uniform, low: -180, high: 180}
