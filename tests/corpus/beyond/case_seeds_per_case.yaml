name: q
case_seeds: [1, 2, 3]
