name: every_expectation
expect:
  min_success_rate: 0.95
  min_success_rate_ci95_low: 0.9
  max_p90_time_to_dock_s: 80
  max_mean_time_to_dock_s: 70
  max_landing_offset_m: 0.05
  max_p99_landing_offset_m: 0.1
  max_saturated_fraction: {tau_u: 0.05, tau_r: 0.1}
  max_saturated_fraction_p95: 0.05
  max_outcome_count: {tumbled: 0, error: 0}
