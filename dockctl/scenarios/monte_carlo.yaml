# yaml-language-server: $schema=../schema/campaign.schema.json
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
# Under the paper's laws (control.variant: paper) about three in four dock; `make tables`
# measures how many, and the README quotes it. The rest:
# - tumbled, the safety envelope (roll or pitch past 45 degrees):
#   - in step 1 they pitch over. Pitch is passive: the Munk moment (m_w - m_u) u w outgrows
#     the restoring moment z_g W sin(theta) above U = sqrt(z_g W / (m_w - m_u)) = 0.86 m/s,
#     and the step-1 law asks for k_u eps plus the head current: no start whose initial
#     surge demand is below 1.3 m/s tumbles, every start above 1.7 m/s does. Thruster
#     saturation plays no part;
#   - in step 2 they roll past 45 degrees just before touchdown: law (31) has no roll-angle
#     term and its roll rate follows (v_r + v_w) / h, so the roll at touchdown is about 75
#     times the lateral drift in m/s;
# - tilted landings, the same roll law, below 45 degrees but above the 0.35 rad threshold:
#   the drift is mostly the m_w w p coupling of rolling while descending, and under weak
#   currents (< 0.05 m/s, heading test skipped) switches made while still turning.
# The expectation guards against regressions from that level; control.variant: robust is
# the fix (docs/robust.md, scenarios/paper_vs_robust.yaml).
expect:
  min_success_rate: 0.7
  max_p90_time_to_dock_s: 90
