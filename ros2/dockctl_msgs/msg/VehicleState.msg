# Pose eta (NED, ZYX Euler), velocity relative to the water nu_r, ground velocity (body).
float64 t  # time since the mission's start [s]
float32 x  # m
float32 y  # m
float32 z  # m
float32 phi  # rad
float32 theta  # rad
float32 psi  # rad
float32 u_r  # m/s
float32 v_r  # m/s
float32 w  # m/s
float32 p  # rad/s
float32 q  # rad/s
float32 r  # rad/s
float32 u_g  # m/s
float32 v_g  # m/s
float32 w_g  # m/s
