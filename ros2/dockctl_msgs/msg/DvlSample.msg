# DVL samples as they arrive: the velocity over ground in the body frame; accepted 0 where the filter's gate rejected it.
float64 t  # time since the mission's start [s]
float32 u  # m/s
float32 v  # m/s
float32 w  # m/s
float32 accepted  # 0/1 (the filter's gate)
