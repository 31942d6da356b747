name: q
monte_carlo:
  cases: 2
  params:
    camera.enabled: {dist: uniform, low: 0, high: 1}
