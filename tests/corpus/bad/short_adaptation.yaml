name: q
base:
  predock: {adaptation: [1, 2, 3, 4, 5]}
