name: q
max_cases: 10
monte_carlo: {cases: 11}
