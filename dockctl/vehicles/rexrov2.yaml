# RexROV 2, a work-class ROV of 1.9 t with six thrusters (model.md sec. 2.4): the SF 30k ROV
# whose dynamic-positioning system Berg 2012 commissioned, as the UUV Simulator's RexROV 2
# description gives it (mass and inertia p. 28, centre of buoyancy eq. 3.1, added mass p. 28,
# damping pp. 30-31 of Berg 2012; thruster layout and limits of the description).
# dockctl's frame is x fore, y starboard, z down, the description's x fore, y port, z up: y
# and z change sign, and so do the added mass's entries that couple them with x, roll or
# each other (M_A' = T M_A T, T = diag(1, -1, -1, 1, -1, -1)). The origin is the centre of
# gravity; the centre of buoyancy lies 0.3 m above it, the description's choice. Where the
# description's added mass is not symmetric (10.774 against 10.775) the mean is taken; its
# products of inertia (I_xy 1.44, I_xz 33.41, I_yz 2.6 kg m^2) are left out, dockctl's
# inertia being diagonal. Its buoyancy exceeds its weight by 1% (1.838 m^3 of sea water):
# the plant trims it neutral (W = B). Its thrusters' first-order lag, 0.05 s, is
# propulsion.time_constant_s of a campaign.
# It suits planar docking: it hovers, its vertical thrusters stand apart across the beam to
# roll it, and a DP system was its source's purpose. What it lacks is a platform of its size:
# the shipped campaigns' pattern and thresholds are HOME-I's.
name: RexROV 2
source: >-
  Berg, Development and Commissioning of a DP system for ROV SF 30k, MSc thesis, NTNU
  (2012), as the UUV Simulator's rexrov2 description (Apache-2.0) gives it
mass_kg: 1862.87
z_g_m: 0.0
z_b_m: -0.3
inertia_kgm2: [525.39, 794.2, 691.23]
added_mass:
  - [779.79, 6.8773, 103.32, 8.5426, 165.54, 7.8033]
  - [6.8773, 1222.0, 51.29, -409.44, -5.8488, 62.726]
  - [103.32, 51.29, 3659.9, -6.1112, -386.42, 10.7745]
  - [8.5426, -409.44, -6.1112, 534.9, 10.027, -21.019]
  - [165.54, -5.8488, -386.42, 10.027, 842.69, -1.1162]
  - [7.8033, 62.726, 10.7745, -21.019, -1.1162, 224.32]
damping: [74.82, 69.48, 728.4, 268.8, 309.77, 105.0]
damping_quadratic: [748.22, 992.53, 1821.01, 672.0, 774.44, 523.27]
bounds: {tau_u: 3190.0, tau_w: 4333.0, tau_p: 2743.0, tau_r: 3079.0, tau_v: 1599.0, tau_q: 2648.0}  # the thrusters' envelope
# the description's thrust is proportional to the command up to 1540 N either way
thrusters:
  - {position_m: [0.4878, 0.0, -0.2373], direction: [0.0, -1.0, 0.0], max_forward_n: 1540.0, max_reverse_n: 1540.0}
  - {position_m: [-0.8217, 0.0, -0.589], direction: [0.25881904510252074, 0.0, -0.9659258262890683], max_forward_n: 1540.0, max_reverse_n: 1540.0}
  - {position_m: [0.8654, 0.5322, -0.5332], direction: [0.0, -0.3826834323650898, -0.9238795325112867], max_forward_n: 1540.0, max_reverse_n: 1540.0}
  - {position_m: [0.8654, -0.5322, -0.5332], direction: [0.0, -0.3826834323650898, 0.9238795325112867], max_forward_n: 1540.0, max_reverse_n: 1540.0}
  - {position_m: [-0.7076, -0.5129, -0.2404], direction: [0.9063077870366499, -0.42261826174069944, 0.0], max_forward_n: 1540.0, max_reverse_n: 1540.0}
  - {position_m: [-0.7076, 0.5129, -0.2404], direction: [0.9063077870366499, 0.42261826174069944, 0.0], max_forward_n: 1540.0, max_reverse_n: 1540.0}
