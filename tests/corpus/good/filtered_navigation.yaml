name: filtered
base:
  navigation:
    mode: filtered
    usbl: {rate_hz: 2, sigma_m: 0.1, latency_s: 0.3}
    dvl: {rate_hz: 5}
    ahrs: {heading_bias_rad: 0.01}
  control: {variant: robust, surge_limit: 0.7}
