# yaml-language-server: $schema=../schema/campaign.schema.json
# A campaign built to fail rarely: the robust variant of current_limit.yaml (its sensors,
# controller settings and dispersions, judged at 0.2 rad, 300 s) in a current of any direction
# whose speed is normal(0.36, 0.1) m/s. Its failures are timeouts in a current near the limit
# found there (about 0.73 m/s, near four standard deviations up): about one case in 20,000.
# 10,000 cases would show none or one; `dockctl estimate` finds the rate in 5600 runs.
name: rare_failure
seed: 2026
base:
  time_limit_s: 300
  success: {tilt_rad: 0.2}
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
  cases: 10000
  params:
    current.speed: {dist: normal, mean: 0.36, std: 0.1}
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
