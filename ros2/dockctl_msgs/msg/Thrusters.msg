# Each thruster's thrust (propulsion.model: thrusters; the layout is in the scenario).
float64 t  # time since the mission's start [s]
float32 thrust_1  # N
float32 thrust_2  # N
float32 thrust_3  # N
float32 thrust_4  # N
float32 thrust_5  # N
float32 thrust_6  # N
float32 thrust_7  # N
float32 thrust_8  # N
