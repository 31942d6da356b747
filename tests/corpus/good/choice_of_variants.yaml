name: variants
monte_carlo:
  cases: 2
  params:
    control.variant: {dist: choice, values: [paper, robust]}
