name: q
sweep:
  current.speed: [-1]
