# yaml-language-server: $schema=../schema/campaign.schema.json
# The main job: whole two-step missions from (-10, 0) with heading 0.2 rad, across current
# speeds and directions (direction = where the water flows towards, clockwise from north).
name: current_sweep
seed: 1
base:
  steps: both
  time_limit_s: 150
sweep:
  current.speed: [0.0, 0.2, 0.4]
  current.direction_deg: [30, -30, 150, -150, 90, -90]
expect:
  min_success_rate: 1.0
  max_p90_time_to_dock_s: 70
  max_landing_offset_m: 0.05
