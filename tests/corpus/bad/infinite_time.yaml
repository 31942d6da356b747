name: q
base: {time_limit_s: .inf}
