name: q
monte_carlo:
  cases: 2
  params:
    current.speed: {dist: choice, values: [0.1, 5]}
