# Camera frames of step 2 as they arrive: the visual error the frame measured (when seen is 1; /docking holds the error in use, dead reckoned between frames), the points it used and those the robust fit rejected.
float64 t  # time since the mission's start [s]
float32 e_u  # m
float32 e_v  # m
float32 e_w  # m
int32 points  # count (detected and used)
int32 seen  # 0/1
int32 rejected  # count (outliers the robust fit rejected)
