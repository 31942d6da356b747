name: q
base:
  camera: {width_px: 640.5}
