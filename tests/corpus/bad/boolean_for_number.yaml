name: q
base:
  current: {speed: true}
