# yaml-language-server: $schema=../schema/campaign.schema.json
# A sea that moves: the at-sea draws of at_sea.yaml (starts, estimate and truth-model errors,
# every sensor's noise, judged as a charging platform would: 0.2 rad, 0.10 m off the centre,
# 0.1 m/s across the board, 200 s) in a current that varies (model.md
# sec. 2.1): a Gauss-Markov deviation of its speed (sigma up to 30% of the mean) and direction
# (up to 20 degrees) with a correlation time of 10 to 60 s, a gust in about half the cases
# (the mean steps by up to 0.1 m/s and 30 degrees at a time drawn over twice the mission), and
# the bottom boundary layer (power law 1/7 under the DP plane); and driven by thrusters
# (sec. 2.2, HOME-I's assumed layout) with a lag of 0.1 to 0.5 s and a deadband up to 5% of
# full thrust. The mean speed goes to 0.5 m/s, not at_sea.yaml's 0.7: with its deviations and
# gusts the current then stays within what the vehicle holds (current_limit.yaml: 0.7 m/s,
# 96.5%; beyond, the Munk speed). The robust controller (docs/robust.md) with R10: the
# navigation filter lets its current estimate move (navigation.current_walk), the heading
# hold follows it faster over a wider ring about the target, and step 2's heading follows the
# current as it turns; with R12, step 2's crab steers where the current is taking the vehicle
# and its heading hold is stiffer.
name: moving_sea
seed: 2024
base:
  time_limit_s: 200
  success: {tilt_rad: 0.2, landing_offset_m: 0.1, max_horizontal_speed_mps: 0.1}
  control:
    variant: robust
    surge_limit: 0.85
    surge_limit_quiet: 0.97
    max_roll_rad: 0.12
    k_roll: 1.0
    level_height_m: 0.1
    switch_wait_s: 20
    k_lat_docking: 1.0
    crab_lead_s: 2
    k_roll_lateral: 6
    current_estimate: filter
    touchdown_speed_mps: 0.1
    near_distance_m: 3
    track_current: true
    k_hold: 1.0
    hold_time_s: 0.25
  # the filter is tuned to the noisiest sensors drawn below, not to each case's own
  navigation:
    mode: filtered
    filter: {usbl_sigma_m: 0.1, dvl_sigma_mps: 0.02, depth_sigma_m: 0.02}
    current_walk: 0.001
  current:
    profile: {kind: power_law}
  propulsion: {model: thrusters}
  # R12: a stiffer heading hold in step 2, to follow a current that turns
  docking: {k_psi: 14, k_rr: 5}
  camera: {frame_rate_hz: 15}
monte_carlo:
  cases: 1000
  sampler: lhs
  params:
    current.speed: {dist: uniform, low: 0.0, high: 0.5}
    current.direction_deg: {dist: uniform, low: -180, high: 180}
    current.variation.tau_s: {dist: uniform, low: 10, high: 60}
    current.variation.sigma_fraction: {dist: uniform, low: 0, high: 0.3}
    current.variation.sigma_direction_deg: {dist: uniform, low: 0, high: 20}
    current.step.time_s: {dist: uniform, low: 0, high: 400}
    current.step.speed_change_mps: {dist: uniform, low: -0.1, high: 0.1}
    current.step.direction_change_deg: {dist: uniform, low: -30, high: 30}
    propulsion.time_constant_s: {dist: uniform, low: 0.1, high: 0.5}
    propulsion.deadband_fraction: {dist: uniform, low: 0, high: 0.05}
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
  min_success_rate: 0.98
  min_success_rate_ci95_low: 0.97
  max_p99_landing_offset_m: 0.1
  max_p90_time_to_dock_s: 130
  max_outcome_count: {tumbled: 0, diverged: 0}
  max_saturated_fraction_p95: 0.05
  max_saturated_fraction: {thruster_1: 0.05, thruster_2: 0.05, thruster_3: 0.05, thruster_4: 0.05}
