name: q
base:
  dt: 0.001
  navigation: {mode: filtered, usbl: {latency_s: 0.5}}
