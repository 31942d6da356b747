name: no_envelope
base:
  success: {max_attitude_rad: null}
