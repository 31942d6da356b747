# Current observer (19) (or what the laws read, docs/robust.md R9) and the true current at the vehicle beside it.
float64 t  # time since the mission's start [s]
float32 x_hat  # m
float32 y_hat  # m
float32 v_wx_hat  # m/s
float32 v_wy_hat  # m/s
float32 v_w_hat  # m/s
float32 psi_w_hat  # rad
float32 v_wx  # true current at the vehicle, north [m/s]
float32 v_wy  # true current at the vehicle, east [m/s]
float32 v_w  # true current speed at the vehicle [m/s]
float32 psi_w  # true current direction at the vehicle [rad]
