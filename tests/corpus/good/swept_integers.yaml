name: swept_integers
sweep:
  camera.width_px: [320, 640]
  camera.pattern.grid: [2, 3, 4]
