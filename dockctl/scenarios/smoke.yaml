# yaml-language-server: $schema=../schema/campaign.schema.json
# CI smoke run (a few seconds): the visual-servo landing from four positioning errors.
name: smoke
seed: 7
base:
  steps: docking
  start: {heading_deg: 0}
  camera: {pixel_noise_px: 0.5}
sweep:
  start.x: [-0.4, 0.4]
  start.y: [-0.3, 0.3]
expect:
  min_success_rate: 1.0
  max_p90_time_to_dock_s: 20
  max_landing_offset_m: 0.02
