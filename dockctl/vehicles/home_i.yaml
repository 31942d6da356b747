# HOME-I, the vehicle of the paper (its Table 1; model.md sec. 2). Every number is the paper's
# but the thruster layout, which the paper does not give: dockctl assumes two horizontal
# thrusters (surge, and yaw by their difference) and two vertical ones (heave, and roll by
# their difference), 30 N forward and 21 N reverse, 0.238 m either side of the centreline, so
# that surge and heave alone reach the paper's 60 N and yaw and roll alone its 10 N m
# (2 x 21 N x 0.238 m, the reverse thruster limiting).
name: HOME-I
source: >-
  Table 1 of the paper (model.md sec. 2); the thruster layout is dockctl's assumption
mass_kg: 15.0
z_g_m: 0.04
inertia_kgm2: [0.7, 0.55, 0.5]
added_mass:
  - [6.0, 0.1, 0.0, 0.0, 0.05, 0.0]
  - [0.1, 18.0, 0.0, 0.05, 0.0, 0.01]
  - [0.0, 0.0, 14.0, 0.0, 0.01, 0.0]
  - [0.0, 0.05, 0.0, 0.2, 0.0, 0.01]
  - [0.05, 0.0, 0.01, 0.0, 0.5, 0.0]
  - [0.0, 0.01, 0.0, 0.01, 0.0, 0.5]
damping: [8.0, 20.0, 30.0, 1.5, 2.8, 3.0]
bounds: {tau_u: 60.0, tau_w: 60.0, tau_p: 10.0, tau_r: 10.0}
thrusters:
  - {position_m: [0.0, -0.23809523809523808, 0.0], direction: [1.0, 0.0, 0.0]}
  - {position_m: [0.0, 0.23809523809523808, 0.0], direction: [1.0, 0.0, 0.0]}
  - {position_m: [0.0, -0.23809523809523808, 0.0], direction: [0.0, 0.0, 1.0]}
  - {position_m: [0.0, 0.23809523809523808, 0.0], direction: [0.0, 0.0, 1.0]}
