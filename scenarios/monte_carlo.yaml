# Robustness campaign: 1000 whole missions over current, start offset, parameter-estimate
# errors, truth-model dispersion and camera noise (Latin hypercube).
name: monte_carlo
seed: 2024
base:
  time_limit_s: 200
monte_carlo:
  cases: 1000
  sampler: lhs
  params:
    current.speed: {dist: uniform, low: 0.0, high: 0.5}
    current.direction_deg: {dist: uniform, low: -180, high: 180}
    start.x: {dist: uniform, low: -15, high: -5}
    start.y: {dist: uniform, low: -4, high: 4}
    start.heading_deg: {dist: uniform, low: -45, high: 45}
    estimates.predock_error.m_u: {dist: truncnormal, mean: 0, std: 0.3, low: -0.6, high: 0.6}
    estimates.predock_error.d_u: {dist: truncnormal, mean: 0, std: 0.3, low: -0.6, high: 0.6}
    estimates.docking_error.m_w: {dist: truncnormal, mean: 0, std: 0.3, low: -0.6, high: 0.6}
    vehicle.mass_error: {dist: truncnormal, mean: 0, std: 0.05, low: -0.15, high: 0.15}
    vehicle.damping_error: {dist: truncnormal, mean: 0, std: 0.1, low: -0.3, high: 0.3}
    camera.pixel_noise_px: {dist: choice, values: [0.0, 0.5, 1.0]}
# Measured: about 76% succeed. Two kinds of failure make the rest:
# - tilted landings (15%) under weak currents: a lateral current left at the switch (the
#   heading test is skipped below 0.05 m/s and allows 0.15 rad) enters the roll law as
#   (v_r + v_w) / h, which grows as the height h goes to zero;
# - tumbles in step 1 (9%) from far starts into strong currents: the surge demand k_u eps
#   saturates the thruster and pitch, which no actuator holds, runs away within about 6 s
#   (`diverged` at 90 deg of pitch, or `missed_platform` when the vehicle rolls over and
#   sinks onto the platform plane).
# The expectation guards against regressions from that level.
expect:
  min_success_rate: 0.7
  max_p90_time_to_dock_s: 90
