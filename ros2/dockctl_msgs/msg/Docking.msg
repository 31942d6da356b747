# Step 2: visual error e = P_r - P, virtual controls, tracking errors and the camera fit.
float64 t  # time since the mission's start [s]
float32 e_u  # m
float32 e_v  # m
float32 e_w  # m
float32 alpha_u2  # m/s
float32 alpha_p  # rad/s
float32 alpha_w  # m/s
float32 z_u2  # m/s
float32 z_p  # rad/s
float32 z_w  # m/s
int32 target_seen  # 0/1
int32 visible_points  # count
float32 residual_px  # px
