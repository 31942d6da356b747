name: internal
common_random_numbers: true
batch_size: 5
max_cases: 100
case_seeds: [5, 6]
sweep:
  start.x: [-8, -6]
