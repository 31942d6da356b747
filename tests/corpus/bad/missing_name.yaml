seed: 3
