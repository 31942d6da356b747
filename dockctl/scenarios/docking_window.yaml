# yaml-language-server: $schema=../schema/campaign.schema.json
# A docking window: can we dock today, at this site? at_sea.yaml's draws (its robust
# controller, filtered navigation, currents up to 0.7 m/s, judged as a charging platform
# would) at each point of a grid of WMO sea state (0-5, model.md sec. 2.3) by the site's
# depth (10-50 m, the platform on the seabed): 100 cases a cell, 3000 in all. The report's
# heat map gives each cell's success with its Wilson 95% interval, and the 90% and 50%
# contours; `dockctl boundary` finds a contour along waves.significant_height_m in fewer runs.
# The robust controller with R15 and R16 (docs/robust.md): step 2 lands in a lull of the
# waves, and under a weak current the heading does not follow their orbital flow.
name: docking_window
seed: 2051
base:
  time_limit_s: 200
  # judged as a charging platform would: within 0.1 m of its centre, sliding at most 0.1 m/s
  success:
    tilt_rad: 0.2
    landing_offset_m: 0.1
    max_horizontal_speed_mps: 0.1
    # the switch (sec. 7) in waves: the crab swings the heading, and a lull is short
    heading_tolerance_rad: 0.4
    settle_s: 1
  control:
    variant: robust
    touchdown_gate: {height_m: 0.15}  # R15: land in a lull of the waves
    weak_current_smoothing_s: 8  # R16: a weak current's heading is not the waves'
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
sweep:
  waves.sea_state: [0, 1, 2, 3, 4, 5]
  site.depth_m: [10, 15, 20, 30, 50]
monte_carlo:
  cases: 100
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
  max_outcome_count: {diverged: 0}
