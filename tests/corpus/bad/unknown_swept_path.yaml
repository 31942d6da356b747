name: q
sweep:
  current.sped: [0.1]
