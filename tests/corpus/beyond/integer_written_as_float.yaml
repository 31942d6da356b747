name: q
seed: 1.0
