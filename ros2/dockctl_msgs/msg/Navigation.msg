# What the laws are given: the navigation filter's estimate (the measured state outside the filtered mode), its standard deviations (0 outside it) and the AHRS heading bias, estimated and true; the truth is /vehicle/state.
float64 t  # time since the mission's start [s]
float32 nav_x  # m
float32 nav_y  # m
float32 nav_z  # m
float32 nav_phi  # rad
float32 nav_theta  # rad
float32 nav_psi  # rad
float32 nav_u_r  # m/s
float32 nav_v_r  # m/s
float32 nav_w  # m/s
float32 nav_v_cx  # m/s
float32 nav_v_cy  # m/s
float32 nav_sd_x  # m
float32 nav_sd_y  # m
float32 nav_sd_z  # m
float32 nav_sd_u_r  # m/s
float32 nav_sd_v_r  # m/s
float32 nav_sd_w  # m/s
float32 nav_sd_v_cx  # m/s
float32 nav_sd_v_cy  # m/s
float32 nav_sd_heading_bias  # rad
float32 nav_heading_bias  # rad
float32 heading_bias  # rad
