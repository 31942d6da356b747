name: q
expect:
  max_saturated_fraction: {tau_x: 0.1}
