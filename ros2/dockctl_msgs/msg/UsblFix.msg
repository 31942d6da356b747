# USBL position fixes (NED) as they arrive, and their age: the fix is of the position age seconds before t (the latency); accepted 0 where the filter's gate rejected it.
float64 t  # time since the mission's start [s]
float32 x  # m
float32 y  # m
float32 age  # s
float32 accepted  # 0/1 (the filter's gate)
