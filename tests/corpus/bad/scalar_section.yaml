name: q
base: 3
