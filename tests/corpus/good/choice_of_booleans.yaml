name: bools
monte_carlo:
  cases: 2
  params:
    camera.enabled: {dist: choice, values: [true, false]}
