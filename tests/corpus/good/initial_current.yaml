name: initial_current
base:
  observer: {initial_current: [0.1, -0.2]}
