# Depth samples as they arrive; accepted 0 where the filter's gate rejected it.
float64 t  # time since the mission's start [s]
float32 z  # m
float32 accepted  # 0/1 (the filter's gate)
