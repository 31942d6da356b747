name: q
expect: {min_success_rate: 1.5}
