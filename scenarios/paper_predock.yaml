# yaml-language-server: $schema=../schema/campaign.schema.json
# Paper sec. 4.1: step 1 alone, V_w = 0.4 m/s towards 150 deg (5 pi / 6), 60 s of positioning.
name: paper_predock
base:
  steps: predock
  predock_hold: true
  time_limit_s: 60
  current: {speed: 0.4, direction_deg: 150}
expect:
  min_success_rate: 1.0
