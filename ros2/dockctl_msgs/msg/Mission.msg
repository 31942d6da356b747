# Mission phase: 1 pre-docking, 2 visual-servo docking, 3 done; the descents started and why the last one was abandoned (0: it was not).
float64 t  # time since the mission's start [s]
int32 phase  # 1 pre-docking, 2 docking, 3 done
int32 attempt  # descents started
int32 abort_reason  # why the last was abandoned: 0 none, 1 target lost, 2 offset, 3 tilt, 4 rule
