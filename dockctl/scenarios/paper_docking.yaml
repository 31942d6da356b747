# yaml-language-server: $schema=../schema/campaign.schema.json
# Paper sec. 4.2: step 2 alone from a 0.5 m x 0.5 m positioning error, no current.
name: paper_docking
base:
  steps: docking
  start: {x: 0.5, y: 0.5, heading_deg: 0}
  current: {speed: 0.0}
expect:
  min_success_rate: 1.0
  max_p90_time_to_dock_s: 19
