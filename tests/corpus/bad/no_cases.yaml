name: q
monte_carlo: {cases: 0}
