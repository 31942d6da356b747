# yaml-language-server: $schema=../schema/campaign.schema.json
# Paper sec. 4.1: step 1 alone, 60 s of positioning from (-10, 0), under the eight currents
# of figures 5 and 6 (0.2 and 0.4 m/s towards +-30 and +-150 deg, i.e. +-pi/6, +-5 pi/6).
# Its report draws their trajectories and, for the 0.4 m/s, 150 deg case that figures 7 to 9
# detail (c0006), those figures.
name: paper_predock
base:
  steps: predock
  predock_hold: true
  time_limit_s: 60
sweep:
  current.speed: [0.2, 0.4]
  current.direction_deg: [30, -30, 150, -150]
report:
  detail_cases: [c0006]
expect:
  min_success_rate: 1.0
