# Step 1: distance and bearing errors, virtual controls and tracking errors.
float64 t  # time since the mission's start [s]
float32 eps  # m
float32 gamma  # rad
float32 alpha_u  # m/s
float32 alpha_r  # rad/s
float32 z_u  # m/s
float32 z_r  # rad/s
