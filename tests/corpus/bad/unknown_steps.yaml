name: q
base: {steps: all}
