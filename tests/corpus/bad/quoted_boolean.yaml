name: q
base:
  camera: {enabled: "off"}
