name: q
expect:
  max_outcome_count: {docked: 1}
