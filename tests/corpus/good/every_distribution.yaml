name: every_distribution
monte_carlo:
  cases: 8
  sampler: lhs
  params:
    start.y: {dist: uniform, low: -3, high: 3}
    vehicle.mass_error: {dist: truncnormal, mean: 0, std: 0.05, low: -0.15, high: 0.15}
    estimates.predock_error.m_u: {dist: normal, mean: 0, std: 0.3}
    camera.pixel_noise_px: {dist: choice, values: [0, 0.5, 1.0], weights: [2, 1, 1]}
