name: q
sweeps:
  start.x: [1]
