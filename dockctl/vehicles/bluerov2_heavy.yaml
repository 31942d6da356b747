# BlueROV2 Heavy, Blue Robotics' small eight-thruster ROV (model.md sec. 2.4). Its rigid-body,
# added-mass, damping and restoring numbers are those of von Benzon et al. 2022's benchmark
# simulator (their Table A1: damping identified in tank tests, added mass from Eidsvik's
# empirical formulas, inertia from CAD), with the thruster arms of Wu 2018 (Table 4.2), and
# the T200 thrusters' limits against voltage from Blue Robotics' specifications.
# The origin is the centre of gravity; the centre of buoyancy lies 0.01 m above it. The
# source's weight and buoyancy differ by 1% (13.5 kg against 13.4 l of fresh water):
# dockctl's plant trims the vehicle neutral (W = B), as a docking vehicle is ballasted.
# Open loop (the tests): 85 N of surge, Table 4's, gives 0.72 m/s, and 120 N of heave 0.71.
name: BlueROV2 Heavy
source: >-
  von Benzon, Sorensen, Uth, Jouffroy, Liniger and Pedersen, An Open-Source Benchmark
  Simulator: Control of a BlueROV2 Underwater Robot, J. Mar. Sci. Eng. 10(12) 1898 (2022),
  Table A1; thruster arms: Wu, 6-DoF Modelling and Control of a Remotely Operated Vehicle,
  Flinders University (2018), Table 4.2; T200 limits: Blue Robotics' T200 specifications
mass_kg: 13.5
z_g_m: 0.0
z_b_m: -0.01
inertia_kgm2: [0.26, 0.23, 0.37]
added_mass:  # X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot (diagonal)
  - [6.36, 0.0, 0.0, 0.0, 0.0, 0.0]
  - [0.0, 7.12, 0.0, 0.0, 0.0, 0.0]
  - [0.0, 0.0, 18.68, 0.0, 0.0, 0.0]
  - [0.0, 0.0, 0.0, 0.189, 0.0, 0.0]
  - [0.0, 0.0, 0.0, 0.0, 0.135, 0.0]
  - [0.0, 0.0, 0.0, 0.0, 0.0, 0.222]
damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]
damping_quadratic: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]
# the ideal propulsion's bounds: the thrusters' envelope at the rated voltage, the weaker way
# round (dockctl vehicle bluerov2_heavy prints both)
bounds: {tau_u: 118.0, tau_w: 147.0, tau_p: 32.0, tau_r: 31.6, tau_v: 118.0, tau_q: 17.6}
thrust_curve:
  name: Blue Robotics T200
  source: >-
    Blue Robotics, T200 Thruster specifications: maximum forward and reverse thrust at 12,
    16 and 20 V (3.71 / 2.92, 5.25 / 4.10 and 6.70 / 5.05 kgf), here in newtons
  voltage_v: [12.0, 16.0, 20.0]
  forward_n: [36.38, 51.48, 65.70]
  reverse_n: [28.64, 40.21, 49.52]
  rated_voltage_v: 14.8  # the 4S battery's nominal voltage
# four horizontal thrusters at 45 degrees (yaw arm 0.1888 m) and four vertical ones (roll arm
# 0.218 m, pitch arm 0.12 m), their forward thrust up, in von Benzon's order
thrusters:
  - {position_m: [0.156, 0.111, 0.0], direction: [0.7071067811865476, -0.7071067811865476, 0.0]}
  - {position_m: [0.156, -0.111, 0.0], direction: [0.7071067811865476, 0.7071067811865476, 0.0]}
  - {position_m: [-0.156, 0.111, 0.0], direction: [-0.7071067811865476, -0.7071067811865476, 0.0]}
  - {position_m: [-0.156, -0.111, 0.0], direction: [-0.7071067811865476, 0.7071067811865476, 0.0]}
  - {position_m: [0.12, -0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {position_m: [-0.12, -0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {position_m: [0.12, 0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {position_m: [-0.12, 0.218, 0.0], direction: [0.0, 0.0, -1.0]}
