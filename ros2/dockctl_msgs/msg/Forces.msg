# Commanded and applied (saturated) thrust; saturated flags are 1 while |command| > bound.
float64 t  # time since the mission's start [s]
float32 tau_u_cmd  # N or N m
float32 tau_w_cmd  # N or N m
float32 tau_p_cmd  # N or N m
float32 tau_r_cmd  # N or N m
float32 tau_u  # N or N m
float32 tau_w  # N or N m
float32 tau_p  # N or N m
float32 tau_r  # N or N m
int32 tau_u_saturated  # 0/1
int32 tau_w_saturated  # 0/1
int32 tau_p_saturated  # 0/1
int32 tau_r_saturated  # 0/1
