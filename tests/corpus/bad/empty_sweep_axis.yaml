name: q
sweep:
  start.x: []
