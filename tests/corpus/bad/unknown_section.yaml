name: q
base:
  curent: {speed: 0.2}
