name: q
base:
  start: {x: "1.5"}
