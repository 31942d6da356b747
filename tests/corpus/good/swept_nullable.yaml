name: nullable
sweep:
  camera.frame_rate_hz: [null, 10, 30]
