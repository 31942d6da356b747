# yaml-language-server: $schema=../schema/campaign.schema.json
# A wavy sea: rough_sea.yaml's draws (a current that varies, gusts, the boundary layer,
# thrusters with lag and deadband, every sensor's noise and failures, one fault in 30% of the
# cases, judged as a charging platform would) at sites 10-30 m deep in sea states 2-4
# (model.md sec. 2.3): the waves' orbital flow reaches the seabed, 0.1-0.6 m/s at 8-9 s
# periods, and the depth sensor reads their pressure. The robust controller of rough_sea.yaml
# with R15 and R16 (docs/robust.md): step 2 waits 0.15 m above the platform for a lull of
# the waves, and under a weak current the heading does not follow the waves' orbital flow.
name: wavy_sea
seed: 2049
base:
  time_limit_s: 200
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
    k_lat_docking: 1.0
    crab_lead_s: 2
    k_roll_lateral: 6
    current_estimate: filter
    touchdown_speed_mps: 0.1
    near_distance_m: 3
    track_current: true
    k_hold: 1.0
    hold_time_s: 0.25
    max_attempts: 3
    abort_offset_m: 0.3
    descent_pitch_rad: 0.15  # R13
  # the filter is tuned to the noisiest sensors drawn below, not to each case's own
  navigation:
    mode: filtered
    filter: {usbl_sigma_m: 0.1, dvl_sigma_mps: 0.02, depth_sigma_m: 0.02}
    current_walk: 0.001
    gate_probability: 0.999
    usbl: {outliers: {magnitude: 5.0}}
  current:
    profile: {kind: power_law}
  propulsion: {model: thrusters}
  # R12: a stiffer heading hold in step 2, to follow a current that turns
  docking: {k_psi: 14, k_rr: 5}
  camera: {frame_rate_hz: 15, fit: ransac}
  faults:
    thruster: {efficiency: 0.5}
    usbl: {duration_s: 20}
    camera: {duration_s: 3}
monte_carlo:
  cases: 1000
  sampler: lhs
  params:
    site.depth_m: {dist: uniform, low: 10, high: 30}
    waves.sea_state: {dist: choice, values: [2, 3, 4]}
    waves.direction_deg: {dist: uniform, low: -180, high: 180}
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
    water.attenuation_per_m: {dist: uniform, low: 0.15, high: 1.2}
    camera.occlusion.fixed_fraction: {dist: uniform, low: 0, high: 0.3}
    navigation.usbl.outliers.probability: {dist: uniform, low: 0.02, high: 0.05}
    navigation.usbl.dropout.probability: {dist: uniform, low: 0, high: 0.2}
    faults.active: {dist: choice, values: [none, thruster, usbl, camera], weights: [7, 1, 1, 1]}
    faults.thruster.thruster: {dist: choice, values: [1, 2, 3, 4]}
    faults.thruster.start_s: {dist: uniform, low: 0, high: 120}
    faults.usbl.start_s: {dist: uniform, low: 0, high: 120}
    faults.usbl.duration_s: {dist: uniform, low: 10, high: 30}
    faults.camera.start_s: {dist: uniform, low: 20, high: 120}
    faults.camera.duration_s: {dist: uniform, low: 2, high: 5}
expect:
  min_success_rate: 0.98
  min_success_rate_ci95_low: 0.97
  max_p99_landing_offset_m: 0.1
  max_p90_time_to_dock_s: 130
  max_outcome_count: {tumbled: 0, diverged: 0}
  max_saturated_fraction_p95: 0.05
  max_saturated_fraction: {thruster_1: 0.05, thruster_2: 0.05, thruster_3: 0.05, thruster_4: 0.05}
