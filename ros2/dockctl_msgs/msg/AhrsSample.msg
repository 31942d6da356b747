# AHRS samples as they arrive: roll, pitch and heading (with the heading bias).
float64 t  # time since the mission's start [s]
float32 phi  # rad
float32 theta  # rad
float32 psi  # rad
