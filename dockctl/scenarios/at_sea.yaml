# yaml-language-server: $schema=../schema/campaign.schema.json
# Docking at sea: 1000 whole missions with a realistic sensor suite (navigation.mode:
# filtered; sensors at their own rates: USBL fixes 1 Hz with 0.2 s latency, DVL 5 Hz, depth
# 10 Hz, AHRS 50 Hz with a heading bias drawn per case, gyros 100 Hz, camera 15 Hz), the
# dispersions of monte_carlo.yaml (starts 5-15 m out, estimate and truth-model errors) with the
# current up to 0.7 m/s, and every sensor's noise drawn between half and twice its nominal
# level. Judged with margin: at most 0.2 rad of roll or pitch at touchdown (the paper keeps its
# own landing within it), 0.1 m off the centre and 0.1 m/s over ground, and 200 s. Under the
# robust controller (control.variant: robust, docs/robust.md), with the surge bound raised
# while pitch is quiet, a bounded wait at the switch, and in step 2 a crab across the current,
# the lateral offset steered by a roll kept within 0.12 rad, a quicker blind touchdown and the
# current read from the navigation filter.
name: at_sea
seed: 2025
base:
  time_limit_s: 200
  # judged as a charging platform would: within 0.1 m of its centre, sliding at most 0.1 m/s
  success: {tilt_rad: 0.2, landing_offset_m: 0.1, max_horizontal_speed_mps: 0.1}
  control:
    variant: robust
    surge_limit: 0.85
    surge_limit_quiet: 0.97
    max_roll_rad: 0.12
    k_roll: 1.0
    level_height_m: 0.1
    switch_wait_s: 20
    k_lat_docking: 0.5
    k_roll_lateral: 6
    current_estimate: filter
    touchdown_speed_mps: 0.1
  # the filter is tuned to the noisiest sensors drawn below, not to each case's own
  navigation:
    mode: filtered
    filter: {usbl_sigma_m: 0.1, dvl_sigma_mps: 0.02, depth_sigma_m: 0.02}
  camera: {frame_rate_hz: 15}
monte_carlo:
  cases: 1000
  sampler: lhs
  params:
    current.speed: {dist: uniform, low: 0.0, high: 0.7}
    current.direction_deg: {dist: uniform, low: -180, high: 180}
    start.x: {dist: uniform, low: -15, high: -5}
    start.y: {dist: uniform, low: -4, high: 4}
    start.heading_deg: {dist: uniform, low: -45, high: 45}
    estimates.predock_error.m_u: {dist: truncnormal, mean: 0, std: 0.3, low: -0.6, high: 0.6}
    estimates.predock_error.d_u: {dist: truncnormal, mean: 0, std: 0.3, low: -0.6, high: 0.6}
    estimates.docking_error.m_w: {dist: truncnormal, mean: 0, std: 0.3, low: -0.6, high: 0.6}
    vehicle.mass_error: {dist: truncnormal, mean: 0, std: 0.05, low: -0.15, high: 0.15}
    vehicle.damping_error: {dist: truncnormal, mean: 0, std: 0.1, low: -0.3, high: 0.3}
    navigation.usbl.sigma_m: {dist: uniform, low: 0.025, high: 0.1}
    navigation.dvl.sigma_mps: {dist: uniform, low: 0.005, high: 0.02}
    navigation.depth.sigma_m: {dist: uniform, low: 0.005, high: 0.02}
    navigation.ahrs.sigma_roll_pitch_rad: {dist: uniform, low: 0.0015, high: 0.006}
    navigation.ahrs.sigma_heading_rad: {dist: uniform, low: 0.005, high: 0.02}
    navigation.ahrs.heading_bias_rad: {dist: uniform, low: 0.01, high: 0.04}
    navigation.gyro.sigma_radps: {dist: uniform, low: 0.001, high: 0.004}
    camera.pixel_noise_px: {dist: uniform, low: 0.5, high: 2.0}
expect:
  min_success_rate: 0.99
  min_success_rate_ci95_low: 0.98
  max_p99_landing_offset_m: 0.05
  max_p90_time_to_dock_s: 120
  max_outcome_count: {tumbled: 0, diverged: 0}
  max_saturated_fraction_p95: 0.05
